"""The simulator node: over DDS from a separate process (topics, types, rates, frames, commands, fuzz),
and in process (parameter checks, services, a blow-up), plus the message conversions of ros_convert."""
import math
import time

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry, Path
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, JointState, NavSatFix, NavSatStatus, Range
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from glider_sim import frames
from glider_sim.geodesy import local_from_geodetic
from glider_sim.ros import convert as rc
from glider_sim.model import N_STATE, OMEGA, POS, QUAT, VEL
from glider_sim.ros.simulator_node import Simulator
from glider_sim.errors import ConfigError
from glider_sim.params import GliderParams
from glider_sim.ros.tf import LATCHED, TF_QOS, tf_message
from ros_helpers import install_bundle, tf_tree, all_finite, ros_args, spin_for, spin_until, stamp_seconds, start, stop, write_scenario

NS = "/sim_test"
RELIABLE = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
BEST_EFFORT = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
TOPICS = {  # topic: (type, Hz in sim time, header frame_id)
    "imu": (Imu, 10.0, "base_link"),
    "pressure": (FluidPressure, 10.0, "base_link"),
    "actuator_states": (JointState, 10.0, "base_link"),
    "gps": (NavSatFix, 1.0, "base_link"),
    "altimeter": (Range, 1.0, "base_link"),
    "battery": (BatteryState, 1.0, "base_link"),
    "ground_truth/odom": (Odometry, 10.0, "map"),
    "ground_truth/current": (TwistStamped, 10.0, "map"),
    "ground_truth/flow_gradient": (Float64MultiArray, 10.0, None),
    "ground_truth/fix": (NavSatFix, 1.0, "base_link"),
    "ground_truth/path": (Path, 0.1, "map"),
    "/diagnostics": (DiagnosticArray, 1.0, None),
    "/clock": (Clock, 10.0, None),
}
P = GliderParams()
MU_TARGET = 0.5   # rad, the commanded roll of the moving mass
MALFORMED = [     # (names, positions): every kind of bad actuator_cmd
    (["moving_mass_roll"], [math.nan]),
    (["moving_mass_position"], [math.inf]),
    (["ballast_mass"], [-math.inf]),
    (["rudder", "elevator"], [0.1, 0.2]),
    (["moving_mass_roll", "moving_mass_position"], [0.1]),
    (["moving_mass_roll"], []),
    (["moving_mass_roll", "moving_mass_roll"], [0.1, 0.2]),
    ([], [0.3, 0.4]),
    (["moving_mass_roll"], [100.0]),            # out of range: clamped to mu_max
    (["ballast_mass", "moving_mass_position"], [1e308, -1e308]),
]


class Probe:
    """A node that records every simulator topic, with the order of arrival."""

    def __init__(self, node):
        self.node = node
        self.msgs = {topic: [] for topic in TOPICS}
        for topic, (kind, _, _) in TOPICS.items():
            qos = BEST_EFFORT if topic == "/clock" else RELIABLE
            name = topic if topic.startswith("/") else f"{NS}/{topic}"
            node.create_subscription(kind, name, lambda m, t=topic: self.msgs[t].append(m), qos)
        self.cmd = node.create_publisher(JointState, f"{NS}/actuator_cmd", RELIABLE)
        self.tf, self.markers = [], []
        node.create_subscription(MarkerArray, f"{NS}/markers", self.markers.append, RELIABLE)
        if tf_message() is not None:
            node.create_subscription(tf_message(), "/tf", self.tf.append, TF_QOS)

    def count(self, topic):
        return len(self.msgs[topic])


@pytest.fixture(scope="module")
def ros():
    rclpy.init()
    yield
    rclpy.shutdown()


