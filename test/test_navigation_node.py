"""The controller node as another ROS stack commands it (docs/ros.md, "Sending the glider somewhere"): a route
on ``waypoints`` (nav_msgs/Path) and a goal on ``goal_pose`` (geometry_msgs/PoseStamped) in the world frame,
``~/surface`` and ``~/resume`` (std_srvs/Trigger), its GPS fixes and altimeter; ``mission/status`` and
``navigation/odom`` out. Commands that make no sense are refused with a logged reason and change nothing."""
import math
from pathlib import Path as FilePath

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.parameter import Parameter
from sensor_msgs.msg import NavSatFix, Range
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from glider_control.ros.controller_node import RELIABLE, ControllerNode
from glider_control.trim import glide_trim
from glider_sim.flow import UniformFlow
from glider_sim.geodesy import geodetic_from_local
from glider_sim.params import GliderParams
from glider_sim.ros import convert as rc
from glider_sim.simulation import Simulation
from glider_sim.ros.tf import TF_QOS, tf_message
from ros_helpers import SensorFeed, all_finite, in_own_context, install_bundle, spin_until, stamp_seconds, tf_tree

ORIGIN = (54.2, 7.9)


def pose(x: float, y: float, frame: str = "map") -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    return msg


class Harness(SensorFeed):
    """A dive of the default vehicle feeding the controller node, with the navigation topics and services."""

    def __init__(self, context):
        params = GliderParams()
        trim = glide_trim(params, 0.35, math.radians(25.0))
        sim = Simulation(params, UniformFlow([0.0, 0.0, 0.0]), trim.state(X=(0.0, 0.0, 10.0)), 0.1, seed=1)
        self.controller = ControllerNode(context=context, parameter_overrides=[
            Parameter("use_sim_time", value=True), Parameter("gps_origin_lat", value=ORIGIN[0]),
            Parameter("gps_origin_lon", value=ORIGIN[1]), Parameter("dive_depth", value=60.0)])
        super().__init__(context, sim, self.controller, extra_publishers=(
            ("gps", NavSatFix), ("altimeter", Range), ("waypoints", Path), ("goal_pose", PoseStamped)))
        self.status, self.odom, self.tf, self.path, self.markers = [], [], [], [], []
        self.node.create_subscription(MarkerArray, "markers", self.markers.append, RELIABLE)
        self.node.create_subscription(Path, "navigation/path", self.path.append, RELIABLE)
        self.node.create_subscription(DiagnosticStatus, "mission/status", self.status.append, RELIABLE)
        self.node.create_subscription(Odometry, "navigation/odom", self.odom.append, RELIABLE)
        if tf_message() is not None:
            self.node.create_subscription(tf_message(), "/tf", self.tf.append, TF_QOS)
        self.services = {name: self.node.create_client(Trigger, f"controller/{name}") for name in ("surface", "resume")}
        self.wait_for_discovery()
        spin_until(self.executor, lambda: all(c.service_is_ready() for c in self.services.values()), 20.0,
                   "the controller's services")

    def run(self, seconds: float, **publish):
        """``seconds`` of flight at 10 Hz; ``publish``: topic -> message, sent once at the start."""
        for topic, msg in publish.items():
            self.pub[topic].publish(msg)
        for _ in range(round(seconds / 0.1)):
            self.publish_sensors(("imu", "pressure", "actuator_states"))
            self.sim.set_setpoint(self.controller.core.setpoint)
            self.sim.step()

    def call(self, name: str) -> Trigger.Response:
        future = self.services[name].call_async(Trigger.Request())
        spin_until(self.executor, future.done, 10.0, f"~/{name}")
        return future.result()

    def values(self) -> dict:
        return {kv.key: kv.value for kv in self.status[-1].values}


