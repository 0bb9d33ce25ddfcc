"""The one place where NumPy meets ROS 2 messages (INTERFACES.md): messages built from model arrays,
and actuator commands and states read back.

Model quantities arrive in NED/FRD, SI; ``glider_sim.frames`` turns them into the
published convention (``enu``: ``map``/``base_link``, ENU/FLU; ``ned``:
``map_ned``/``base_link_frd``, unchanged). Quaternions are scalar-first in the
model and ``(x, y, z, w)`` in geometry_msgs. Stamps are simulation time.
Actuator names and the ballast convention (kg relative to the neutral ``m_b0``)
are those of INTERFACES.md; the model's set-point ``[r_px, mu, m_b, delta_r]`` holds
``m_b`` absolute. The rudder (``rudder_angle``) is optional on input: a command or a
state without it leaves it where it is (a state: at 0).

The builders of the simulator's topics take ``msg``: a message of an earlier call to fill again
instead of a new one (rclpy serialises a message when it publishes it, so a published one can be
filled again; building rclpy's nested message objects costs more than filling them). Each sets
every field it sets on a new message, so the message filled again is the one it would build.
"""
from __future__ import annotations

import math
from typing import Callable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, JointState, NavSatFix, NavSatStatus, Range
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from glider_sim.errors import ConfigError
from glider_sim.frames import (FrameConvention, body_vector_to_ros, frame_ids, gradient_to_ros, half_vorticity,
                               quat_to_ros, quat_to_rot, world_vector_from_ros, world_vector_to_ros)
from glider_sim.actuators import setpoints, travel_limits
from glider_sim.model import ENERGY, OMEGA, POS, QUAT, VEL
from glider_sim.geodesy import geodetic_from_local, local_from_geodetic
from glider_sim.stepper import Sample

JOINT_NAMES = ("moving_mass_position", "moving_mass_roll", "ballast_mass", "rudder_angle")  # m, rad, kg (rel.), rad
REQUIRED_JOINTS = JOINT_NAMES[:3]        # what an actuator_states message must hold (a rudder is optional)
NOT_PROVIDED = -1.0                      # REP-145: covariance[0] of a quantity the source does not provide
DIAGNOSTIC_LEVELS = {"OK": DiagnosticStatus.OK, "WARN": DiagnosticStatus.WARN, "ERROR": DiagnosticStatus.ERROR}


# ---------------------------------------------------------------- the ballast convention

def to_joint_positions(setpoint: np.ndarray, m_b0: float) -> np.ndarray:
    """Joint positions [r_px m, mu rad, ballast kg relative to m_b0, rudder rad] of the model's [r_px, mu,
    m_b absolute(, delta_r)] (a set-point without the rudder: 0)."""
    sp = setpoints(setpoint)[0]
    return np.array([sp[0], sp[1], sp[2] - m_b0, sp[3]], dtype=float)


def from_joint_positions(positions: np.ndarray, m_b0: float) -> np.ndarray:
    """The model's [r_px, mu, m_b absolute, delta_r] of joint positions (ballast relative to m_b0)."""
    joint = setpoints(positions)[0]
    return np.array([joint[0], joint[1], joint[2] + m_b0, joint[3]], dtype=float)


# ---------------------------------------------------------------- time

def stamp(t: float, time: Time | None = None) -> Time:
    """builtin_interfaces/Time of ``t`` seconds (rounded to the nanosecond), set in ``time`` if given."""
    ns = int(round(t * 1e9))
    time = Time() if time is None else time
    time.sec, time.nanosec = divmod(ns, 1_000_000_000)
    return time


def seconds(time: Time) -> float:
    """Seconds of a builtin_interfaces/Time."""
    return time.sec + 1e-9 * time.nanosec


def clock_msg(t: float) -> Clock:
    return Clock(clock=stamp(t))


# ---------------------------------------------------------------- small field helpers

def _set_xyz(field, v: np.ndarray) -> None:
    field.x, field.y, field.z = np.asarray(v, dtype=float).tolist()