@pytest.fixture(scope="module")
def live(ros, tmp_path_factory):
    """A simulator subprocess at 10x real time, probed for ~15 s of sim time, then commanded, then fuzzed.
    GPS fixes down to 50 m, so that the dive gives a steady 1 Hz of them; a sea floor at 25 m for the
    altimeter (no dropouts: a steady 1 Hz of ranges)."""
    tmp = tmp_path_factory.mktemp("sim")
    install_bundle()                 # tf2_msgs where the ros-cli bundle is beside the repository
    scenario = write_scenario(tmp / "scenario.yaml", bathymetry={"type": "constant", "depth": 25.0},
                              vehicle_overrides={"altimeter_dropout": 0.0})
    process = start("glider_sim.ros.simulator_node", *ros_args(NS, scenario=str(scenario), real_time_factor=10.0,
                                                 gps_max_depth=50.0), log=tmp / "simulator.log")
    node = rclpy.create_node("probe", namespace=NS)
    probe = Probe(node)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        spin_until(executor, lambda: probe.count("imu") >= 150 and probe.count("/diagnostics") >= 10,
                   60.0, "15 s of simulator output")
        spin_until(executor, lambda: probe.cmd.get_subscription_count() > 0, 20.0, "the actuator_cmd subscriber")
        commanded_at = probe.count("actuator_states")
        probe.cmd.publish(JointState(name=["moving_mass_roll"], position=[MU_TARGET]))
        spin_until(executor, lambda: probe.count("actuator_states") > commanded_at + 100, 30.0, "10 s after the command")
        fuzzed_at = {topic: probe.count(topic) for topic in TOPICS}
        for names, positions in MALFORMED:
            probe.cmd.publish(JointState(name=names, position=positions))
        spin_until(executor, lambda: probe.count("imu") > fuzzed_at["imu"] + 100, 30.0, "10 s after the fuzz")
        probe.cmd.publish(JointState(name=["moving_mass_roll"], position=[0.0]))   # a good command still works
        back_at = probe.count("actuator_states")
        spin_until(executor, lambda: probe.count("actuator_states") > back_at + 120, 30.0, "12 s after the last command")
        late = {"robot_description": [], "tf_static": []}          # subscribed after the fact: transient-local
        node.create_subscription(String, f"{NS}/robot_description", late["robot_description"].append, LATCHED)
        if tf_message() is not None:
            node.create_subscription(tf_message(), "/tf_static", late["tf_static"].append, LATCHED)
        spin_until(executor, lambda: late["robot_description"] and (tf_message() is None or late["tf_static"]),
                   20.0, "robot_description and /tf_static")
        exit_code = stop(process)
        yield {"msgs": probe.msgs, "tf": probe.tf, "markers": probe.markers, "tf_static": late["tf_static"],
               "robot_description": late["robot_description"][0].data, "commanded_at": commanded_at, "fuzzed_at": fuzzed_at, "back_at": back_at,
               "exit_code": exit_code, "log": (tmp / "simulator.log")}
    finally:
        stop(process)
        executor.remove_node(node)
        node.destroy_node()


@pytest.mark.system
def test_every_topic_has_its_type_rate_and_frame(live):
    for topic, (kind, rate, frame) in TOPICS.items():
        msgs = live["msgs"][topic]
        assert msgs, f"nothing received on {topic}"
        assert all(isinstance(m, kind) for m in msgs), topic
        if topic == "/clock":
            times = np.array([m.clock.sec + 1e-9 * m.clock.nanosec for m in msgs])
        elif topic == "ground_truth/flow_gradient":
            continue              # no header; its count must match the odometry's
        else:
            times = np.array([stamp_seconds(m) for m in msgs])
        measured = (len(times) - 1) / (times[-1] - times[0])     # messages per simulated second
        assert measured == pytest.approx(rate, rel=0.1), f"{topic}: {measured:.3f} Hz in sim time, want {rate}"
        if frame is not None:
            assert {m.header.frame_id for m in msgs} == {frame}, topic
    assert {m.child_frame_id for m in live["msgs"]["ground_truth/odom"]} == {"base_link"}
    gradients, odoms = live["msgs"]["ground_truth/flow_gradient"], live["msgs"]["ground_truth/odom"]
    assert abs(len(gradients) - len(odoms)) <= 2
    assert [(d.label, d.size, d.stride) for d in gradients[0].layout.dim] == [("row", 3, 9), ("col", 3, 3)]


@pytest.mark.system
def test_the_true_fix_is_the_true_position(live):
    """ground_truth/fix (REP-145 consumers read it): the odometry's position (map, ENU) as latitude, longitude
    of the GPS origin and altitude -depth, to a millimetre, exact (covariance 0, known)."""
    odoms = {stamp_seconds(m): m for m in live["msgs"]["ground_truth/odom"]}
    fixes = live["msgs"]["ground_truth/fix"]
    assert len(fixes) > 30
    for fix in fixes:
        p = odoms[stamp_seconds(fix)].pose.pose.position
        north, east = local_from_geodetic(fix.latitude, fix.longitude, 0.0, 0.0)
        assert abs(north - p.y) < 1e-3 and abs(east - p.x) < 1e-3 and abs(fix.altitude - p.z) < 1e-9
        assert fix.status.status == NavSatStatus.STATUS_FIX and list(fix.position_covariance) == [0.0] * 9
        assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN


@pytest.mark.system
def test_tf_holds_the_true_pose_beside_the_dead_reckoning(live):
    """/tf: map -> base_link_truth (beside the controller's map -> odom -> base_link, REP-105), at tf_rate
    (2 Hz: every fifth ground_truth/odom), the pose of ground_truth/odom at the same stamp, quaternions
    normalised."""
    if not live["tf"]:
        pytest.skip("tf2_msgs does not import here (no ros-cli bundle beside the repository)")
    assert tf_tree(live["tf"] + live["tf_static"]) == {
        "base_link_truth": "map", "moving_mass_carriage": "base_link", "moving_mass": "moving_mass_carriage",
        "rudder": "base_link", "wings": "base_link", "imu_link": "base_link", "pressure_link": "base_link",
        "gps_link": "base_link", "altimeter_link": "base_link"}
    odoms = {stamp_seconds(m): m.pose.pose for m in live["msgs"]["ground_truth/odom"]}
    transforms = [tr for msg in live["tf"] for tr in msg.transforms if tr.child_frame_id == "base_link_truth"]
    assert len(transforms) > 50 and np.allclose(np.diff([stamp_seconds(tr) for tr in transforms]), 0.5)
    for tr in transforms:
        pose, q = odoms[stamp_seconds(tr)], tr.transform.rotation
        assert (tr.transform.translation.x, tr.transform.translation.y, tr.transform.translation.z) == \
            (pose.position.x, pose.position.y, pose.position.z)
        assert math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0, rel_tol=1e-12)
        assert np.allclose([q.x, q.y, q.z, q.w], [pose.orientation.x, pose.orientation.y, pose.orientation.z,
                                                  pose.orientation.w], atol=1e-12)


@pytest.mark.system
def test_the_robot_description_and_its_joints_on_tf(live):
    """robot_description (transient-local: a subscriber after the fact gets it): a URDF whose joints are
    actuator_states' names with the vehicle's travel as limits (the default vehicle has no rudder: a fixed
    joint); /tf_static every fixed joint (transient-local too), so that TF holds every link of the URDF
    under its URDF parent; /tf the moving mass where actuator_states
    says it is, at its stamps."""
    import xml.etree.ElementTree as ET
    if not live["tf"]:
        pytest.skip("tf2_msgs does not import here (no ros-cli bundle beside the repository)")
    robot = ET.fromstring(live["robot_description"])
    joints = {j.get("name"): j for j in robot.iter("joint")}
    assert joints["moving_mass_position"].get("type") == "prismatic"
    limit = joints["moving_mass_position"].find("limit")
    assert (float(limit.get("lower")), float(limit.get("upper"))) == pytest.approx((P.actuators.r_px_min,
                                                                                    P.actuators.r_px_max))
    assert joints["moving_mass_roll"].get("type") == "revolute" and joints["rudder_angle"].get("type") == "fixed"
    assert set(rc.JOINT_NAMES) - set(joints) == {"ballast_mass"}             # a mass, not a joint
    links = {link.get("name") for link in robot.iter("link")}
    assert {"base_link", "imu_link", "pressure_link", "gps_link", "altimeter_link", "moving_mass"} <= links
    children = {j.find("child").get("link") for j in joints.values()}
    assert all(j.find("parent").get("link") in links and j.find("child").get("link") in links for j in joints.values())
    assert links - children == {"base_link"} and len(children) == len(joints)       # a tree rooted at base_link
    fixed = {j.find("child").get("link") for j in joints.values() if j.get("type") == "fixed"}
    assert {tr.child_frame_id for m in live["tf_static"] for tr in m.transforms} == fixed == \
        {"imu_link", "pressure_link", "gps_link", "altimeter_link", "wings", "rudder"}   # fixed joints: static
    assert not any(tr.child_frame_id in fixed for m in live["tf"] for tr in m.transforms)
    tree = tf_tree(live["tf"] + live["tf_static"])            # every link drawn where the URDF hangs it
    assert all(tree[j.find("child").get("link")] == j.find("parent").get("link") for j in joints.values())
    states = {stamp_seconds(m): m.position for m in live["msgs"]["actuator_states"]}
    carriage = [tr for m in live["tf"] for tr in m.transforms if tr.child_frame_id == "moving_mass_carriage"]
    assert len(carriage) > 50
    for tr in carriage:
        assert tr.transform.translation.x == states[stamp_seconds(tr)][0]


