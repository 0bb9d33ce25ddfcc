"""The one place where NumPy meets ROS 2 (INTERFACES.md): messages built from model arrays,
actuator commands read back, and the simulator's ROS parameters turned into a ``SimConfig``.

Model quantities arrive in NED/FRD, SI; ``glider_sim.frames`` turns them into the
published convention (``enu``: ``map``/``base_link``, ENU/FLU; ``ned``:
``map_ned``/``base_link_frd``, unchanged). Quaternions are scalar-first in the
model and ``(x, y, z, w)`` in geometry_msgs. Stamps are simulation time.
Actuator names and the ballast convention (kg relative to the neutral ``m_b0``)
are those of INTERFACES.md; the model's set-point ``[r_px, mu, m_b]`` holds
``m_b`` absolute.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import yaml
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, JointState, NavSatFix, NavSatStatus
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from .actuators import travel_limits
from .flow import Flow, UniformFlow, load_flow, make_flow
from .frames import (FrameConvention, body_vector_to_ros, check_convention, euler_to_quat, frame_ids,
                     gradient_to_ros, quat_to_euler, quat_to_ros, vee, world_vector_to_ros)
from .model import M_B, MU, N_STATE, OMEGA, POS, QUAT, R_PX, VEL
from .params import ConfigError, GliderParams, as_float, as_vector, check_positive
from .scenario import Scenario
from .share import share_dir

JOINT_NAMES = ("moving_mass_position", "moving_mass_roll", "ballast_mass")   # m, rad, kg (relative)
DIAGNOSTIC_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}


# ---------------------------------------------------------------- time

def stamp(t: float) -> Time:
    """builtin_interfaces/Time of ``t`` seconds (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(time: Time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return time.sec + 1e-9 * time.nanosec


def clock_msg(t: float) -> Clock:
    return Clock(clock=stamp(t))


# ---------------------------------------------------------------- small field helpers

def _set_xyz(field, v: np.ndarray) -> None:
    field.x, field.y, field.z = (float(c) for c in v)


def _set_quat(field, q_wxyz: np.ndarray) -> None:
    field.w, field.x, field.y, field.z = (float(c) for c in q_wxyz)


def _header(msg, t: float, frame_id: str):
    msg.header.stamp = stamp(t)
    msg.header.frame_id = frame_id
    return msg


# ---------------------------------------------------------------- sensors

def imu_msg(t: float, q: np.ndarray, omega: np.ndarray, specific_force: np.ndarray,
            covariances: Sequence[np.ndarray], convention: FrameConvention) -> Imu:
    """Imu in the body frame: attitude of the body in the world frame, rate (rad/s), specific force
    (m/s^2, +g up at rest in FLU); covariances 3x3 (orientation rad^2, rate, acceleration)."""
    msg = _header(Imu(), t, frame_ids(convention)[1])
    _set_quat(msg.orientation, quat_to_ros(q, convention))
    _set_xyz(msg.angular_velocity, body_vector_to_ros(omega, convention))
    _set_xyz(msg.linear_acceleration, body_vector_to_ros(specific_force, convention))
    cov_q, cov_w, cov_f = (np.asarray(c, dtype=float).reshape(9) for c in covariances)
    msg.orientation_covariance, msg.angular_velocity_covariance, msg.linear_acceleration_covariance = \
        cov_q, cov_w, cov_f
    return msg


def pressure_msg(t: float, p: float, variance: float, convention: FrameConvention) -> FluidPressure:
    """Absolute pressure (Pa) and its variance (Pa^2) at the CB (body frame)."""
    msg = _header(FluidPressure(), t, frame_ids(convention)[1])
    msg.fluid_pressure = float(p)
    msg.variance = float(variance)
    return msg


def actuator_state_msg(t: float, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray,
                       m_b0: float, convention: FrameConvention) -> JointState:
    """JointState of the model's [r_px, mu, m_b (absolute)] and rates; ballast reported relative to m_b0.
    Effort: lead-screw force (N), roll torque (N m), pump power (W)."""
    msg = _header(JointState(), t, frame_ids(convention)[1])
    msg.name = list(JOINT_NAMES)
    msg.position = [float(position[0]), float(position[1]), float(position[2] - m_b0)]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(e) for e in effort]
    return msg


def navsat_msg(t: float, lat: float, lon: float, variance: float, convention: FrameConvention) -> NavSatFix:
    """A GPS fix (deg) at the sea surface (altitude 0 m), diagonal covariance (m^2, ENU order)."""
    msg = _header(NavSatFix(), t, frame_ids(convention)[1])
    msg.status.status = NavSatStatus.STATUS_FIX
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = float(lat), float(lon), 0.0
    msg.position_covariance = np.diag([variance, variance, variance]).reshape(9)
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def battery_msg(t: float, energy: float, power: float, voltage: float, capacity: float,
                convention: FrameConvention) -> BatteryState:
    """Battery of constant ``voltage`` (V) and ``capacity`` (Ah) after ``energy`` (J) used, drawing
    ``power`` (W): ``charge = capacity - energy / (3600 voltage)``, discharge current negative."""
    msg = _header(BatteryState(), t, frame_ids(convention)[1])
    used = energy / (3600.0 * voltage)                       # Ah
    msg.voltage = float(voltage)
    msg.current = float(-power / voltage)
    msg.charge = float(capacity - used)
    msg.capacity = msg.design_capacity = float(capacity)
    msg.percentage = float(max(0.0, 1.0 - used / capacity))
    msg.temperature = 10.0                                  # not modelled: a nominal sea temperature
    msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    msg.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
    msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LION
    msg.present = True
    return msg


def battery_energy(msg: BatteryState) -> float:
    """Energy used so far (J) from a battery message of ``battery_msg``."""
    return (msg.capacity - msg.charge) * 3600.0 * msg.voltage


# ---------------------------------------------------------------- ground truth

def odometry_msg(t: float, x: np.ndarray, convention: FrameConvention) -> Odometry:
    """True pose of the body in the world frame and its twist in body axes (truth: zero covariance)."""
    world, body = frame_ids(convention)
    msg = _header(Odometry(), t, world)
    msg.child_frame_id = body
    _set_xyz(msg.pose.pose.position, world_vector_to_ros(x[POS], convention))
    _set_quat(msg.pose.pose.orientation, quat_to_ros(x[QUAT], convention))
    _set_xyz(msg.twist.twist.linear, body_vector_to_ros(x[VEL], convention))
    _set_xyz(msg.twist.twist.angular, body_vector_to_ros(x[OMEGA], convention))
    return msg


def current_msg(t: float, V: np.ndarray, G: np.ndarray, convention: FrameConvention) -> TwistStamped:
    """Flow at the CB in the world frame: linear = velocity (m/s), angular = half vorticity (rad/s)."""
    msg = _header(TwistStamped(), t, frame_ids(convention)[0])
    _set_xyz(msg.twist.linear, world_vector_to_ros(V, convention))
    _set_xyz(msg.twist.angular, world_vector_to_ros(0.5 * vee(G - G.T), convention))
    return msg


def gradient_msg(G: np.ndarray, convention: FrameConvention) -> Float64MultiArray:
    """3x3 gradient dV_i/dX_j (1/s) in world axes, row-major, dims ``row``, ``col``."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="row", size=3, stride=9),
                      MultiArrayDimension(label="col", size=3, stride=3)]
    msg.data = gradient_to_ros(G, convention).reshape(9)
    return msg


def gradient_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """The array of a Float64MultiArray, shaped by its layout (dims in order)."""
    shape = [d.size for d in msg.layout.dim]
    return np.asarray(msg.data, dtype=float)[msg.layout.data_offset:].reshape(shape)


# ---------------------------------------------------------------- diagnostics

def diagnostics_msg(t: float, name: str, level: str, message: str, values: Mapping[str, object]) -> DiagnosticArray:
    """One DiagnosticStatus; ``level`` is OK, WARN or ERROR; floats to 10 significant digits."""
    status = DiagnosticStatus(level=DIAGNOSTIC_LEVELS[level], name=name, message=message, hardware_id="glider_sim")
    status.values = [KeyValue(key=k, value=f"{v:.10g}" if isinstance(v, float) else str(v))
                     for k, v in values.items()]
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = stamp(t)
    return msg


def simulator_diagnostics(t: float, state: str, problems: Sequence[str], achieved_rtf: float,
                          config: "SimConfig", sim) -> DiagnosticArray:
    """The simulator's status: ERROR when stopped, WARN after actuator_cmd problems, else OK. Keys
    ending in ``(wall clock)`` are wall-clock measurements (the only values that differ between two
    runs of the same scenario)."""
    level = "ERROR" if state.startswith("stopped") else "WARN" if problems else "OK"
    message = f"{len(problems)} actuator_cmd problem(s): {problems[-1]}" if level == "WARN" else state
    sp, m_b0 = sim.setpoint, sim.params.vehicle.m_b0
    return diagnostics_msg(t, "simulator: physics", level, message, {
        "sim_time (s)": t, "state": state, "physics_rate (Hz)": 1.0 / sim.dt,
        "real_time_factor target": config.real_time_factor,
        "real_time_factor achieved (wall clock)": achieved_rtf,
        "setpoint moving_mass_position (m)": sp[0], "setpoint moving_mass_roll (rad)": sp[1],
        "setpoint ballast_mass (kg)": sp[2] - m_b0, "actuator_cmd problems": len(problems),
        "gps_origin_lat (deg)": config.gps_origin[0], "gps_origin_lon (deg)": config.gps_origin[1]})


# ---------------------------------------------------------------- actuator_cmd

def setpoint_from_joint_state(msg: JointState, current: np.ndarray, m_b0: float
                              ) -> tuple[np.ndarray | None, list[str]]:
    """Model set-point [r_px, mu, m_b (absolute)] from an ``actuator_cmd``, and the problems found.

    Names not given keep their ``current`` value; unknown names are ignored. The whole command is
    refused (None) when ``name`` and ``position`` differ in length, a name repeats, or a known
    entry is not finite. Travel limits are the caller's business.
    """
    if len(msg.name) != len(msg.position):
        return None, [f"{len(msg.name)} names but {len(msg.position)} positions: command refused"]
    if len(set(msg.name)) != len(msg.name):
        return None, [f"repeated joint names {list(msg.name)}: command refused"]
    setpoint = np.array(current, dtype=float)
    problems = []
    for name, value in zip(msg.name, msg.position):
        if name not in JOINT_NAMES:
            problems.append(f"unknown joint {name!r} ignored (known: {', '.join(JOINT_NAMES)})")
        elif not math.isfinite(value):
            return None, problems + [f"{name} = {value}: not finite, command refused"]
        else:
            i = JOINT_NAMES.index(name)
            setpoint[i] = value + (m_b0 if i == 2 else 0.0)
    return setpoint, problems


def clamp_report(requested: np.ndarray, applied: np.ndarray, limits: tuple[np.ndarray, np.ndarray],
                 m_b0: float) -> list[str]:
    """One line per set-point entry clamped to its travel limits, in the joint names and units."""
    lo, hi = limits
    lines = []
    for i in np.flatnonzero(applied != requested):
        offset = m_b0 if i == 2 else 0.0
        lines.append(f"{JOINT_NAMES[i]} = {requested[i] - offset:g} clamped to [{lo[i] - offset:g}, {hi[i] - offset:g}]")
    return lines


def publishable(x: np.ndarray, m=None, terms=None, fs=None) -> bool:
    """Every number the simulator would publish is finite: the state, and the measurement, the
    model terms and the flow sample when given (no topic ever carries NaN or inf)."""
    values = [x]
    if m is not None:
        values += [m.q, m.omega, m.specific_force, [m.pressure], m.actuators, m.actuator_rates, m.gps or ()]
    if terms is not None:
        values += [terms.u_px, terms.u_mu, terms.power]
    if fs is not None:
        values += [fs.V.ravel(), fs.G.ravel()]
    return bool(np.isfinite(np.concatenate(values)).all())


def joint_state_cmd(t: float, setpoint: np.ndarray, m_b0: float) -> JointState:
    """An ``actuator_cmd`` for the model set-point [r_px, mu, m_b (absolute)]."""
    msg = JointState()
    msg.header.stamp = stamp(t)
    msg.name = list(JOINT_NAMES)
    msg.position = [float(setpoint[0]), float(setpoint[1]), float(setpoint[2] - m_b0)]
    return msg


# ---------------------------------------------------------------- simulator parameters

# Node parameters besides the vehicle file's (GliderParams fields): name -> (default, description).
# Vectors of the initial state are NED/FRD like the scenario files; ballast relative to m_b0.
NODE_PARAMETERS = {
    "physics_rate": (10.0, "Hz: RK4 steps per simulated second (sensor rates must divide it); read-only"),
    "real_time_factor": (1.0, "simulated s per wall s; 0 = as fast as possible"),
    "publish_clock": (True, "publish /clock (the other nodes then run with use_sim_time)"),
    "frame_convention": ("enu", "enu: map/base_link (ENU/FLU); ned: map_ned/base_link_frd"),
    "seed": (0, "sensor-noise seed, integer >= 0"),
    "zero_noise": (False, "sensors report truth plus bias"),
    "flow": ("", "empty (the scenario's, else still water), a shipped flow name (shear), "
                 "a flow YAML file, or an inline YAML/JSON mapping"),
    "initial_position": ([0.0, 0.0, 0.0], "NED, m"),
    "initial_euler_deg": ([0.0, 0.0, 0.0], "roll, pitch, yaw, deg"),
    "initial_velocity": ([0.0, 0.0, 0.0], "FRD, m/s"),
    "initial_angular_velocity": ([0.0, 0.0, 0.0], "FRD, rad/s"),
    "initial_actuators": ([0.0, 0.0, 0.0], "r_px m, mu rad, m_b kg relative to m_b0"),
    "gps_origin_lat": (0.0, "deg, latitude of the NED origin"),
    "gps_origin_lon": (0.0, "deg, longitude of the NED origin"),
    "actuator_rate": (10.0, "Hz of actuator_states"),
    "truth_rate": (10.0, "Hz of ground_truth/*"),
    "battery_rate": (1.0, "Hz of battery"),
    "battery_voltage": (15.0, "V, nominal (constant) pack voltage"),
    "battery_capacity": (50.0, "Ah, pack capacity"),
}
GLIDER_FIELDS = tuple(GliderParams().flat())
# topic -> the parameter holding its rate (Hz); diagnostics come at 1 Hz
TOPIC_RATES = {"imu": "imu_rate", "pressure": "pressure_rate", "gps": "gps_rate",
               "actuator_states": "actuator_rate", "ground_truth": "truth_rate", "battery": "battery_rate"}


@dataclass(frozen=True, eq=False)
class SimConfig:
    """Everything the simulator node runs from, checked."""

    params: GliderParams
    flow: Flow
    x0: np.ndarray             # (19,) initial state, NED/FRD
    dt: float                  # s, physics step
    seed: int
    zero_noise: bool
    real_time_factor: float    # 0 = as fast as possible
    publish_clock: bool
    convention: FrameConvention
    every: Mapping[str, int]   # topic (TOPIC_RATES keys and "diagnostics") -> physics steps between messages
    gps_origin: tuple[float, float]   # deg
    battery: tuple[float, float]      # (voltage V, capacity Ah)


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
        initial_actuators=[x0[R_PX], x0[MU], x0[M_B] - scn.params.vehicle.m_b0])
    return {**scn.params.flat(), **defaults}


def sim_config(values: Mapping[str, object], scn: Scenario | None) -> SimConfig:
    """A SimConfig from parameter values (all names of ``parameter_defaults``); ConfigError names a bad one."""
    params = GliderParams().replace({name: values[name] for name in GLIDER_FIELDS})
    physics_rate = as_float("physics_rate", values["physics_rate"])
    check_positive("physics_rate", physics_rate)
    rtf = as_float("real_time_factor", values["real_time_factor"])
    check_positive("real_time_factor", rtf, allow_zero=True)
    seed = values["seed"]
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError("seed", f"must be an integer >= 0, got {seed!r}")
    rates = {**{n: values[n] for n in ("actuator_rate", "truth_rate", "battery_rate")},
             **{n: getattr(params.sensors, n) for n in ("imu_rate", "pressure_rate", "gps_rate")}}
    every = {topic: _steps_per_message(rate_name, rates[rate_name], physics_rate)
             for topic, rate_name in TOPIC_RATES.items()}
    every["diagnostics"] = max(1, round(physics_rate))
    lat, lon = as_float("gps_origin_lat", values["gps_origin_lat"]), as_float("gps_origin_lon", values["gps_origin_lon"])
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0):
        raise ConfigError("gps_origin_lat/gps_origin_lon", f"must be in (-90, 90) and [-180, 180] deg, got {lat}, {lon}")
    battery = tuple(as_float(n, values[n]) for n in ("battery_voltage", "battery_capacity"))
    for name, value in zip(("battery_voltage", "battery_capacity"), battery):
        check_positive(name, value)
    return SimConfig(params=params, flow=_flow(values["flow"], scn), x0=_initial_state(values, params),
                     dt=1.0 / physics_rate, seed=seed, zero_noise=bool(values["zero_noise"]),
                     real_time_factor=rtf, publish_clock=bool(values["publish_clock"]),
                     convention=check_convention(values["frame_convention"]), every=every,
                     gps_origin=(lat, lon), battery=battery)


def _steps_per_message(name: str, rate: object, physics_rate: float) -> int:
    rate = as_float(name, rate)
    check_positive(name, rate)
    n = physics_rate / rate
    if round(n) < 1 or abs(n - round(n)) > 1e-9 * n:
        raise ConfigError(name, f"must divide physics_rate = {physics_rate:g} Hz into a whole number of "
                          f"steps (physics_rate / {name} = {n:g}); allowed: {physics_rate:g} Hz / N")
    return round(n)


def _flow(text: object, scn: Scenario | None) -> Flow:
    """The ``flow`` parameter: empty, a shipped name, a YAML file, or an inline YAML/JSON spec."""
    flows_dir = share_dir() / "config" / "flows"
    if not isinstance(text, str):
        raise ConfigError("flow", f"must be a string, got {text!r}")
    text = text.strip()
    if not text:
        return scn.flow if scn is not None else UniformFlow([0.0, 0.0, 0.0])
    if ":" in text or "\n" in text:                    # inline mapping
        try:
            spec = yaml.safe_load(text)
        except yaml.YAMLError as e:
            raise ConfigError("flow", f"cannot parse the inline flow spec: {e}") from None
        return make_flow(spec, flows_dir)
    path = Path(text) if Path(text).is_file() else flows_dir / f"{text}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in flows_dir.glob("*.yaml")))
        raise ConfigError("flow", f"{text!r} is neither a flow file nor a shipped flow (known: {known})")
    return load_flow(path)


def _initial_state(values: Mapping[str, object], params: GliderParams) -> np.ndarray:
    """The (19,) initial state from the initial_* parameters (NED/FRD; ballast relative to m_b0)."""
    x0 = np.zeros(N_STATE)
    x0[POS] = as_vector("initial_position", values["initial_position"])
    x0[QUAT] = euler_to_quat(*np.radians(as_vector("initial_euler_deg", values["initial_euler_deg"])))
    x0[VEL] = as_vector("initial_velocity", values["initial_velocity"])
    x0[OMEGA] = as_vector("initial_angular_velocity", values["initial_angular_velocity"])
    actuators = as_vector("initial_actuators", values["initial_actuators"]) + [0.0, 0.0, params.vehicle.m_b0]
    lo, hi = travel_limits(params.actuators, params.vehicle)
    if np.any(actuators < lo - 1e-12) or np.any(actuators > hi + 1e-12):
        raise ConfigError("initial_actuators", f"must lie within the travel limits [{lo[0]:g}, {hi[0]:g}] m, "
                          f"[{lo[1]:g}, {hi[1]:g}] rad, [{lo[2] - params.vehicle.m_b0:g}, "
                          f"{hi[2] - params.vehicle.m_b0:g}] kg, got {actuators - [0, 0, params.vehicle.m_b0]}")
    x0[[R_PX, MU, M_B]] = actuators
    return x0
