"""``estimator`` node: the ROS shell of ``glider_estimation.estimator.FlowEstimator`` (INTERFACES.md).

Subscribes ``imu`` (sensor_msgs/Imu), ``pressure`` (sensor_msgs/FluidPressure),
``actuator_states`` (sensor_msgs/JointState, ballast relative to neutral) and
``gps`` (sensor_msgs/NavSatFix, turned into north/east metres about
``gps_origin_lat``/``gps_origin_lon``). An imu sample, at most one per
``1 / estimator_rate`` s, makes one measurement for the filter with the latest
pressure and actuator read-out once both are at least as recent (by their
header stamps: the time of the measurement), and the node then publishes

    flow_gradient    std_msgs/Float64MultiArray, shape (2, 3, 3), dims field, row, col:
                     field 0 the gradient dV/dX (1/s) in the world frame, field 1 its standard
                     deviation; entries the flow structure does not estimate: 0 and -1
    current          geometry_msgs/TwistWithCovarianceStamped in the world frame: linear = current
                     at the vehicle (m/s), angular = half vorticity (rad/s), with covariances
    estimator/odom   nav_msgs/Odometry: estimated attitude (position not estimated: zero, variance
                     1e6 m^2), flow-relative velocity and rate in the body frame

and ``/diagnostics`` at 1 Hz. Parameters: the vehicle file's (the nominal vehicle),
the estimator's (config/estimator.yaml), ``estimator_rate``, ``frame_convention``
and the GPS origin; all fixed at start-up. Malformed inputs are counted and ignored;
out-of-order or non-finite measurements are dropped (and counted) by the core.
"""
from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import FluidPressure, Imu, JointState, NavSatFix
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from glider_sim.ros import convert as rc
from glider_sim.frames import (body_vector_from_ros, body_vector_to_ros, check_convention, frame_ids,
                               gradient_to_ros, quat_from_ros, quat_to_rot, quat_to_ros, world_vector_to_ros)
from glider_sim.params import ConfigError, GliderParams, as_float
from glider_sim.ros.spin import RELIABLE, spin
from glider_sim.sensors import SensorSuite, local_from_geodetic
from glider_sim.simulation import Measurement

from glider_estimation.estimator import EstimatorConfig, FlowEstimate, FlowEstimator

VEHICLE_FIELDS = tuple(GliderParams().flat())
CONFIG_FIELDS = tuple(f.name for f in dataclasses.fields(EstimatorConfig))
NODE_DEFAULTS = {"estimator_rate": 10.0, "frame_convention": "enu", "gps_origin_lat": 0.0, "gps_origin_lon": 0.0}
POSITION_VARIANCE = 1e6        # m^2: the position is not estimated


def _vector(values, n: int) -> np.ndarray | None:
    a = np.asarray(values, dtype=float)
    return a if a.shape == (n,) and np.all(np.isfinite(a)) else None


