"""``controller`` node: the ROS shell of ``glider_control.controller.Controller`` (INTERFACES.md).

Subscribes ``imu`` (sensor_msgs/Imu), ``pressure`` (sensor_msgs/FluidPressure)
and ``actuator_states`` (sensor_msgs/JointState, ballast relative to neutral),
``gps`` (sensor_msgs/NavSatFix) and ``altimeter`` (sensor_msgs/Range) for its
navigation, and the commands ``waypoints`` (nav_msgs/Path in the world frame:
the route replaced) and ``goal_pose`` (geometry_msgs/PoseStamped: fly to one
point); serves ``~/surface`` and ``~/resume`` (std_srvs/Trigger); publishes
``actuator_cmd`` (JointState positions by the same names) every
``1 / control_rate`` s, ``mission_state`` (std_msgs/String) on change and at
1 Hz, ``mission/status`` (diagnostic_msgs/DiagnosticStatus) and
``navigation/odom`` (nav_msgs/Odometry, its own position) at 1 Hz, and
``/diagnostics`` at 1 Hz. Parameters: the vehicle file's (the nominal vehicle
the controller believes), the mission's (``glide_angle_deg, speed,
heading_deg, dive_depth, climb_depth`` changeable at run time; an invalid or
infeasible change is refused with the reason), ``mission_file`` (a Slocum
``.mi``), ``gps_origin_lat``/``gps_origin_lon`` (deg: the local frame of the
fixes and a mission file's waypoints) and ``frame_convention`` of the
received messages. Inputs are stamped with the node clock on arrival (sim
time with ``use_sim_time``); malformed messages are counted and ignored, so
a stream of them ends in ABORT after ``sensor_timeout``, like a silent one; a
command that makes no sense is refused with the reason logged and changes
nothing.
"""
from __future__ import annotations

import dataclasses
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistWithCovarianceStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import FluidPressure, Imu, JointState, NavSatFix, Range
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from glider_sim.ros import convert as rc
from glider_sim.frames import (body_vector_from_ros, check_convention, gradient_from_ros, quat_from_ros,
                               world_vector_from_ros)
from glider_sim.errors import ConfigError, NumericalError
from glider_sim.params import GliderParams
from glider_sim.ros.declare import declare
from glider_sim.ros.parameters import WATER_DESCRIPTION, gps_origin, water_of
from glider_sim.ros.tf import Broadcaster, dead_reckoning
from glider_sim.ros.markers import Markers, own_markers
from glider_sim.ros.track import Track
from glider_sim.ros.spin import PUBLISHED, RELIABLE, spin

from glider_control import commands
from glider_control.controller import Controller
from glider_control.mission import RUNTIME_KEYS, MissionConfig
from glider_control.missionfile import mission_keys, read
from glider_sim.ros.glider_node import GliderNode

VEHICLE_FIELDS = tuple(GliderParams().flat())
# the mission's keys as parameters; its file and origin under their node names
MISSION_FIELDS = tuple(f.name for f in dataclasses.fields(MissionConfig) if f.name not in ("file", "origin"))
NODE_DEFAULTS = {"frame_convention": "enu", "water": "", "mission_file": "", "gps_origin_lat": 0.0,
                 "gps_origin_lon": 0.0, "frame_prefix": ""}
DESCRIPTIONS = {"frame_convention": "frame convention of the received messages: enu or ned",
                "mission_file": "a Slocum mission file (.mi, its .ma files in mafiles/): the mission keys it sets",
                "gps_origin_lat": "deg, latitude of the local frame's origin (GPS fixes, a mission file's waypoints)",
                "gps_origin_lon": "deg, longitude of the local frame's origin",
                "frame_prefix": "prefix of its TF frames odom, base_link (a fleet's vehicle: glider1/); map is shared"}