@pytest.fixture(scope="module")
def commanded():
    """One flight: garbage commands, a route, a goal, GPS and altimeter, surface and resume (TF too where the
    ros-cli bundle gives tf2_msgs)."""
    install_bundle()
    context = in_own_context(Harness)
    h = next(context)
    core, record = h.controller.core, {}
    try:
        h.run(3.0)
        record["before"] = {"route": core.navigator.route, "odom": list(h.odom)}
        empty = Path()
        empty.header.frame_id = "map"
        odom_frame = Path(poses=[pose(100.0, 100.0, "odom")])
        odom_frame.header.frame_id = "odom"
        nan = Path(poses=[pose(math.nan, 100.0)])
        nan.header.frame_id = "map"
        for msg in (empty, odom_frame, nan):
            h.run(1.0, waypoints=msg)
        h.run(1.0, goal_pose=pose(100.0, math.inf))
        h.run(1.0, goal_pose=pose(100.0, 100.0, ""))
        record["garbage"] = {"route": core.navigator.route, "state": core.state}
        route = Path(poses=[pose(300.0, 1000.0), pose(-200.0, 2000.0)])      # ENU: x east, y north
        route.header.frame_id = "map"
        h.run(3.0, waypoints=route)
        record["route"] = {"waypoints": core.navigator.route.waypoints.copy(), "status": h.values(),
                           "heading_ref": core.mission.heading_ref, "markers": h.markers[-1]}
        h.run(3.0, goal_pose=pose(-500.0, -500.0))
        record["goal"] = core.navigator.route.waypoints.copy()
        record["resume_underway"] = h.call("resume")
        sigma = [m.pose.covariance[0] for m in h.odom[-4:]]
        record["odom"] = {"sigma2": sigma, "last": h.odom[-1]}
        lat, lon = geodetic_from_local(250.0, -40.0, *ORIGIN)
        fix = rc.navsat_msg(h.sim.t, float(lat), float(lon), 4.0, "enu")
        h.run(3.0, gps=fix, altimeter=rc.range_msg(h.sim.t, 12.0, h.params.sensors, "enu"))
        record["fix"] = {"position": core.navigator.dead_reckoning.position.copy(),
                         "altitude": core.altitude(h.sim.t)}
        record["surface"] = [h.call("surface"), core.state, h.call("surface")]
        h.run(2.0)
        record["resume"] = [h.call("resume"), core.state]
        h.run(2.0)
        record["resume"].append(h.values()["behaviour"])
        record["status_all_finite"] = all(math.isfinite(float(kv.value)) for s in h.status for kv in s.values
                                          if kv.key not in ("behaviour", "reason"))
        record["odom_all_finite"] = all(all_finite(m) for m in h.odom)
        record["tf"], record["all_odom"], record["path"] = list(h.tf), list(h.odom), list(h.path)
    finally:
        context.close()
    return record


@pytest.mark.ros
def test_nonsense_commands_are_refused_and_change_nothing(commanded):
    """An empty path, a path or goal in another frame (``odom``, none), a non-finite position: refused; no
    route, the dive goes on."""
    assert commanded["before"]["route"] is None
    assert commanded["garbage"]["route"] is None and commanded["garbage"]["state"] == "DIVE"


@pytest.mark.ros
def test_a_path_replaces_the_route_and_the_status_says_where_to(commanded):
    """The Path's poses (ENU x east, y north) become the route (north, east); mission/status gives the
    waypoint, its range and bearing from the glider's own position, the current in use; the heading reference
    points at it (no current yet); a goal_pose replaces it by one point."""
    r = commanded["route"]
    assert np.allclose(r["waypoints"], [[1000.0, 300.0], [2000.0, -200.0]])
    status = r["status"]
    north, east = float(status["north"]), float(status["east"])
    assert status["waypoint"] == "0" and status["behaviour"] == "DIVE"
    assert float(status["waypoint_range"]) == pytest.approx(math.hypot(1000.0 - north, 300.0 - east), rel=1e-6)
    bearing = math.degrees(math.atan2(300.0 - east, 1000.0 - north))
    assert float(status["waypoint_bearing_deg"]) == pytest.approx(bearing % 360.0, abs=0.5)
    assert math.degrees(r["heading_ref"]) == pytest.approx(bearing, abs=0.5)
    assert float(status["current_north"]) == 0.0 and float(status["current_east"]) == 0.0
    assert np.allclose(commanded["goal"], [[-500.0, -500.0]])