class EstimatorNode(Node):
    """Feeds the core estimator from the sensor topics and publishes its estimates."""

    def __init__(self, **kwargs):
        super().__init__("estimator", **kwargs)
        config = {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(EstimatorConfig()).items()}
        defaults = {**GliderParams().flat(), **config, **NODE_DEFAULTS}
        for name, default in defaults.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description="estimator setting (config/estimator.yaml)" if name in CONFIG_FIELDS else
                "nominal vehicle parameter (config/glider.yaml)" if name in VEHICLE_FIELDS else name,
                dynamic_typing=not isinstance(default, (bool, str, int))))
        values = {name: self.get_parameter(name).value for name in defaults}
        self.convention = check_convention(values["frame_convention"])
        self.rate = as_float("estimator_rate", values["estimator_rate"])
        if not self.rate > 0:
            raise ConfigError("estimator_rate", f"must be > 0 Hz, got {self.rate}")
        self.origin = (as_float("gps_origin_lat", values["gps_origin_lat"]),
                       as_float("gps_origin_lon", values["gps_origin_lon"]))
        self.params = GliderParams().replace({n: values[n] for n in VEHICLE_FIELDS})
        self.core = FlowEstimator(self.params, EstimatorConfig.from_dict({n: values[n] for n in CONFIG_FIELDS}))
        v = self.params.vehicle
        self.sensors = SensorSuite(self.params.sensors, v.rho, v.g)
        self.latest = {"imu": None, "pressure": None, "actuator_states": None, "gps": None}
        self.rejected = dict.fromkeys(self.latest, 0)
        self._used_imu, self._t_used = None, -math.inf
        self._resets = 0

        self._gradient_pub = self.create_publisher(Float64MultiArray, "flow_gradient", RELIABLE)
        self._current_pub = self.create_publisher(TwistWithCovarianceStamped, "current", RELIABLE)
        self._odom_pub = self.create_publisher(Odometry, "estimator/odom", RELIABLE)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", RELIABLE)
        for topic, kind, parse in (("imu", Imu, self._parse_imu), ("pressure", FluidPressure, self._parse_pressure),
                                   ("actuator_states", JointState, self._parse_actuators),
                                   ("gps", NavSatFix, self._parse_gps)):
            self.create_subscription(kind, topic, lambda msg, t=topic, f=parse: self._on_input(t, f, msg), RELIABLE)
        self.create_timer(1.0, self._on_report)
        self.add_on_set_parameters_callback(
            lambda ps: SetParametersResult(successful=False, reason=f"{ps[0].name}: fixed at start-up"))

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # ------------------------------------------------------------ inputs

    def _on_input(self, topic: str, parse, msg) -> None:
        """Keep (stamp, parsed value) of a valid message, count an invalid one; then try a measurement."""
        try:
            value = parse(msg)
        except (TypeError, ValueError, IndexError):
            value = None
        if value is None:
            self.rejected[topic] += 1
            return
        self.latest[topic] = (rc.seconds(msg.header.stamp), value)
        self._measure()

    def _parse_imu(self, msg: Imu):
        o, w, a = msg.orientation, msg.angular_velocity, msg.linear_acceleration
        q, omega, f = _vector([o.w, o.x, o.y, o.z], 4), _vector([w.x, w.y, w.z], 3), _vector([a.x, a.y, a.z], 3)
        if q is None or omega is None or f is None or abs(np.linalg.norm(q) - 1.0) > 1e-3:
            return None
        return (quat_from_ros(q, self.convention), body_vector_from_ros(omega, self.convention),
                body_vector_from_ros(f, self.convention))

    def _parse_pressure(self, msg: FluidPressure):
        p = float(msg.fluid_pressure)
        return p if math.isfinite(p) else None

    def _parse_actuators(self, msg: JointState):
        """All three joints by name; velocity optional (zero); ballast + m_b0 (absolute)."""
        names = list(msg.name)
        if not (all(n in names for n in rc.JOINT_NAMES) and len(set(names)) == len(names)
                and len(msg.position) == len(names) and len(msg.velocity) in (0, len(names))):
            return None
        index = [names.index(n) for n in rc.JOINT_NAMES]
        positions = _vector([msg.position[i] for i in index], 3)
        rates = _vector([msg.velocity[i] for i in index], 3) if len(msg.velocity) else np.zeros(3)
        if positions is None or rates is None:
            return None
        return positions + [0.0, 0.0, self.params.vehicle.m_b0], rates

    def _parse_gps(self, msg: NavSatFix):
        fix = _vector([msg.latitude, msg.longitude], 2)
        if fix is None or msg.status.status < 0 or abs(fix[0]) >= 90.0:
            return None
        return tuple(float(c) for c in local_from_geodetic(*fix, *self.origin))

    # ------------------------------------------------------------ filter and outputs

    def _measure(self) -> None:
        """One filter update when a new imu sample is due and pressure and actuators have caught up."""
        imu, pressure, actuators, gps = (self.latest[k] for k in ("imu", "pressure", "actuator_states", "gps"))
        if imu is None or pressure is None or actuators is None or imu is self._used_imu:
            return
        t, (q, omega, f) = imu
        tolerance = 0.5 / self.rate
        if pressure[0] < t - tolerance or actuators[0] < t - tolerance or t < self._t_used + 2 * tolerance:
            return
        self._used_imu, self._t_used = imu, t
        p = pressure[1]
        fix = gps[1] if gps is not None and abs(gps[0] - t) <= tolerance else None
        self.core.update(Measurement(t=t, q=q, omega=omega, specific_force=f, pressure=p,
                                     depth=float(self.sensors.depth_from_pressure(p)), actuators=actuators[1][0],
                                     actuator_rates=actuators[1][1], gps=fix))
        if self.core.n_resets > self._resets:
            self._resets = self.core.n_resets
            self.get_logger().warning(f"estimator reset: {self.core.last_reset_reason}")
        e = self.core.estimate()
        if all(np.all(np.isfinite(a)) for a in (e.G, e.G_std, e.current, e.current_cov, e.q, e.v_r)):
            self._publish(t, e)

    def _publish(self, t: float, e: FlowEstimate) -> None:
        world, body = frame_ids(self.convention)
        axes = np.abs(world_vector_to_ros(np.eye(3), self.convention)).T      # |T|: the axis permutation
        gradient = Float64MultiArray()
        gradient.layout.dim = [MultiArrayDimension(label="field", size=2, stride=18),
                               MultiArrayDimension(label="row", size=3, stride=9),
                               MultiArrayDimension(label="col", size=3, stride=3)]
        gradient.data = np.concatenate((gradient_to_ros(e.G, self.convention).reshape(9),
                                        (axes @ e.G_std @ axes.T).reshape(9))).tolist()
        self._gradient_pub.publish(gradient)

        current = TwistWithCovarianceStamped()
        current.header.stamp, current.header.frame_id = rc.stamp(t), world
        _set_twist(current.twist, world_vector_to_ros(e.current, self.convention),
                   world_vector_to_ros(e.omega_f, self.convention),
                   gradient_to_ros(e.current_cov, self.convention), gradient_to_ros(e.omega_f_cov, self.convention))
        self._current_pub.publish(current)

        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = rc.stamp(t), world, body
        o = odom.pose.pose.orientation
        o.w, o.x, o.y, o.z = (float(c) for c in quat_to_ros(e.q, self.convention))
        R = quat_to_rot(e.q)
        pose_cov = np.zeros((6, 6))
        pose_cov[:3, :3] = POSITION_VARIANCE * np.eye(3)
        pose_cov[3:, 3:] = gradient_to_ros(R @ e.attitude_cov @ R.T, self.convention)   # world-axes rotations
        odom.pose.covariance = pose_cov.reshape(36).tolist()
        S = body_vector_to_ros(np.eye(3), self.convention)                              # FRD -> body frame
        _set_twist(odom.twist, body_vector_to_ros(e.v_r, self.convention), body_vector_to_ros(e.omega, self.convention),
                   S @ e.v_r_cov @ S.T, S @ e.omega_cov @ S.T)
        self._odom_pub.publish(odom)

    def _on_report(self) -> None:
        d = self.core.estimate().diagnostics
        now = self._now()
        stale = [k for k in ("imu", "pressure", "actuator_states")
                 if self.latest[k] is None or self.latest[k][0] < now - 2.0]
        level = "ERROR" if stale else "WARN" if not d.running else "OK"
        message = (f"no recent {', '.join(stale)}" if stale else "paused (at the surface or waiting)"
                   if not d.running else "running")
        values = {**{f"rejected {k}": n for k, n in self.rejected.items()},
                  **{k: v for k, v in dataclasses.asdict(d).items() if k not in ("innovation_rms", "nis_bounds")},
                  "nis_bound_low": d.nis_bounds[0], "nis_bound_high": d.nis_bounds[1],
                  **{f"innovation_rms {i}": float(r) for i, r in enumerate(d.innovation_rms)}}
        self._diag_pub.publish(rc.diagnostics_msg(now, "estimator", level, message, values))


def _set_twist(twist, linear, angular, linear_cov, angular_cov) -> None:
    """Fill a geometry_msgs/TwistWithCovariance (cross-covariances zero)."""
    twist.twist.linear.x, twist.twist.linear.y, twist.twist.linear.z = (float(c) for c in linear)
    twist.twist.angular.x, twist.twist.angular.y, twist.twist.angular.z = (float(c) for c in angular)
    cov = np.zeros((6, 6))
    cov[:3, :3], cov[3:, 3:] = linear_cov, angular_cov
    twist.covariance = cov.reshape(36).tolist()


def main(argv=None) -> int:
    return spin(EstimatorNode, "estimator", argv)


if __name__ == "__main__":
    sys.exit(main())