class ControllerNode(GliderNode):
    """Feeds the core controller from the sensor topics and publishes its set-points and state."""

    def __init__(self, **kwargs):
        super().__init__("controller", **kwargs)
        mission = dataclasses.asdict(MissionConfig())
        defaults = {**GliderParams().flat(), **{n: mission[n] for n in MISSION_FIELDS}, **NODE_DEFAULTS}
        for key in ("heading_schedule", "waypoints", "waypoints_latlon"):    # flat lists of pairs: double arrays
            defaults[key] = list(defaults[key])
        values = declare(self, defaults, lambda name:
                         "mission set-point (run-time)" if name in RUNTIME_KEYS else
                         "mission parameter" if name in MISSION_FIELDS else
                         WATER_DESCRIPTION if name == "water" else DESCRIPTIONS.get(name) or
                         "nominal vehicle parameter (config/glider.yaml)")
        self.convention = check_convention(values["frame_convention"])
        self.params = GliderParams().replace({n: values[n] for n in VEHICLE_FIELDS})
        self.origin = gps_origin(values["gps_origin_lat"], values["gps_origin_lon"])
        self.core = Controller(self.params, MissionConfig.from_mapping(
            {**{n: values[n] for n in MISSION_FIELDS}, "file": values["mission_file"], "origin": self.origin}),
            water_of(values["water"], self.params))
        if self.core.config.file:
            for line in mission_keys(read(self.core.config.file), self.origin)[1]:
                self.get_logger().warning(line)

        self._cmd_pub = self.create_publisher(JointState, "actuator_cmd", PUBLISHED)
        self._state_pub = self.create_publisher(String, "mission_state", PUBLISHED)
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", PUBLISHED)
        self.create_subscription(Imu, "imu", self._on_imu, RELIABLE)
        self.create_subscription(FluidPressure, "pressure", self._on_pressure, RELIABLE)
        self.create_subscription(JointState, "actuator_states", self._on_actuators, RELIABLE)
        self.create_subscription(NavSatFix, "gps", self._on_gps, RELIABLE)
        self.create_subscription(Range, "altimeter", self._on_altimeter, RELIABLE)
        self.create_subscription(TwistWithCovarianceStamped, "current", self._on_estimated_current, RELIABLE)
        self.create_subscription(Float64MultiArray, "flow_gradient", self._on_flow_gradient, RELIABLE)
        self._flow_gradient: np.ndarray | None = None         # the estimator's latest (NED, 1/s)
        self.create_subscription(Path, "waypoints", self._on_route, RELIABLE)
        self.create_subscription(PoseStamped, "goal_pose", self._on_route, RELIABLE)
        self.create_service(Trigger, "~/surface", lambda request, response: self._on_command(
            response, commands.surface, "surfacing, to stay there until ~/resume"))
        self.create_service(Trigger, "~/resume", lambda request, response: self._on_command(
            response, commands.resume, "diving again"))
        self._status_pub = self.create_publisher(DiagnosticStatus, "mission/status", PUBLISHED)
        self._odom_pub = self.create_publisher(Odometry, "navigation/odom", PUBLISHED)
        self._tf = Broadcaster(self, values["frame_prefix"])
        self._dead_reckoning = None          # its two transforms, filled again each report
        self._path = Track(self, "navigation/path")
        self._markers = Markers(self)
        self._estimate: np.ndarray | None = None               # the estimator's latest current (NED, m/s)
        self.create_timer(1.0 / self.core.config.control_rate, self._on_control)
        self.create_timer(1.0, self._on_report)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._published_state = None

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # ------------------------------------------------------------ inputs

    def _on_imu(self, msg: Imu) -> None:
        o, w = msg.orientation, msg.angular_velocity
        q = quat_from_ros(np.array([o.w, o.x, o.y, o.z]), self.convention)
        self.core.on_imu(self._now(), q, body_vector_from_ros(np.array([w.x, w.y, w.z]), self.convention))

    def _on_pressure(self, msg: FluidPressure) -> None:
        self.core.on_pressure(self._now(), msg.fluid_pressure)

    def _on_actuators(self, msg: JointState) -> None:
        """All three joints by name (others ignored); velocity optional (zero); ballast + m_b0."""
        actuators = rc.actuators_from_joint_state(msg, self.params.vehicle.m_b0)
        self.core.on_actuators(self._now(), *(actuators if actuators is not None else (None, None)))

    def _on_gps(self, msg: NavSatFix) -> None:
        fix = rc.fix_from_navsat(msg, self.origin)
        if fix is not None:
            self.core.on_gps(self._now(), fix)

    def _on_altimeter(self, msg: Range) -> None:
        self.core.on_altimeter(self._now(), msg.range)

    def _on_flow_gradient(self, msg: Float64MultiArray) -> None:
        try:
            G = rc.gradient_from_msg(msg)
        except ValueError:                        # a layout that does not fit its data
            return
        if G.shape == (2, 3, 3):
            self._flow_gradient = gradient_from_ros(G[0], self.convention)

    def _on_estimated_current(self, msg: TwistWithCovarianceStamped) -> None:
        """The estimator's current with its latest flow gradient: the profile the mission may steer by."""
        v = msg.twist.twist.linear
        self._estimate = world_vector_from_ros(np.array([v.x, v.y, v.z]), self.convention)
        covariance = np.reshape(msg.twist.covariance, (6, 6))[:3, :3]
        axes = np.abs(world_vector_from_ros(np.eye(3), self.convention))      # the axis permutation
        if self._flow_gradient is not None:
            self.core.on_current(self._now(), world_vector_from_ros(np.array([v.x, v.y, v.z]), self.convention),
                                 self._flow_gradient, axes @ covariance @ axes.T)

    # ------------------------------------------------------------ commands

    def _on_route(self, msg: Path | PoseStamped) -> None:
        """A new route (Path) or one goal (PoseStamped); refused with the reason logged, nothing changed."""
        try:
            points = rc.points_from_path(msg, self.convention)
            commands.route(self.core, self._now(), points)
        except ConfigError as e:
            self.get_logger().warning(f"refused: {e}")
            return
        self.get_logger().info(f"route of {len(points)} waypoint(s) (north, east m): {np.round(points, 1).tolist()}")

    def _on_command(self, response, command, done: str):
        """A Trigger service: the command run now; refused (success false) with the reason."""
        try:
            command(self.core, self._now())
        except ConfigError as e:
            response.success, response.message = False, str(e)
            self.get_logger().warning(f"refused: {e}")
            return response
        response.success, response.message = True, done
        self.get_logger().info(done)
        return response

    # ------------------------------------------------------------ outputs

    def _on_control(self) -> None:
        t = self._now()
        setpoint = self.core.command(t)
        self._cmd_pub.publish(rc.joint_state_cmd(t, setpoint, self.params.vehicle.m_b0))
        if self.core.state != self._published_state:
            self.get_logger().info(f"mission state {self._published_state} -> {self.core.state}: "
                                   f"{self.core.mission.reason}")
            self._publish_state()

    def _publish_state(self) -> None:
        self._published_state = self.core.state
        self._state_pub.publish(String(data=self.core.state))

    def _on_report(self) -> None:
        self._publish_state()
        t = self._now()
        status = commands.mission_status(self.core, t)
        self._status_pub.publish(rc.diagnostic_status("mission", "ERROR" if status["behaviour"] == "ABORT" else "OK",
                                                      f"{status['behaviour']}: {status['reason']}", status,
                                                      self.get_namespace()))
        if self.core.observer.q is not None and self.core.pressure.value is not None:
            position = np.array([status["north"], status["east"], self.core.pressure.value[0]])
            odom = rc.navigation_odom_msg(t, position, (status["position_std"], self.params.sensors.depth_noise),
                                          self.core.observer.q, self.convention)
            self._odom_pub.publish(odom)
            self._path.offer(odom)
            own_markers(self._markers, t, position, self.core.navigator.route, np.array(
                [status["current_north"], status["current_east"]], dtype=float), self._estimate, self.convention)
            self._dead_reckoning = dead_reckoning(t, position, self.core.navigator.dead_reckoning.odom,
                                                  self.core.observer.q, self.convention, self._tf.frame,
                                                  self._dead_reckoning)
            self._tf.send(self._dead_reckoning)
        status = self.core.status()
        level = "ERROR" if status["state"] == "ABORT" else "WARN" if status["saturated"] else "OK"
        self._diag_pub.publish(rc.diagnostics_msg(self._now(), "controller", level,
                                                  f"{status['state']}: {status['reason']}", status,
                                                  self.get_namespace()))

    # ------------------------------------------------------------ run-time parameters

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        changes = {}
        for p in parameters:
            if p.name in RUNTIME_KEYS:
                changes[p.name] = p.value
            elif p.name in VEHICLE_FIELDS or p.name in MISSION_FIELDS or p.name in NODE_DEFAULTS:
                return SetParametersResult(successful=False, reason=f"{p.name}: fixed at start-up "
                                           f"(run-time changeable: {', '.join(RUNTIME_KEYS)})")
        if changes:
            try:
                self.core.set_setpoint(**changes)
            except (ConfigError, NumericalError) as e:
                return SetParametersResult(successful=False, reason=str(e))
            self.get_logger().info(f"set-points changed: {changes}")
        return SetParametersResult(successful=True)


def main(argv=None) -> int:
    return spin(ControllerNode, "controller", argv)


if __name__ == "__main__":
    sys.exit(main())