@pytest.mark.system
def test_markers_show_the_true_current_and_the_floor_under_the_track(live):
    """markers, every second of sim time: the true current as an arrow from the true position, 1000 s of
    drift long; the 25 m floor as a line under the poses of ground_truth/path."""
    from glider_sim.ros.markers import ARROW_SECONDS
    odoms = {stamp_seconds(m): m.pose.pose.position for m in live["msgs"]["ground_truth/odom"]}
    currents = {stamp_seconds(m): m.twist.linear for m in live["msgs"]["ground_truth/current"]}
    arrays = live["markers"]
    assert len(arrays) > 30
    stamps = [stamp_seconds(a.markers[0]) for a in arrays]
    assert np.allclose(np.diff(stamps), 1.0)
    for array in arrays:
        arrow = next(m for m in array.markers if m.ns == "current_truth")
        t = stamp_seconds(arrow)
        p, v = odoms[t], currents[t]
        a, b = arrow.points
        assert arrow.type == arrow.ARROW and arrow.header.frame_id == "map"
        assert np.allclose([a.x, a.y, a.z], [p.x, p.y, p.z], atol=1e-12)
        assert np.allclose([b.x - a.x, b.y - a.y, b.z - a.z], ARROW_SECONDS * np.array([v.x, v.y, v.z]), atol=1e-9)
    floor = next(m for m in arrays[-1].markers if m.ns == "sea_floor")
    path = live["msgs"]["ground_truth/path"][-1].poses
    assert len(floor.points) >= len(path) - 1 and {q.z for q in floor.points} == {-25.0}


@pytest.mark.system
def test_the_true_track_is_a_path_of_the_true_poses(live):
    """ground_truth/path: every 10 s of sim time the pose of ground_truth/odom at that stamp appended, the
    whole track so far in each message (frame map)."""
    odoms = {stamp_seconds(m): m.pose.pose for m in live["msgs"]["ground_truth/odom"]}
    paths = live["msgs"]["ground_truth/path"]
    assert len(paths) >= 4
    last = paths[-1]
    times = [stamp_seconds(p) for p in last.poses]
    assert len(last.poses) == len(paths) and np.allclose(np.diff(times), 10.0)
    for p in last.poses:
        assert p.pose == odoms[stamp_seconds(p)] and p.header.frame_id == "map"


@pytest.mark.system
def test_stamps_increase_in_sim_time(live):
    for topic in TOPICS:
        msgs = live["msgs"][topic]
        if topic == "/clock":
            times = [m.clock.sec + 1e-9 * m.clock.nanosec for m in msgs]
        elif topic == "ground_truth/flow_gradient":
            continue
        else:
            times = [stamp_seconds(m) for m in msgs]
        assert all(b > a for a, b in zip(times, times[1:])), f"{topic}: stamps not strictly increasing"
    gps = [stamp_seconds(m) for m in live["msgs"]["gps"]]
    assert np.allclose(np.diff(gps), 1.0), "GPS fixes every second while shallow enough"