@pytest.mark.ros
def test_the_own_position_grows_uncertain_underwater_and_a_fix_resets_it(commanded):
    """navigation/odom: the dead-reckoned position, its variance growing underwater (N5); a GPS fix puts the
    position at the fix (its latitude/longitude about the origin); an altimeter range gives an altitude."""
    sigma2 = commanded["odom"]["sigma2"]
    assert len(sigma2) == 4 and all(b > a for a, b in zip(sigma2, sigma2[1:]))
    last = commanded["odom"]["last"]
    assert last.header.frame_id == "map" and last.child_frame_id == "base_link"
    assert last.twist.covariance[0] == -1.0
    assert np.allclose(commanded["fix"]["position"], [250.0, -40.0], atol=1.0)     # then dead-reckoned 3 s
    assert 9.0 < commanded["fix"]["altitude"] < 12.0                               # the beam tilted, pitched
    assert commanded["status_all_finite"] and commanded["odom_all_finite"]


@pytest.mark.ros
def test_tf_is_the_dead_reckoning_continuous_in_odom_corrected_in_map(commanded):
    """REP-105 on /tf: map -> odom -> base_link, one parent each; odom -> base_link continuous (never more
    than 1 m per report at 0.35 m/s), map -> odom the fixes' correction (a jump at the fix, level, no
    rotation); their composition is navigation/odom's pose at the same stamp; quaternions normalised."""
    if not commanded["tf"]:
        pytest.skip("tf2_msgs does not import here (no ros-cli bundle beside the repository)")
    assert tf_tree(commanded["tf"]) == {"odom": "map", "base_link": "odom"}
    by_stamp = {}
    for msg in commanded["tf"]:
        for tr in msg.transforms:
            by_stamp.setdefault(stamp_seconds(tr), {})[tr.child_frame_id] = tr.transform
    odoms = {stamp_seconds(m): m for m in commanded["all_odom"]}
    assert len(by_stamp) >= 10 and set(by_stamp) <= set(odoms)
    steps, jumps = [], []
    previous = None
    for t in sorted(by_stamp):
        frames = by_stamp[t]
        m, b = frames["odom"], frames["base_link"]
        assert (m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w) == (0.0, 0.0, 0.0, 1.0) and m.translation.z == 0
        q = b.rotation
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
        p = odoms[t].pose.pose.position
        assert math.isclose(m.translation.x + b.translation.x, p.x, abs_tol=1e-9)
        assert math.isclose(m.translation.y + b.translation.y, p.y, abs_tol=1e-9)
        assert math.isclose(b.translation.z, p.z, abs_tol=1e-9)
        o = odoms[t].pose.pose.orientation
        assert np.allclose([q.x, q.y, q.z, q.w], [o.x, o.y, o.z, o.w], atol=1e-12)
        if previous is not None:
            steps.append(math.hypot(b.translation.x - previous[1].translation.x, b.translation.y - previous[1].translation.y))
            jumps.append(math.hypot(m.translation.x - previous[0].translation.x, m.translation.y - previous[0].translation.y))
        previous = (m, b)
    assert max(steps) < 1.0
    assert max(jumps) > 200.0 and sorted(jumps)[-2] < 1e-9          # one correction: the fix at (250, -40) m


@pytest.mark.ros
def test_the_own_track_is_a_path_of_the_own_positions(commanded):
    """navigation/path: every 10 s the pose of navigation/odom at that stamp (the fix's jump in it), in map."""
    odoms = {stamp_seconds(m): m.pose.pose for m in commanded["all_odom"]}
    last = commanded["path"][-1]
    assert len(last.poses) == len(commanded["path"]) >= 2 and last.header.frame_id == "map"
    assert np.allclose(np.diff([stamp_seconds(p) for p in last.poses]), 10.0)
    assert all(p.pose == odoms[stamp_seconds(p)] for p in last.poses)