def _set_quat(field, q_wxyz: np.ndarray) -> None:
    field.w, field.x, field.y, field.z = np.asarray(q_wxyz, dtype=float).tolist()


def _header(msg, t: float, frame_id: str):
    stamp(t, msg.header.stamp)
    msg.header.frame_id = frame_id
    return msg


# ---------------------------------------------------------------- sensors

def imu_msg(t: float, q: np.ndarray, omega: np.ndarray, specific_force: np.ndarray,
            covariances: Sequence[np.ndarray], convention: FrameConvention, msg: Imu | None = None) -> Imu:
    """Imu in the body frame: attitude of the body in the world frame, rate (rad/s), specific force
    (m/s^2, +g up at rest in FLU); covariances 3x3 (orientation rad^2, rate, acceleration)."""
    msg = _header(Imu() if msg is None else msg, t, frame_ids(convention)[1])
    _set_quat(msg.orientation, quat_to_ros(q, convention))
    _set_xyz(msg.angular_velocity, body_vector_to_ros(omega, convention))
    _set_xyz(msg.linear_acceleration, body_vector_to_ros(specific_force, convention))
    cov_q, cov_w, cov_f = (np.asarray(c, dtype=float).reshape(9) for c in covariances)
    msg.orientation_covariance, msg.angular_velocity_covariance, msg.linear_acceleration_covariance = \
        cov_q, cov_w, cov_f
    return msg


def pressure_msg(t: float, p: float, variance: float, convention: FrameConvention,
                 msg: FluidPressure | None = None) -> FluidPressure:
    """Absolute pressure (Pa) and its variance (Pa^2) at the CB (body frame)."""
    msg = _header(FluidPressure() if msg is None else msg, t, frame_ids(convention)[1])
    msg.fluid_pressure = float(p)
    msg.variance = float(variance)
    return msg


def actuator_state_msg(t: float, position: np.ndarray, velocity: np.ndarray, effort: np.ndarray,
                       m_b0: float, convention: FrameConvention, msg: JointState | None = None) -> JointState:
    """JointState of the model's [r_px, mu, m_b (absolute), delta_r] and rates; ballast reported relative to
    m_b0. Effort: lead-screw force (N), roll torque (N m), pump power (W), rudder (0: not modelled)."""
    msg = _header(JointState() if msg is None else msg, t, frame_ids(convention)[1])
    msg.name = list(JOINT_NAMES)
    msg.position = to_joint_positions(position, m_b0).tolist()
    msg.velocity = np.asarray(velocity, dtype=float).tolist()
    msg.effort = np.asarray(effort, dtype=float).tolist() + [0.0] * (len(JOINT_NAMES) - len(effort))
    return msg


def navsat_msg(t: float, lat: float, lon: float, variance: float, convention: FrameConvention,
               msg: NavSatFix | None = None, altitude: float = 0.0) -> NavSatFix:
    """A GPS fix (deg) at ``altitude`` m above the sea surface (a fix: 0), diagonal covariance (m^2, ENU
    order)."""
    msg = _header(NavSatFix() if msg is None else msg, t, frame_ids(convention)[1])
    msg.status.status = NavSatStatus.STATUS_FIX
    msg.status.service = NavSatStatus.SERVICE_GPS
    msg.latitude, msg.longitude, msg.altitude = float(lat), float(lon), float(altitude)
    msg.position_covariance = np.diag([variance, variance, variance]).reshape(9)
    msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    return msg


def truth_fix_msg(t: float, x: np.ndarray, origin: tuple[float, float], convention: FrameConvention,
                  msg: NavSatFix | None = None) -> NavSatFix:
    """The true position of state ``x`` (NED of the GPS origin ``origin``, lat lon deg) as a fix: latitude,
    longitude, altitude = -depth (m), covariance 0 (exact)."""
    lat, lon = geodetic_from_local(x[0], x[1], *origin)
    return navsat_msg(t, lat, lon, 0.0, convention, msg=msg, altitude=-float(x[2]))