@pytest.mark.system
def test_values_are_finite_and_covariances_set(live):
    for topic, msgs in live["msgs"].items():
        assert all(all_finite(m) for m in msgs), f"{topic}: a non-finite number was published"
    s = P.sensors
    imu = live["msgs"]["imu"][-1]
    assert np.allclose(imu.orientation_covariance, np.diag([s.attitude_noise ** 2] * 3).ravel())
    assert np.allclose(imu.angular_velocity_covariance, np.diag([s.gyro_noise ** 2] * 3).ravel())
    assert np.allclose(imu.linear_acceleration_covariance, np.diag([s.accel_noise ** 2] * 3).ravel())
    rho_g = P.vehicle.rho * P.vehicle.g
    assert live["msgs"]["pressure"][-1].variance == pytest.approx((rho_g * s.depth_noise) ** 2)
    ranges = [m.range for m in live["msgs"]["altimeter"][:live["commanded_at"] // 10]]
    assert all(s.altimeter_min_range <= r <= s.altimeter_max_range for r in ranges) and ranges[-1] < ranges[0] < 25.0
    assert live["msgs"]["altimeter"][0].radiation_type == Range.ULTRASOUND
    fix = live["msgs"]["gps"][0]
    assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert np.allclose(np.diag(np.reshape(fix.position_covariance, (3, 3))), s.gps_noise ** 2)
    # In a steady glide the accelerometer reads the reaction to gravity, g along the body's "up" as the
    # published attitude gives it (REP-145: +g up at rest in FLU); attitude noise 0.2 deg per axis.
    angles = []
    for m in live["msgs"]["imu"][:live["commanded_at"]]:
        o, f = m.orientation, m.linear_acceleration
        up_in_body = frames.quat_to_rot(np.array([o.w, o.x, o.y, o.z])).T @ [0.0, 0.0, 1.0]
        f = np.array([f.x, f.y, f.z])
        assert np.linalg.norm(f) == pytest.approx(P.vehicle.g, rel=0.01)
        angles.append(math.degrees(math.acos(np.clip(f @ up_in_body / np.linalg.norm(f), -1, 1))))
    assert np.mean(angles) < 0.5 and np.max(angles) < 1.5, (np.mean(angles), np.max(angles))


@pytest.mark.system
def test_commanded_setpoint_moves_the_actuator_within_the_servo_limits(live):
    states = live["msgs"]["actuator_states"][live["commanded_at"]:live["fuzzed_at"]["actuator_states"]]
    i = states[0].name.index("moving_mass_roll")
    mu = np.array([m.position[i] for m in states])
    mudot = np.array([m.velocity[i] for m in states])
    t = np.array([stamp_seconds(m) for m in states])
    a = P.actuators
    assert mu[-1] == pytest.approx(MU_TARGET, abs=1e-3), "the roll drive reaches its set-point"
    assert np.all(np.diff(mu) >= -1e-9), "no overshoot back from the set-point"
    assert np.all(np.abs(mudot) <= a.mu_rate_max * (1 + 1e-9))
    assert np.all(np.abs(np.diff(mudot) / np.diff(t)) <= a.mu_accel_max * (1 + 1e-6))
    assert np.max(mudot) == pytest.approx(a.mu_rate_max, rel=1e-3), "a 0.5 rad move reaches the rate limit"


@pytest.mark.system
def test_malformed_commands_are_refused_and_the_node_keeps_publishing(live):
    assert live["exit_code"] == 0, live["log"].read_text()[-3000:]
    msgs = live["msgs"]
    for topic in ("imu", "actuator_states", "ground_truth/odom"):
        assert len(msgs[topic]) > live["fuzzed_at"][topic] + 100, f"{topic} stopped after the fuzz"
    i = msgs["actuator_states"][0].name.index("moving_mass_roll")
    after = [m.position[i] for m in msgs["actuator_states"][live["fuzzed_at"]["actuator_states"]:live["back_at"]]]
    assert max(after) <= P.actuators.mu_max + 1e-9, "the out-of-range roll is clamped to the travel limit"
    assert max(after) == pytest.approx(P.actuators.mu_max, abs=1e-3), "and the clamped set-point is held"
    final = [m.position[i] for m in msgs["actuator_states"][-5:]]
    assert np.allclose(final, 0.0, atol=1e-3), "a good command after the fuzz is obeyed"
    warned = [s for m in msgs["/diagnostics"] for s in m.status if s.level == DiagnosticStatus.WARN]
    assert any("actuator_cmd" in s.message for s in warned), "the refusals are reported on /diagnostics"
    rtf = [float(kv.value) for m in msgs["/diagnostics"] for kv in m.status[0].values
           if kv.key == "real_time_factor achieved (wall clock)"]
    assert rtf and all(math.isfinite(r) for r in rtf)


# ---------------------------------------------------------------- in process

def make_sim(**parameters) -> Simulator:
    return Simulator(paced=False, namespace="/sim_inproc",
                     parameter_overrides=[Parameter(k, value=v) for k, v in parameters.items()])


@pytest.mark.ros
@pytest.mark.parametrize("parameters, field", [
    ({"m_p": -1.0}, "m_p"),
    ({"mu_min": 1.2}, "mu_min/mu_max"),
    ({"M_f": [1.0, 0.0, 0.0, 0.0, -2.0, 0.0, 0.0, 0.0, 1.0]}, "M_f"),
    ({"imu_rate": 3.0}, "imu_rate"),
    ({"physics_rate": 0.0}, "physics_rate"),
    ({"real_time_factor": -1.0}, "real_time_factor"),
    ({"real_time_factor": 1e-12}, "real_time_factor"),       # a timer period beyond int64 nanoseconds
    ({"real_time_factor": 1e-10}, "real_time_factor"),       # a step every 30 years
    ({"real_time_factor": 1e5}, "real_time_factor"),
    ({"physics_rate": 1e-12}, "physics_rate"),
    ({"battery_voltage": 1e6}, "battery_voltage"),
    ({"battery_capacity": 0.0}, "battery_capacity"),
    ({"frame_convention": "xyz"}, "frame_convention"),
    ({"tf_rate": 3.0}, "tf_rate"),
    ({"tf_rate": 0.0}, "tf_rate"),
    ({"flow": "{type: whirlpool}"}, "flow.type"),
    ({"flow": "no_such_flow"}, "flow"),
    ({"initial_actuators": [0.0, 0.0, 5.0]}, "initial_actuators"),
    ({"seed": -3}, "seed"),
])
def test_invalid_parameters_are_refused_at_start_up(ros, parameters, field):
    with pytest.raises(ConfigError) as error:
        make_sim(**parameters)
    assert error.value.key == field


@pytest.mark.ros
def test_invalid_parameter_change_is_refused_at_run_time(ros):
    sim = make_sim()
    try:
        result = sim.set_parameters([Parameter("mbar", value=-52.0)])[0]
        assert not result.successful and "mbar" in result.reason
        result = sim.set_parameters([Parameter("gps_rate", value=7.0)])[0]
        assert not result.successful and "gps_rate" in result.reason
        assert sim.get_parameter("mbar").value == P.vehicle.mbar
        assert sim.set_parameters([Parameter("truth_rate", value=5.0)])[0].successful
        assert sim.config.every["ground_truth"] == 2
    finally:
        sim.destroy_node()


@pytest.mark.ros
def test_flow_parameter_takes_names_files_and_inline_specs(ros, tmp_path):
    sim = make_sim(flow="shear")
    assert np.allclose(sim.sim.flow_sample().G[0][0, 2], 0.002)
    sim.destroy_node()
    sim = make_sim(flow='{"type": "uniform", "V": [0.3, 0.0, 0.0]}')
    assert np.allclose(sim.sim.flow_sample().V[0], [0.3, 0.0, 0.0])
    sim.destroy_node()


@pytest.mark.ros
def test_pause_and_reset_services(ros):
    sim = Simulator(paced=True, namespace="/sim_services", parameter_overrides=[
        Parameter("real_time_factor", value=0.0), Parameter("initial_position", value=[0.0, 0.0, 5.0])])
    client_node = rclpy.create_node("client", namespace="/sim_services")
    pause = client_node.create_client(SetBool, "simulator/pause")
    reset = client_node.create_client(Trigger, "simulator/reset")
    executor = SingleThreadedExecutor()
    executor.add_node(sim)
    executor.add_node(client_node)

    def call(client, request):
        future = client.call_async(request)
        spin_until(executor, future.done, 20.0, f"{client.srv_name}")
        return future.result()

    try:
        spin_until(executor, lambda: sim.sim.t > 2.0, 30.0, "2 s of simulation")
        assert call(pause, SetBool.Request(data=True)).success
        t_paused = sim.now()
        spin_for(executor, 0.3)
        assert sim.now() == t_paused, "no stepping while paused"
        assert call(pause, SetBool.Request(data=False)).success
        spin_until(executor, lambda: sim.now() > t_paused + 1.0, 30.0, "stepping again")
        assert call(pause, SetBool.Request(data=True)).success
        before = sim.now()
        assert call(reset, Trigger.Request()).success
        assert sim.sim.t == 0.0 and np.array_equal(sim.sim.x, sim.config.x0), "back to the initial state"
        assert sim.now() > before, "sim time (and /clock) keeps increasing across a reset"
        assert call(pause, SetBool.Request(data=False)).success
        spin_until(executor, lambda: sim.sim.t > 0.5, 30.0, "stepping after the reset")
    finally:
        for node in (sim, client_node):
            executor.remove_node(node)
            node.destroy_node()


@pytest.mark.ros
def test_an_unphysical_state_stops_stepping_with_the_reason(ros):
    # 15 m/s through the water is finite (no blow-up) but beyond any glider: checked at every whole second
    sim = make_sim(initial_velocity=[15.0, 0.0, 0.0], initial_position=[0.0, 0.0, 50.0])
    try:
        sim.publish()                                    # t = 0, a whole second
        assert sim.failure is not None and "unphysical state at t = 0.000 s" in sim.failure, sim.failure
        assert "moves at 15 m/s through the water" in sim.failure
        t = sim.now()
        sim.advance()
        assert sim.now() == t, "no more steps after an unphysical state"
    finally:
        sim.destroy_node()


@pytest.mark.ros
def test_a_blow_up_stops_stepping_and_reports_error(ros):
    sim = make_sim(initial_velocity=[1e200, 0.0, 0.0])
    node = rclpy.create_node("blowup_probe", namespace="/sim_inproc")
    seen = []
    for topic, (kind, _, _) in TOPICS.items():
        if not topic.startswith("/"):
            node.create_subscription(kind, f"/sim_inproc/{topic}", seen.append, RELIABLE)
    diagnostics = []
    node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, RELIABLE)
    executor = SingleThreadedExecutor()
    executor.add_node(sim)
    executor.add_node(node)
    try:
        sim.advance()
        assert sim.failure is not None and "non-finite" in sim.failure
        t = sim.now()
        sim.advance()
        assert sim.now() == t, "no more steps after a blow-up"
        time.sleep(1.0)
        sim.publish()                          # stopped: diagnostics only (1 Hz wall)
        spin_until(executor, lambda: diagnostics, 10.0, "diagnostics")
        assert diagnostics[-1].status[0].level == DiagnosticStatus.ERROR
        assert all(all_finite(m) for m in seen)
    finally:
        for n in (sim, node):
            executor.remove_node(n)
            n.destroy_node()


# ---------------------------------------------------------------- message conversions

def known_state() -> np.ndarray:
    """Rolled 20 deg to starboard, pitched 30 deg nose down, heading east; moving forward and sinking."""
    x = np.zeros(N_STATE)
    x[POS] = [100.0, 50.0, 20.0]                       # 100 m north, 50 m east, 20 m deep
    x[QUAT] = frames.euler_to_quat(math.radians(20.0), math.radians(-30.0), math.radians(90.0))
    x[VEL] = [0.3, 0.01, 0.02]
    x[OMEGA] = [0.01, -0.02, 0.03]
    return x


@pytest.mark.unit
def test_odometry_in_enu_flu_on_a_known_attitude():
    x = known_state()
    msg = rc.odometry_msg(12.5, x, "enu")
    assert (msg.header.frame_id, msg.child_frame_id) == ("map", "base_link")
    p = msg.pose.pose.position
    assert [p.x, p.y, p.z] == [50.0, 100.0, -20.0]
    o = msg.pose.pose.orientation
    R_ros = frames.quat_to_rot(np.array([o.w, o.x, o.y, o.z]))
    T, S = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]]), np.diag([1, -1, -1])
    assert np.allclose(R_ros, T @ frames.quat_to_rot(x[QUAT]) @ S, atol=1e-12)
    nose = R_ros @ [1.0, 0.0, 0.0]                     # FLU forward axis in ENU: east and down 30 deg
    assert np.allclose(nose, [math.cos(math.radians(30)), 0.0, -math.sin(math.radians(30))], atol=1e-12)
    left = R_ros @ [0.0, 1.0, 0.0]                     # left wing up 20 deg (roll to starboard), pointing north
    assert left[2] == pytest.approx(math.cos(math.radians(30)) * math.sin(math.radians(20)), abs=1e-12)
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    assert [v.x, v.y, v.z] == [0.3, -0.01, -0.02]
    assert [w.x, w.y, w.z] == [0.01, 0.02, -0.03]
    assert msg.header.stamp.sec == 12 and msg.header.stamp.nanosec == 500_000_000


