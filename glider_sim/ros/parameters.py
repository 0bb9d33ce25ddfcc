"""The ROS parameters of the nodes: the simulator's, checked into a ``SimConfig``, and those a scenario
gives each node (``node_parameters``, used by ``bringup`` and the launch file).

The simulator's initial state and flow go through the scenario schema (``glider_sim.scenario``);
its parameters hold the ballast relative to ``m_b0``, as every topic does (INTERFACES.md).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np
import yaml

from glider_sim.bathymetry import NO_FLOOR, Bathymetry
from glider_sim.contracts import SETPOINT_NAMES
from glider_sim.flow import Flow
from glider_sim.frames import FrameConvention, check_convention, quat_to_euler
from glider_sim.model import M_B, MU, OMEGA, POS, QUAT, R_PX, VEL
from glider_sim.errors import ConfigError
from glider_sim.checks import as_float, as_seed, as_vector, check_positive, check_range
from glider_sim.params import GliderParams, neutral_checks
from glider_sim.ros.convert import from_joint_positions, to_joint_positions
from glider_sim.simulation import Simulation
from glider_sim.scenario import STILL_WATER, Scenario, flow_of, initial_state, load_scenario
from glider_sim.water import Water, column_of, make_water

WATER_DESCRIPTION = ("the water column: empty (the scenario's, else a constant column of the vehicle's rho), "
                     "or an inline YAML/JSON water spec ({type: profile, file: ...}: docs/ros.md)")
# Node parameters besides the vehicle file's (GliderParams fields): name -> (default, description).
# Vectors of the initial state are NED/FRD like the scenario files; ballast relative to m_b0.
NODE_PARAMETERS = {
    "physics_rate": (10.0, "Hz: RK4 steps per simulated second (sensor rates must divide it); read-only"),
    "real_time_factor": (1.0, "simulated s per wall s; 0 = as fast as possible"),
    "publish_clock": (True, "publish /clock (the other nodes then run with use_sim_time); started "
                               "on its own, the simulator refuses to start if another node already publishes "
                               "/clock (docs/ros.md, two vehicles)"),
    "frame_convention": ("enu", "enu: map/base_link (ENU/FLU); ned: map_ned/base_link_frd"),
    "seed": (0, "sensor-noise seed, integer >= 0"),
    "zero_noise": (False, "sensors report truth plus bias"),
    "flow": ("", "empty (the scenario's, else still water), a shipped flow name (shear), "
                 "a flow YAML file, or an inline YAML/JSON mapping"),
    "water": ("", WATER_DESCRIPTION),
    "initial_position": ([0.0, 0.0, 0.0], "NED, m"),
    "initial_euler_deg": ([0.0, 0.0, 0.0], "roll, pitch, yaw, deg"),
    "initial_velocity": ([0.0, 0.0, 0.0], "FRD, m/s"),
    "initial_angular_velocity": ([0.0, 0.0, 0.0], "FRD, rad/s"),
    "initial_actuators": ([0.0, 0.0, 0.0], "r_px m, mu rad, m_b kg relative to m_b0"),
    "gps_origin_lat": (0.0, "deg, latitude of the NED origin"),
    "gps_origin_lon": (0.0, "deg, longitude of the NED origin"),
    "actuator_rate": (10.0, "Hz of actuator_states"),
    "truth_rate": (10.0, "Hz of ground_truth/*"),
    "tf_rate": (2.0, "Hz at most of /tf (the true pose at ground_truth/odom's stamps, the moving joints at the last "
                     "actuator_states'), as robot_state_publisher's publish_frequency; must divide physics_rate"),
    "battery_rate": (1.0, "Hz of battery"),
    "battery_voltage": (15.0, "V, nominal (constant) pack voltage"),
    "battery_capacity": (50.0, "Ah, pack capacity"),
}
# physical (and timer) ranges of the node's own numbers: a step of 100 s at 1/1000 real time still
# fits the steady-clock timer's int64 nanoseconds; beyond 1e4 real time a timer cannot keep up anyway
DESCRIPTIONS = {
    "scenario": "scenario YAML: vehicle, flow, initial state, step and seed (defaults of the rest); as given, else "
                "relative to the package share dir; a bare name is config/scenarios/<name>.yaml",
    "wait_for": "nodes (names in this namespace, or full names) that report on 'handled'; at real_time_factor 0 each "
                "step waits until they have handled all sent so far (docs/ros.md, free-running)"}
# read-only: the scenario and the followers at start; the topic rates are counted in physics steps;
# publish_clock decides at start whose clock it runs on; the frames of the robot description and /tf_static
# are sent once, at start
READ_ONLY = ("scenario", "physics_rate", "publish_clock", "wait_for", "frame_convention")
PHYSICS_RATE_RANGE = (0.01, 1e4)          # Hz
REAL_TIME_FACTOR_RANGE = (1e-3, 1e4)      # or 0: as fast as possible
BATTERY_VOLTAGE_RANGE = (0.1, 1000.0)     # V
BATTERY_CAPACITY_RANGE = (1e-3, 1e5)      # Ah
GLIDER_FIELDS = tuple(GliderParams().flat())
# topic -> the parameter holding its rate (Hz); diagnostics come at 1 Hz
TOPIC_RATES = {"imu": "imu_rate", "pressure": "pressure_rate", "gps": "gps_rate", "altimeter": "altimeter_rate",
               "actuator_states": "actuator_rate", "ground_truth": "truth_rate", "battery": "battery_rate"}


@dataclass(frozen=True, eq=False)
class SimConfig:
    """Everything the simulator node runs from, checked."""

    params: GliderParams
    flow: Flow
    water: Water
    x0: np.ndarray             # (20,) initial state, NED/FRD
    dt: float                  # s, physics step
    seed: int
    zero_noise: bool
    real_time_factor: float    # 0 = as fast as possible
    publish_clock: bool
    convention: FrameConvention
    every: Mapping[str, int]   # topic (TOPIC_RATES keys and "diagnostics") -> physics steps between messages
    tf_period: float           # s at least between two /tf messages (with ground_truth/odom)
    gps_origin: tuple[float, float]   # deg
    battery: tuple[float, float]      # (voltage V, capacity Ah)
    floor: Bathymetry = NO_FLOOR      # the scenario's sea floor

    def simulation(self) -> Simulation:
        """A fresh Simulation of this configuration, from its initial state."""
        return Simulation(self.params, self.flow, self.x0, self.dt, seed=self.seed, zero_noise=self.zero_noise,
                          water=self.water, floor=self.floor)


def scenario_of(path: str) -> Scenario | None:
    """The scenario the ``scenario`` parameter names (None if empty); ConfigError naming ``scenario``."""
    try:
        return load_scenario(path) if path else None
    except ConfigError as e:
        raise ConfigError("scenario", str(e)) from None


def describe(name: str) -> str:
    """A simulator parameter's description."""
    return DESCRIPTIONS.get(name) or NODE_PARAMETERS.get(name, (None, "vehicle parameter (config/glider.yaml)"))[1]