def battery_msg(t: float, energy: float, power: float, voltage: float, capacity: float,
                convention: FrameConvention, msg: BatteryState | None = None) -> BatteryState:
    """Battery of constant ``voltage`` (V) and ``capacity`` (Ah) after ``energy`` (J) used, drawing
    ``power`` (W): ``charge = capacity - energy / (3600 voltage)``, discharge current negative."""
    msg = _header(BatteryState() if msg is None else msg, t, frame_ids(convention)[1])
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


def logged_battery_msg(t: float, voltage: float, convention: FrameConvention) -> BatteryState:
    """A logged battery voltage (V); the fields a flight log does not hold NaN, as BatteryState defines for an
    unmeasured field."""
    msg = _header(BatteryState(), t, frame_ids(convention)[1])
    msg.voltage = float(voltage)
    msg.current = msg.charge = msg.capacity = msg.design_capacity = msg.percentage = msg.temperature = math.nan
    msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    msg.present = True
    return msg


def battery_energy(msg: BatteryState) -> float:
    """Energy used so far (J) from a battery message of ``battery_msg``."""
    return (msg.capacity - msg.charge) * 3600.0 * msg.voltage


# ---------------------------------------------------------------- ground truth

def odometry_msg(t: float, x: np.ndarray, convention: FrameConvention, msg: Odometry | None = None) -> Odometry:
    """True pose of the body in the world frame and its twist in body axes (truth: zero covariance)."""
    world, body = frame_ids(convention)
    msg = _header(Odometry() if msg is None else msg, t, world)
    msg.child_frame_id = body
    _set_xyz(msg.pose.pose.position, world_vector_to_ros(x[POS], convention))
    _set_quat(msg.pose.pose.orientation, quat_to_ros(x[QUAT], convention))
    _set_xyz(msg.twist.twist.linear, body_vector_to_ros(x[VEL], convention))
    _set_xyz(msg.twist.twist.angular, body_vector_to_ros(x[OMEGA], convention))
    return msg


def onboard_current_msg(t: float, V_ne: np.ndarray, convention: FrameConvention) -> TwistWithCovarianceStamped:
    """A glider's own depth-averaged current (m/s, (north, east)) in the world frame; covariance[0] = -1:
    not provided (the glider reports none)."""
    msg = _header(TwistWithCovarianceStamped(), t, frame_ids(convention)[0])
    _set_xyz(msg.twist.twist.linear, world_vector_to_ros(np.r_[V_ne, 0.0], convention))
    msg.twist.covariance[0] = NOT_PROVIDED
    return msg


def current_msg(t: float, V: np.ndarray, G: np.ndarray, convention: FrameConvention,
                msg: TwistStamped | None = None) -> TwistStamped:
    """Flow at the CB in the world frame: linear = velocity (m/s), angular = half vorticity (rad/s)."""
    msg = _header(TwistStamped() if msg is None else msg, t, frame_ids(convention)[0])
    _set_xyz(msg.twist.linear, world_vector_to_ros(V, convention))
    _set_xyz(msg.twist.angular, world_vector_to_ros(half_vorticity(G), convention))
    return msg


def gradient_msg(G: np.ndarray, convention: FrameConvention,
                 msg: Float64MultiArray | None = None) -> Float64MultiArray:
    """3x3 gradient dV_i/dX_j (1/s) in world axes, row-major, dims ``row``, ``col``."""
    if msg is None:
        msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="row", size=3, stride=9),
                      MultiArrayDimension(label="col", size=3, stride=3)]
    msg.data = gradient_to_ros(G, convention).reshape(9).tolist()
    return msg


def gradient_from_msg(msg: Float64MultiArray) -> np.ndarray:
    """The array of a Float64MultiArray, shaped by its layout (dims in order)."""
    shape = [d.size for d in msg.layout.dim]
    return np.asarray(msg.data, dtype=float)[msg.layout.data_offset:].reshape(shape)


# ---------------------------------------------------------------- diagnostics