@pytest.mark.unit
def test_ned_convention_passes_values_through():
    x = known_state()
    msg = rc.odometry_msg(0.0, x, "ned")
    assert (msg.header.frame_id, msg.child_frame_id) == ("map_ned", "base_link_frd")
    o = msg.pose.pose.orientation
    assert np.allclose([o.w, o.x, o.y, o.z], x[QUAT])
    assert [msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z] == list(x[POS])


@pytest.mark.unit
def test_current_and_gradient_in_map_axes():
    G = np.array([[0.0, 0.0, 0.002], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])   # dV_north/d(depth)
    msg = rc.gradient_msg(G, "enu")
    assert np.allclose(rc.gradient_from_msg(msg), [[0, 0, 0], [0, 0, -0.002], [0, 0, 0]])
    vortex = np.array([[0.0, -0.1, 0.0], [0.1, 0.0, 0.0], [0.0, 0.0, 0.0]])  # clockwise seen from above in NED
    twist = rc.current_msg(0.0, np.array([0.2, 0.1, 0.0]), vortex, "enu").twist
    assert [twist.linear.x, twist.linear.y, twist.linear.z] == [0.1, 0.2, 0.0]
    # NED half vorticity [0, 0, 0.1] (about down) is [0, 0, -0.1] about up in ENU
    assert [twist.angular.x, twist.angular.y, twist.angular.z] == pytest.approx([0.0, 0.0, -0.1])