def parameter_defaults(scn: Scenario | None) -> dict[str, object]:
    """Defaults of every simulator parameter: the node's own and the vehicle's, from a scenario if given."""
    defaults = {name: value for name, (value, _) in NODE_PARAMETERS.items()}
    if scn is None:
        return {**GliderParams().flat(), **defaults}
    x0 = scn.x0
    defaults.update(
        physics_rate=1.0 / scn.dt, seed=scn.seed, zero_noise=scn.zero_noise,
        initial_position=x0[POS].tolist(), initial_euler_deg=np.degrees(quat_to_euler(x0[QUAT])).tolist(),
        initial_velocity=x0[VEL].tolist(), initial_angular_velocity=x0[OMEGA].tolist(),
        initial_actuators=to_joint_positions(x0[[R_PX, MU, M_B]], scn.params.vehicle.m_b0)[:3].tolist())
    if scn.origin is not None:                # the scenario's origin is where the GPS fixes are placed
        defaults.update(gps_origin_lat=scn.origin[0], gps_origin_lon=scn.origin[1])
    return {**scn.params.flat(), **defaults}


def sim_config(values: Mapping[str, object], scn: Scenario | None) -> SimConfig:
    """A SimConfig from parameter values (all names of ``parameter_defaults``); ConfigError names a bad one."""
    params = neutral_checks(GliderParams().replace({name: values[name] for name in GLIDER_FIELDS}))
    physics_rate = as_float("physics_rate", values["physics_rate"])
    check_range("physics_rate", physics_rate, *PHYSICS_RATE_RANGE, unit="Hz")
    rtf = check_real_time_factor(as_float("real_time_factor", values["real_time_factor"]))
    seed = as_seed("seed", values["seed"])
    rates = {**{n: values[n] for n in ("actuator_rate", "truth_rate", "battery_rate")},
             **{n: getattr(params.sensors, n) for n in ("imu_rate", "pressure_rate", "gps_rate", "altimeter_rate")}}
    every = {topic: _steps_per_message(rate_name, rates[rate_name], physics_rate)
             for topic, rate_name in TOPIC_RATES.items()}
    every["diagnostics"] = max(1, round(physics_rate))
    tf_period = _steps_per_message("tf_rate", values["tf_rate"], physics_rate) / physics_rate
    lat, lon = gps_origin(values["gps_origin_lat"], values["gps_origin_lon"])
    battery = tuple(as_float(n, values[n]) for n in ("battery_voltage", "battery_capacity"))
    for name, value, limits, unit in zip(("battery_voltage", "battery_capacity"), battery,
                                         (BATTERY_VOLTAGE_RANGE, BATTERY_CAPACITY_RANGE), ("V", "Ah")):
        check_range(name, value, *limits, unit=unit)
    flow = _flow(values["flow"], scn)
    water = water_of(values["water"], params, scn)
    return SimConfig(params=params, flow=flow, water=water, x0=_initial_state(values, params, flow),
                     dt=1.0 / physics_rate, seed=seed, zero_noise=bool(values["zero_noise"]),
                     real_time_factor=rtf, publish_clock=bool(values["publish_clock"]),
                     convention=check_convention(values["frame_convention"]), every=every, tf_period=tf_period,
                     gps_origin=(lat, lon), battery=battery, floor=NO_FLOOR if scn is None else scn.floor)