@pytest.mark.ros
def test_markers_show_the_route_and_the_current_in_use(commanded):
    """markers: the route's waypoints at the surface (ENU: x east, y north), the one steered to red, the
    route's line; the current in use as an arrow from the own position (none measured yet: zero length)."""
    array = commanded["route"]["markers"]
    spheres = next(m for m in array.markers if m.ns == "waypoints" and m.type == m.SPHERE_LIST)
    assert [(p.x, p.y, p.z) for p in spheres.points] == [(300.0, 1000.0, 0.0), (-200.0, 2000.0, 0.0)]
    assert spheres.colors[0].g == pytest.approx(0.1) and spheres.colors[1].g == 1.0       # float32 colours
    arrow = next(m for m in array.markers if m.ns == "current_in_use")
    assert arrow.header.frame_id == "map" and arrow.points[0] == arrow.points[1]


@pytest.mark.ros
def test_surface_and_resume_are_served_with_their_reasons(commanded):
    """~/resume underway is refused; ~/surface goes to SURFACE (a second one refused, already there);
    ~/resume dives again."""
    assert not commanded["resume_underway"].success and "only SURFACE resumes" in commanded["resume_underway"].message
    first, state, second = commanded["surface"]
    assert first.success and state == "SURFACE" and not second.success and "SURFACE" in second.message
    resumed, state, behaviour = commanded["resume"]
    assert resumed.success and state == "DIVE" and behaviour == "DIVE"


@pytest.mark.ros
def test_a_scenarios_mission_file_and_origin_reach_the_controller_node():
    """bringup and the launch files give the controller a scenario's mission file (``mission_file``) and
    origin (``gps_origin_lat/lon``): the node flies the same mission as the headless controller."""
    import rclpy

    from glider_sim.apps.scenarios import load_checked, mission_config, node_parameters
    scn = load_checked("config/scenarios/nsb3.yaml")
    parameters = node_parameters(scn)["controller"]
    assert parameters["mission_file"].endswith("nsb3.mi") and "file" not in parameters
    assert (parameters["gps_origin_lat"], parameters["gps_origin_lon"]) == (54.35, 7.45)
    assert node_parameters(scn)["estimator"]["gps_origin_lat"] == 54.35
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = ControllerNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in
                                                                    parameters.items()])
        assert node.core.config == mission_config(scn)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.unit
def test_a_long_track_stays_whole_in_a_bounded_path():
    """Track: a pose every 10 s; past 1000 poses every other one dropped and the spacing doubled, so a 7 h
    track (2520 offers at 10 s) is at most 1000 poses, 40 s apart, from its start to its end."""
    from glider_sim.ros.track import MAX_POSES, Track

    class Node:
        def create_publisher(self, *args):
            self.sent = []
            return type("Publisher", (), {"publish": lambda _, m: self.sent.append(len(m.poses))})()

    node = Node()
    track = Track(node, "path")
    for k in range(2521):
        odom = Odometry()
        odom.header.stamp.sec = 10 * k
        track.offer(odom)
    poses = track._msg.poses
    stamps = [p.header.stamp.sec for p in poses]
    assert len(poses) <= MAX_POSES and track.every == 40.0 and stamps[0] == 0 and stamps[-1] >= 25200 - 40
    assert set(np.diff(stamps[:-1])) == {40} and max(node.sent) <= MAX_POSES + 1


@pytest.mark.unit
def test_the_rviz_view_shows_topics_the_nodes_publish():
    """config/glider.rviz (rviz:=true): a YAML document whose every display topic is one the nodes publish
    under /glider, in the fixed frame map."""
    import yaml

    from glider_sim.ros.convert import SIM_TOPICS
    view = yaml.safe_load((FilePath(__file__).parent.parent / "config" / "glider.rviz").read_text())
    manager = view["Visualization Manager"]
    assert manager["Global Options"]["Fixed Frame"] == "map"
    published = {f"/glider/{t}" for t in (*SIM_TOPICS, "ground_truth/path", "navigation/path", "navigation/odom",
                                          "markers", "robot_description")}
    topics = [d["Topic"]["Value"] if "Topic" in d else d["Description Topic"]["Value"] for d in manager["Displays"]
              if "Topic" in d or "Description Topic" in d]
    assert len(topics) == 5 and set(topics) <= published