def diagnostic_status(name: str, level: str, message: str, values: Mapping[str, object],
                      vehicle: str) -> DiagnosticStatus:
    """A DiagnosticStatus of ``vehicle`` (the node's namespace, as ``hardware_id``: which glider of a fleet);
    ``level`` is OK, WARN or ERROR; floats to 10 significant digits. A value that is None or a non-finite
    number (no value yet) is left out: a number is always a number."""
    status = DiagnosticStatus(level=DIAGNOSTIC_LEVELS[level], name=name, message=message, hardware_id=vehicle)
    status.values = [KeyValue(key=k, value=f"{float(v):.10g}" if isinstance(v, (float, np.floating)) else str(v))
                     for k, v in values.items()
                     if v is not None and not (isinstance(v, (float, np.floating)) and not math.isfinite(v))]
    return status


def diagnostics_msg(t: float, name: str, level: str, message: str, values: Mapping[str, object],
                    vehicle: str) -> DiagnosticArray:
    """/diagnostics: one ``diagnostic_status``, stamped."""
    msg = DiagnosticArray(status=[diagnostic_status(name, level, message, values, vehicle)])
    msg.header.stamp = stamp(t)
    return msg


def simulator_diagnostics(t: float, state: str, problems: Sequence[str], achieved_rtf: float,
                          config, sim, vehicle: str) -> DiagnosticArray:
    """The simulator's status: ERROR when stopped, WARN after actuator_cmd problems, else OK. Keys
    ending in ``(wall clock)`` are wall-clock measurements (the only values that differ between two
    runs of the same scenario)."""
    level = "ERROR" if state.startswith("stopped") else "WARN" if problems else "OK"
    message = f"{len(problems)} actuator_cmd problem(s): {problems[-1]}" if level == "WARN" else state
    sp = to_joint_positions(sim.setpoint, sim.params.vehicle.m_b0)
    return diagnostics_msg(t, "simulator: physics", level, message, {
        "sim_time (s)": t, "state": state, "physics_rate (Hz)": 1.0 / sim.dt,
        "real_time_factor target": config.real_time_factor,
        "real_time_factor achieved (wall clock)": achieved_rtf,
        "setpoint moving_mass_position (m)": sp[0], "setpoint moving_mass_roll (rad)": sp[1],
        "setpoint ballast_mass (kg)": sp[2], "actuator_cmd problems": len(problems),
        "gps_origin_lat (deg)": config.gps_origin[0], "gps_origin_lon (deg)": config.gps_origin[1]}, vehicle)


# ---------------------------------------------------------------- actuator_cmd

def setpoint_from_joint_state(msg: JointState, current: np.ndarray, m_b0: float
                              ) -> tuple[np.ndarray | None, list[str]]:
    """Model set-point [r_px, mu, m_b (absolute), delta_r] from an ``actuator_cmd``, and the problems found.

    Names not given keep their ``current`` value; unknown names are ignored. The whole command is
    refused (None) when ``name`` and ``position`` differ in length, a name repeats, or a known
    entry is not finite. Travel limits are the caller's business.
    """
    if len(msg.name) != len(msg.position):
        return None, [f"{len(msg.name)} names but {len(msg.position)} positions: command refused"]
    if len(set(msg.name)) != len(msg.name):
        return None, [f"repeated joint names {list(msg.name)}: command refused"]
    joint, given = to_joint_positions(current, m_b0), np.zeros(len(JOINT_NAMES), dtype=bool)
    problems = []
    for name, value in zip(msg.name, msg.position):
        if name not in JOINT_NAMES:
            problems.append(f"unknown joint {name!r} ignored (known: {', '.join(JOINT_NAMES)})")
        elif not math.isfinite(value):
            return None, problems + [f"{name} = {value}: not finite, command refused"]
        else:
            i = JOINT_NAMES.index(name)
            joint[i], given[i] = value, True
    return np.where(given, from_joint_positions(joint, m_b0), setpoints(current)[0]), problems