def gps_origin(lat: object, lon: object) -> tuple[float, float]:
    """The ``gps_origin_lat``/``gps_origin_lon`` parameters (deg) checked: the local frame's origin."""
    lat, lon = as_float("gps_origin_lat", lat), as_float("gps_origin_lon", lon)
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0):
        raise ConfigError("gps_origin_lat/gps_origin_lon", f"must be in (-90, 90) and [-180, 180] deg, got {lat}, {lon}")
    return lat, lon


def check_real_time_factor(rtf: float) -> float:
    """``rtf`` (simulated s per wall s) if it is 0 (as fast as possible) or in REAL_TIME_FACTOR_RANGE."""
    lo, hi = REAL_TIME_FACTOR_RANGE
    if rtf != 0.0 and not lo <= rtf <= hi:
        raise ConfigError("real_time_factor", f"must be 0 (as fast as possible) or in [{lo:g}, {hi:g}]", rtf, "g")
    return rtf


def _steps_per_message(name: str, rate: object, physics_rate: float) -> int:
    rate = as_float(name, rate)
    check_positive(name, rate)
    n = physics_rate / rate
    if round(n) < 1 or abs(n - round(n)) > 1e-9 * n:
        raise ConfigError(name, f"must divide physics_rate = {physics_rate:g} Hz into a whole number of "
                          f"steps (physics_rate / {name} = {n:g}); allowed: {physics_rate:g} Hz / N")
    return round(n)


def _flow(text: object, scn: Scenario | None) -> Flow:
    """The ``flow`` parameter: empty (the scenario's flow, else still water), or what a scenario's ``flow``
    key takes (a shipped name, a flow YAML file), or an inline YAML/JSON spec mapping."""
    spec = _spec("flow", text)
    if spec is None:
        return scn.flow if scn is not None else flow_of(STILL_WATER, None)
    return flow_of(spec, Path.cwd())


def water_of(text: object, params: GliderParams, scn: Scenario | None = None) -> Water:
    """The ``water`` parameter of every node: empty (the scenario's water, else the constant column of the
    vehicle's ``rho``), or an inline YAML/JSON spec of a scenario's ``water`` key (files relative to the
    working directory, then the share dir)."""
    spec = _spec("water", text)
    if spec is None:
        return scn.water if scn is not None else column_of(params.vehicle)
    return make_water(spec, Path.cwd(), params.vehicle.g, params.vehicle.rho,
                      temperature=params.vehicle.reference_temperature)


def _spec(name: str, text: object):
    """A node's spec parameter (flow, water): None when empty, an inline YAML/JSON mapping parsed, else the
    text (a file or shipped name)."""
    if not isinstance(text, str):
        raise ConfigError(name, "must be a string", text)
    text = text.strip()
    if not text:
        return None
    if ":" in text or "\n" in text:                    # inline mapping
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ConfigError(name, f"cannot parse the inline {name} spec: {e}") from None
    return text


def _initial_state(values: Mapping[str, object], params: GliderParams, flow: Flow) -> np.ndarray:
    """The (20,) initial state from the initial_* parameters, through the scenario schema (ballast
    relative to m_b0 here, as on every topic)."""
    actuators = from_joint_positions(as_vector("initial_actuators", values["initial_actuators"]), params.vehicle.m_b0)
    spec = {"position": values["initial_position"], "euler_deg": values["initial_euler_deg"],
            "velocity": values["initial_velocity"], "angular_velocity": values["initial_angular_velocity"],
            "actuators": dict(zip(SETPOINT_NAMES, actuators.tolist()))}
    return initial_state(spec, params, flow, key=lambda k: f"initial_{k.split('.')[0]}")