@pytest.mark.unit
def test_a_message_filled_again_is_the_one_built_new():
    """The simulator fills each topic's last message again (convert's ``msg``): nothing of the earlier one stays."""
    x, y = known_state(), known_state()
    y[POS], y[QUAT] = [1.0, 2.0, 3.0], frames.euler_to_quat(0.1, 0.2, 0.3)
    V, G = np.array([0.2, 0.1, 0.0]), np.arange(9.0).reshape(3, 3) * 1e-3
    covariances = [np.eye(3) * c for c in (1e-4, 1e-6, 1e-2)]
    builders = [(rc.odometry_msg, (12.5, x, "enu"), (3.0, y, "ned")),
                (rc.current_msg, (12.5, V, G, "enu"), (3.0, -V, G.T, "ned")),
                (rc.gradient_msg, (G, "enu"), (G.T, "ned")),
                (rc.imu_msg, (12.5, x[QUAT], x[OMEGA], x[VEL], covariances, "enu"),
                 (3.0, y[QUAT], -x[OMEGA], -x[VEL], covariances[::-1], "ned")),
                (rc.pressure_msg, (12.5, 2e5, 4.0, "enu"), (3.0, 1e5, 1.0, "ned")),
                (rc.actuator_state_msg, (12.5, x[13:17], x[16:20], [1.0, 2.0, 3.0], 0.1, "enu"),
                 (3.0, y[16:20], y[13:17], [3.0, 2.0], 0.2, "ned")),
                (rc.navsat_msg, (12.5, 41.0, 2.0, 9.0, "enu"), (3.0, 40.0, 1.0, 4.0, "ned")),
                (rc.battery_msg, (12.5, 1e5, 2.0, 15.0, 100.0, "enu"), (3.0, 2e5, 1.0, 14.0, 90.0, "ned"))]
    for build, args, other in builders:
        assert build(*args, msg=build(*other)) == build(*args), build.__name__


@pytest.mark.unit
def test_setpoints_from_joint_states():
    current = np.array([0.01, 0.1, 1.2])
    m_b0 = 1.0
    sp, problems = rc.setpoint_from_joint_state(JointState(name=["ballast_mass"], position=[-0.2]), current, m_b0)
    assert np.allclose(sp, [0.01, 0.1, 0.8, 0.0]) and problems == []
    sp, problems = rc.setpoint_from_joint_state(
        JointState(name=["rudder", "moving_mass_position"], position=[1.0, -0.02]), current, m_b0)
    assert np.allclose(sp, [-0.02, 0.1, 1.2, 0.0]) and "rudder" in problems[0]
    for names, positions in MALFORMED[:3] + MALFORMED[4:8]:
        sp, problems = rc.setpoint_from_joint_state(JointState(name=names, position=positions), current, m_b0)
        assert sp is None and "refused" in problems[-1], (names, positions)