def actuators_from_joint_state(msg: JointState, m_b0: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The model's [r_px, mu, m_b absolute, delta_r] and their rates from an ``actuator_states`` message, or
    None if malformed: every joint of REQUIRED_JOINTS by name (the rudder optional, 0 without; others
    ignored), names unique, one position per name, velocities one per name or none (then zero), all finite."""
    names = list(msg.name)
    if not (all(n in names for n in REQUIRED_JOINTS) and len(set(names)) == len(names)
            and len(msg.position) == len(names) and len(msg.velocity) in (0, len(names))):
        return None
    index = [names.index(n) for n in JOINT_NAMES if n in names]
    positions = np.array([msg.position[i] for i in index], dtype=float)
    rates = np.array([msg.velocity[i] for i in index], dtype=float) if len(msg.velocity) else np.zeros(len(index))
    positions, rates = setpoints(positions)[0], setpoints(rates)[0]
    if not (np.isfinite(positions).all() and np.isfinite(rates).all()):
        return None
    return from_joint_positions(positions, m_b0), rates


def apply_actuator_cmd(msg: JointState, sim) -> list[str]:
    """An ``actuator_cmd`` held by the Simulation ``sim`` (any subset of the joints; a malformed one refused,
    out-of-range entries clamped): what was wrong with it, one line each."""
    setpoint, problems = setpoint_from_joint_state(msg, sim.setpoint, sim.params.vehicle.m_b0)
    if setpoint is not None:
        problems += clamp_report(setpoint, sim.set_setpoint(setpoint), sim.params)
    return problems


def clamp_report(requested: np.ndarray, applied: np.ndarray, params) -> list[str]:
    """One line per set-point entry clamped to the travel limits of ``params`` (GliderParams), in the
    joint names and units."""
    m_b0 = params.vehicle.m_b0
    joint, lo, hi = (to_joint_positions(a, m_b0) for a in (requested, *travel_limits(params.actuators, params.vehicle)))
    return [f"{JOINT_NAMES[i]} = {joint[i]:g} clamped to [{lo[i]:g}, {hi[i]:g}]"
            for i in np.flatnonzero(applied != requested)]


# the simulator's topics (relative names) and their types, in publishing order
SIM_TOPICS = {"imu": Imu, "pressure": FluidPressure, "actuator_states": JointState, "gps": NavSatFix,
              "ground_truth/fix": NavSatFix, "altimeter": Range, "battery": BatteryState, "ground_truth/odom": Odometry,
              "ground_truth/current": TwistStamped, "ground_truth/flow_gradient": Float64MultiArray}


def sample_messages(s: Sample, sim, config) -> list[tuple[str, Callable, tuple]]:
    """(topic, builder, its arguments) of each simulator topic due in sample ``s`` of the Simulation
    ``sim`` (the node's configuration ``config``: frames, GPS origin, battery), in publishing order; a
    builder also takes ``msg=`` (a message to fill again)."""
    c, x, t, m, terms, fs, due = config, sim.x, s.t, s.m, s.terms, s.flow, s.due
    sensors, m_b0, out = sim.sensors, sim.params.vehicle.m_b0, []
    if due["imu"]:
        out.append(("imu", imu_msg, (t, m.q, m.omega, m.specific_force, sensors.imu_covariances(), c.convention)))
    if due["pressure"]:
        out.append(("pressure", pressure_msg, (t, m.pressure, sensors.pressure_variance(), c.convention)))
    if due["actuator_states"]:
        effort = [terms.u_px[0], terms.u_mu[0], terms.pump_power[0]]
        out.append(("actuator_states", actuator_state_msg, (t, m.actuators, m.actuator_rates, effort, m_b0,
                                                            c.convention)))
    if due["gps"] and m.gps is not None:
        lat, lon = geodetic_from_local(*m.gps, *c.gps_origin)
        out.append(("gps", navsat_msg, (t, lat, lon, sensors.gps_variance(), c.convention)))
    if due["gps"]:                           # the true position at the GPS's rate, underwater too
        out.append(("ground_truth/fix", truth_fix_msg, (t, x, c.gps_origin, c.convention)))
    if due["altimeter"] and m.altimeter is not None:
        out.append(("altimeter", range_msg, (t, m.altimeter, sim.params.sensors, c.convention)))
    if due["battery"]:
        out.append(("battery", battery_msg, (t, x[ENERGY], terms.power[0], *c.battery, c.convention)))
    if due["ground_truth"]:
        out += [("ground_truth/odom", odometry_msg, (t, x, c.convention)),
                ("ground_truth/current", current_msg, (t, fs.V[0], fs.G[0], c.convention)),
                ("ground_truth/flow_gradient", gradient_msg, (fs.G[0], c.convention))]
    return out


def joint_state_cmd(t: float, setpoint: np.ndarray, m_b0: float) -> JointState:
    """An ``actuator_cmd`` for the model set-point [r_px, mu, m_b (absolute), delta_r]."""
    msg = JointState()
    msg.header.stamp = stamp(t)
    msg.name = list(JOINT_NAMES)
    msg.position = to_joint_positions(setpoint, m_b0).tolist()
    return msg


# ---------------------------------------------------------------- the estimator's outputs

UNKNOWN_POSITION_VARIANCE = 1e6        # m^2: the estimator does not estimate the position


def _set_twist_with_covariance(field, linear: np.ndarray, angular: np.ndarray, linear_cov: np.ndarray,
                               angular_cov: np.ndarray) -> None:
    """Fill a geometry_msgs/TwistWithCovariance (cross-covariances zero)."""
    _set_xyz(field.twist.linear, linear)
    _set_xyz(field.twist.angular, angular)
    cov = np.zeros((6, 6))
    cov[:3, :3], cov[3:, 3:] = linear_cov, angular_cov
    field.covariance = cov.reshape(36).tolist()


def flow_gradient_msg(G: np.ndarray, G_std: np.ndarray, convention: FrameConvention) -> Float64MultiArray:
    """The estimated gradient dV_i/dX_j (1/s, world axes) and its standard deviation, shape (2, 3, 3),
    dims ``field``, ``row``, ``col``: field 0 the gradient, field 1 the standard deviation (-1: not estimated)."""
    axes = np.abs(world_vector_to_ros(np.eye(3), convention)).T      # |T|: the axis permutation
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="field", size=2, stride=18),
                      MultiArrayDimension(label="row", size=3, stride=9),
                      MultiArrayDimension(label="col", size=3, stride=3)]
    msg.data = np.concatenate((gradient_to_ros(G, convention).reshape(9),
                               (axes @ G_std @ axes.T).reshape(9))).tolist()
    return msg


def estimated_current_msg(t: float, V: np.ndarray, V_cov: np.ndarray, omega_f: np.ndarray,
                          omega_f_cov: np.ndarray, convention: FrameConvention) -> TwistWithCovarianceStamped:
    """The estimated flow at the vehicle in the world frame: linear = current V (NED m/s), angular = half
    vorticity omega_f (rad/s, NED axes), with their 3x3 covariances."""
    msg = _header(TwistWithCovarianceStamped(), t, frame_ids(convention)[0])
    _set_twist_with_covariance(msg.twist, world_vector_to_ros(V, convention), world_vector_to_ros(omega_f, convention),
                               gradient_to_ros(V_cov, convention), gradient_to_ros(omega_f_cov, convention))
    return msg


def estimator_odom_msg(t: float, q: np.ndarray, attitude_cov: np.ndarray, v_r: np.ndarray, v_r_cov: np.ndarray,
                       omega: np.ndarray, omega_cov: np.ndarray, convention: FrameConvention) -> Odometry:
    """The estimated attitude q (NED <- FRD; covariance of the body rotation-vector error, rad^2) with the
    position unknown (zero, variance UNKNOWN_POSITION_VARIANCE), and the flow-relative velocity v_r (m/s)
    and rate omega (rad/s) in body axes, with their covariances."""
    world, body = frame_ids(convention)
    msg = _header(Odometry(), t, world)
    msg.child_frame_id = body
    _set_quat(msg.pose.pose.orientation, quat_to_ros(q, convention))
    R = quat_to_rot(q)
    pose_cov = np.zeros((6, 6))
    pose_cov[:3, :3] = UNKNOWN_POSITION_VARIANCE * np.eye(3)
    pose_cov[3:, 3:] = gradient_to_ros(R @ attitude_cov @ R.T, convention)      # rotations about world axes
    msg.pose.covariance = pose_cov.reshape(36).tolist()
    S = body_vector_to_ros(np.eye(3), convention)                               # FRD -> body frame
    _set_twist_with_covariance(msg.twist, body_vector_to_ros(v_r, convention), body_vector_to_ros(omega, convention),
                               S @ v_r_cov @ S.T, S @ omega_cov @ S.T)
    return msg


# ---------------------------------------------------------------- navigation: the altimeter, fixes, routes, goals

ALTIMETER_FOV = math.radians(10.0)      # rad: the beam's width (a Slocum's Tritech/Airmar altimeter, about)


def range_msg(t: float, reading: float, sensors, convention: FrameConvention, msg: Range | None = None) -> Range:
    """The altimeter's range (m along its beam: the body's down axis tilted forward by ``altimeter_tilt``) in
    the body frame, with its limits; a reading is published only when there is an echo (no inf, no NaN)."""
    msg = _header(Range() if msg is None else msg, t, frame_ids(convention)[1])
    msg.radiation_type = Range.ULTRASOUND
    msg.field_of_view = ALTIMETER_FOV
    msg.min_range, msg.max_range = float(sensors.altimeter_min_range), float(sensors.altimeter_max_range)
    msg.range = float(reading)
    return msg


def fix_from_navsat(msg: NavSatFix, origin: tuple[float, float]) -> tuple[float, float] | None:
    """(north, east) m of ``origin`` (lat, lon deg) of a GPS fix; None unless it is a fix (status >= 0) at a
    finite latitude within 90 deg and a finite longitude."""
    lat, lon = float(msg.latitude), float(msg.longitude)
    if msg.status.status < NavSatStatus.STATUS_FIX or not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) < 90.0):
        return None
    return tuple(float(c) for c in local_from_geodetic(lat, lon, *origin))


def points_from_path(msg: Path | PoseStamped, convention: FrameConvention) -> np.ndarray:
    """(n, 2) (north, east) m of a Path's poses (or one PoseStamped's) in the world frame; ConfigError naming
    what is wrong (no pose, another frame, a non-finite position)."""
    world = frame_ids(convention)[0]
    poses = list(msg.poses) if isinstance(msg, Path) else [msg]
    what = "waypoints" if isinstance(msg, Path) else "goal_pose"
    if not poses:
        raise ConfigError(what, "an empty path: no waypoint")
    points = []
    for pose in poses:
        frame = pose.header.frame_id or msg.header.frame_id        # a pose's own frame, else the path's
        if frame != world:
            raise ConfigError(what, f"frame {frame!r} is not the world frame {world!r}")
        p = pose.pose.position
        xyz = np.array([p.x, p.y, p.z], dtype=float)
        if not np.isfinite(xyz).all():
            raise ConfigError(what, "a position is not finite", xyz.tolist(), fmt="")
        points.append(world_vector_from_ros(xyz, convention)[:2])
    return np.array(points)


def navigation_odom_msg(t: float, position: np.ndarray, sigma: tuple[float, float], q: np.ndarray,
                        convention: FrameConvention, msg: Odometry | None = None) -> Odometry:
    """The glider's own position (north, east dead-reckoned, depth measured: NED m) with the standard
    deviations ``sigma`` (horizontal on each axis, depth; m) and the filtered attitude ``q`` (NED <- FRD); its
    twist is not provided (covariance[0] = -1: REP-145)."""
    world, body = frame_ids(convention)
    msg = _header(Odometry() if msg is None else msg, t, world)
    msg.child_frame_id = body
    _set_xyz(msg.pose.pose.position, world_vector_to_ros(np.asarray(position, dtype=float), convention))
    _set_quat(msg.pose.pose.orientation, quat_to_ros(q, convention))
    msg.pose.covariance = np.diag([sigma[0] ** 2, sigma[0] ** 2, sigma[1] ** 2, 0.0, 0.0, 0.0]).reshape(36)
    twist = np.zeros(36)
    twist[0] = NOT_PROVIDED
    msg.twist.covariance = twist
    return msg
