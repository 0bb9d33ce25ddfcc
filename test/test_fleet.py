"""Fleets (issue 13 item 1): the schema of ``vehicles:`` and three gliders through ``bringup`` over DDS.

Three gliders in one sheared current, each with its own start, heading and dive depth, one controller
and one estimator each, one ``/clock``: every vehicle's depth follows its own mission to the surface
with no ABORT, the three tracks differ as their starts and headings do, and a vehicle flown alone in the
fleet's flow follows the same trajectory, bit for bit, as in the fleet.
"""
import subprocess
import sys

import numpy as np
import pytest
import yaml
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from glider_sim.errors import ConfigError
from glider_sim.fleet import DEFAULT_NAMESPACE, load_fleet, parse_fleet
from glider_sim.share import share_dir
from ros_helpers import REPO, install_bundle, ros_env

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
DURATION = 450.0            # s: the deepest dive (25 m) and the climb back to the surface
DT = 0.1
SENSOR_TOPICS = ("imu", "pressure", "actuator_states", "ground_truth/odom", "ground_truth/current",
                 "ground_truth/flow_gradient")
START = {"euler_deg": [0.0, -20.0, 0.0], "velocity": [0.3, 0.0, 0.0], "velocity_frame": "relative_to_flow",
         "actuators": {"r_px": 0.0103, "mu": 0.0, "m_b": 1.25}}
# namespace -> (start north, east (m), heading (deg), dive depth (m), glide angle (deg))
VEHICLES = {"/glider1": (0.0, 0.0, 0.0, 20.0, 25.0),
            "/glider2": (300.0, 0.0, 90.0, 25.0, 25.0),
            "/glider3": (0.0, 300.0, 180.0, 15.0, 30.0)}


def fleet_doc(namespaces=tuple(VEHICLES)) -> dict:
    """A one-cycle fleet in the default scenario's sheared current (the shipped fleet.yaml, shorter)."""
    doc = yaml.safe_load((share_dir() / "config" / "scenarios" / "fleet.yaml").read_text())
    doc.update(vehicle="config/glider.yaml", duration=DURATION, dt=DT)
    doc["mission"] = {**doc["mission"], "cycles": 1}
    doc["vehicles"] = []
    for ns in namespaces:
        north, east, heading, depth, angle = VEHICLES[ns]
        doc["vehicles"].append({
            "namespace": ns, "seed": list(VEHICLES).index(ns),
            "initial": {**START, "position": [north, east, 1.0], "euler_deg": [0.0, -20.0, heading]},
            "mission": {"heading_deg": heading, "dive_depth": depth, "glide_angle_deg": angle}})
    return doc


# ------------------------------------------------------------------ the schema


@pytest.mark.unit
def test_shipped_fleet_has_three_gliders_in_one_flow():
    fleet = load_fleet("fleet")
    assert [v.namespace for v in fleet.vehicles] == ["/glider1", "/glider2", "/glider3"]
    flows = {id(v.scenario.flow) for v in fleet.vehicles}
    assert len(flows) == 1, "the vehicles of a fleet must share one flow"
    starts = np.array([v.scenario.x0[:3] for v in fleet.vehicles])
    assert len({tuple(s) for s in starts}) == 3, f"the three gliders start at the same place: {starts}"
    depths = [v.scenario.mission["dive_depth"] for v in fleet.vehicles]
    assert depths == [60, 100, 40], f"dive depths {depths}: the per-vehicle mission is not merged over the fleet's"


@pytest.mark.unit
def test_a_scenario_without_vehicles_is_a_fleet_of_one():
    fleet = load_fleet("default")
    assert [v.namespace for v in fleet.vehicles] == [DEFAULT_NAMESPACE]


@pytest.mark.unit
@pytest.mark.parametrize("change, field", [
    (lambda d: d["vehicles"][1].pop("namespace"), "vehicles[1].namespace"),
    (lambda d: d["vehicles"][1].update(namespace="glider2"), "vehicles[1].namespace"),
    (lambda d: d["vehicles"][2].update(namespace="/glider1"), "vehicles[2].namespace"),
    (lambda d: d["vehicles"][2].update(namespace="/glider1/sub"), "vehicles[2].namespace"),
    (lambda d: d["vehicles"][0].update(flow={"type": "uniform", "V": [0, 0, 0]}), "vehicles[0].flow"),
    (lambda d: d["vehicles"][2]["initial"].update(position=[0, 0, 20000]), "vehicles[2].initial.position"),
    (lambda d: d["vehicles"][1].update(vehicle={"K_D0": -1.0}), "vehicles[1].vehicle.K_D0"),
    (lambda d: d["vehicles"][0].update(seed=-3), "vehicles[0].seed"),
    (lambda d: d["vehicles"][0].update(seed=2 ** 64), "vehicles[0].seed"),        # rclpy: OverflowError
    (lambda d: d["vehicles"][0].update(seed=2 ** 32), "vehicles[0].seed"),
    (lambda d: d["vehicles"][1].update(namespace="/" + "g" * 299), "vehicles[1].namespace"),   # rclpy: Invalid...
    (lambda d: d["vehicles"][1].update(namespace="/glid\u00e9r"), "vehicles[1].namespace"),
    (lambda d: d["vehicles"][1].update(namespace="/glider2/"), "vehicles[1].namespace"),
    (lambda d: d["vehicles"][0].update(mission=[1, 2]), "vehicles[0].mission"),
    (lambda d: d.update(vehicles=[]), "vehicles"),
    (lambda d: d.update(dt=-1.0), "dt"),
])
def test_a_bad_vehicle_entry_is_refused_naming_its_key(change, field):
    doc = fleet_doc()
    change(doc)
    with pytest.raises(ConfigError) as e:
        parse_fleet(doc)
    assert e.value.key == field, f"refused as {e.value.key!r} ({e.value}), expected {field!r}"
    assert "\n" not in str(e.value)


@pytest.mark.unit
def test_the_longest_namespace_accepted_is_a_ros_namespace_with_room_for_the_names_below():
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from rclpy.validate_namespace import validate_namespace
    from glider_sim.checks import MAX_SEED
    from glider_sim.fleet import MAX_NAMESPACE_LENGTH
    doc = fleet_doc()
    longest = "/" + "g" * (MAX_NAMESPACE_LENGTH - 1)
    doc["vehicles"][0].update(namespace=longest, seed=MAX_SEED)
    assert parse_fleet(doc).vehicles[0].namespace == longest
    validate_namespace(longest)
    validate_full_topic_name(longest + "/controller/describe_parameters")


@pytest.mark.system
def test_bringup_refuses_a_bad_fleet_in_one_line(tmp_path):
    doc = fleet_doc()
    doc["vehicles"][1]["namespace"] = "/glider1"
    path = tmp_path / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = subprocess.run([sys.executable, "-m", "glider_sim.apps.bringup", str(path), "--out", str(tmp_path / "o")],
                            env=ros_env(), cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 2, result.stderr[-2000:]
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "vehicles[1].namespace" in lines[0], result.stderr


# ------------------------------------------------------------------ three gliders over DDS


def bringup(doc: dict, out, *options: str) -> subprocess.CompletedProcess:
    out.mkdir(parents=True, exist_ok=True)
    path = out / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = subprocess.run([sys.executable, "-m", "glider_sim.apps.bringup", str(path), "--out", str(out),
                             "--no-plots", *options], env=ros_env(), cwd=REPO, capture_output=True, text=True,
                            timeout=900)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
    return result


def read_bag(bag) -> tuple[dict, dict]:
    """({topic: [raw bytes]}, {topic: [deserialised message]}) of the topics the checks read."""
    raw, msgs = {}, {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, _, data in reader.messages():
            raw.setdefault(connection.topic, []).append(bytes(data))
            if connection.topic.endswith(("/ground_truth/odom", "/mission_state")) or connection.topic in (
                    "/clock", "/diagnostics"):
                msgs.setdefault(connection.topic, []).append(reader.deserialize(data, connection.msgtype))
    return raw, msgs


@pytest.fixture(scope="module")
def fleet_run(tmp_path_factory):
    install_bundle()                 # tf2_msgs where the ros-cli bundle is beside the repository: TF in the bag
    out = tmp_path_factory.mktemp("fleet")
    bringup(fleet_doc(), out)
    return read_bag(out / "bag")


@pytest.fixture(scope="module")
def lone_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("lone")
    bringup(fleet_doc(namespaces=("/glider2",)), out, "--no-estimator")
    return read_bag(out / "bag")


def track(msgs, ns) -> np.ndarray:
    """(N, 3) ENU positions of ``ns``'s centre of buoyancy: east, north, up (m)."""
    return np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z]
                     for m in msgs[f"{ns}/ground_truth/odom"]])


@pytest.mark.system
def test_one_clock_and_every_vehicle_topic(fleet_run):
    raw, msgs = fleet_run
    steps = round(DURATION / DT)
    clock = [m.clock.sec + m.clock.nanosec * 1e-9 for m in msgs["/clock"]]
    assert len(clock) == steps + 1, f"/clock: {len(clock)} messages for {steps + 1} steps (one clock for all)"
    assert np.allclose(np.diff(clock), DT), "/clock does not advance one step per message"
    for ns in VEHICLES:
        for topic in SENSOR_TOPICS:
            n = len(raw.get(f"{ns}/{topic}", []))
            assert n == steps + 1, f"{ns}/{topic}: {n} messages, expected {steps + 1}"
        for topic in ("actuator_cmd", "mission_state", "flow_gradient", "estimator/odom"):
            assert raw.get(f"{ns}/{topic}"), f"{ns}/{topic} is not in the bag: its controller or estimator did not run"
    reporters = {(s.hardware_id, s.name) for m in msgs["/diagnostics"] for s in m.status}
    expected = {(ns, name) for ns in VEHICLES for name in ("simulator: physics", "controller", "estimator")}
    assert expected <= reporters, f"/diagnostics without {sorted(expected - reporters)} (hardware_id: the vehicle)"


@pytest.mark.system
def test_each_vehicles_tf_frames_carry_its_namespace(fleet_run):
    """One TF tree for the fleet: map shared, every other frame of a vehicle prefixed with its namespace
    (glider1/odom, glider1/base_link, glider1/base_link_truth, ...), one parent each, no loop."""
    from glider_sim.ros.tf import tf_message
    from ros_helpers import tf_tree
    raw, _ = fleet_run
    if tf_message() is None:
        pytest.skip("tf2_msgs does not import here (no ros-cli bundle beside the repository)")
    tree = tf_tree([TYPESTORE.deserialize_cdr(data, "tf2_msgs/msg/TFMessage") for topic in ("/tf", "/tf_static")
                    for data in raw[topic]])
    for ns in VEHICLES:
        p = ns.strip("/") + "/"
        assert {tree[p + "odom"], tree[p + "base_link"], tree[p + "base_link_truth"]} == {"map", p + "odom"}
        assert tree[p + "imu_link"] == tree[p + "rudder"] == tree[p + "wings"] == p + "base_link"
    assert len(tree) == 11 * len(VEHICLES)


@pytest.mark.system
def test_each_vehicle_flies_its_own_mission_to_the_surface(fleet_run):
    _, msgs = fleet_run
    for ns, (_, _, _, dive_depth, _) in VEHICLES.items():
        states = [m.data for m in msgs[f"{ns}/mission_state"]]
        assert "ABORT" not in states, f"{ns} aborted: {states}"
        assert states[-1] == "SURFACE", f"{ns} did not complete its mission in {DURATION:g} s: last state {states[-1]}"
        depth = -track(msgs, ns)[:, 2]
        assert abs(depth.max() - dive_depth) < 2.0, \
            f"{ns}: deepest point {depth.max():.1f} m, its mission dives to {dive_depth:g} m"
        assert depth[-1] < 6.0, f"{ns}: ends at {depth[-1]:.1f} m, not back at the surface"


@pytest.mark.system
def test_the_tracks_differ_as_the_headings_and_starts_do(fleet_run):
    _, msgs = fleet_run
    for ns, (north, east, heading, _, _) in VEHICLES.items():
        p = track(msgs, ns)
        assert np.allclose(p[0, :2], [east, north], atol=0.01), f"{ns} starts at E/N {p[0, :2]}, not {east, north}"
        moved = p[-1, :2] - p[0, :2]
        through_water = moved - np.array([0.05, 0.10]) * DURATION      # less the surface current's drift (E, N)
        direction = np.degrees(np.arctan2(through_water[0], through_water[1])) % 360.0
        off = (direction - heading + 180.0) % 360.0 - 180.0
        assert abs(off) < 20.0, f"{ns} went {direction:.0f} deg through the water, its mission heading is {heading:g}"
    ends = [track(msgs, ns)[-1, :2] for ns in VEHICLES]
    gaps = [np.linalg.norm(a - b) for i, a in enumerate(ends) for b in ends[i + 1:]]
    assert min(gaps) > 100.0, f"two gliders end within {min(gaps):.0f} m of each other: {ends}"


@pytest.mark.system
def test_a_vehicle_alone_in_the_fleets_flow_flies_the_same_trajectory(fleet_run, lone_run):
    fleet_raw, _ = fleet_run
    lone_raw, _ = lone_run
    for topic in ("ground_truth/odom", "actuator_cmd", "imu"):
        a, b = fleet_raw[f"/glider2/{topic}"], lone_raw[f"/glider2/{topic}"]
        assert len(a) == len(b), f"/glider2/{topic}: {len(a)} messages in the fleet, {len(b)} alone"
        first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        assert first is None, f"/glider2/{topic}: message {first} differs between the fleet and the lone run"


# ------------------------------------------------------------------ the fleet simulator on its own


@pytest.mark.system
def test_fleet_simulator_publishes_every_vehicle_on_one_clock(tmp_path):
    """``fleet_simulator`` as the launch file starts it: one process, the only /clock publisher, each
    vehicle's sensors under its namespace stamped on that clock, one step apart."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    from glider_sim.ros.spin import RELIABLE
    from ros_helpers import ros_args, spin_until, stamp_seconds, start, stop

    path = tmp_path / "fleet.yaml"
    path.write_text(yaml.safe_dump(fleet_doc()))
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    node = rclpy.create_node("fleet_probe", namespace="/fleet_probe", context=context)
    imu = {ns: [] for ns in VEHICLES}
    for ns in VEHICLES:
        node.create_subscription(Imu, f"{ns}/imu", imu[ns].append, RELIABLE)
    clocks = []
    node.create_subscription(Clock, "/clock", clocks.append, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    executor.add_node(node)
    log = tmp_path / "fleet_simulator.log"
    process = start("glider_sim.ros.fleet_simulator", *ros_args("/", scenario=str(path), real_time_factor=10.0), log=log)
    try:
        spin_until(executor, lambda: all(len(m) >= 20 for m in imu.values()), 90.0, "imu of every vehicle")
        assert process.poll() is None, log.read_text()
        publishers = {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in node.get_publishers_info_by_topic("/clock")}
        assert publishers == {"/fleet_simulator"}, f"/clock publishers: {publishers}"
        for ns, msgs in imu.items():
            stamps = np.array([stamp_seconds(m) for m in msgs])
            assert np.allclose(np.diff(stamps), DT), f"{ns}: imu stamps not one step apart: {np.diff(stamps)}"
        # /clock goes out before a step's data, but the probe may take a step's imu before its /clock:
        # the clock must reach the vehicles' last stamps soon after (1 s wall: 10 s simulated at 10x)
        lasts = [stamp_seconds(msgs[-1]) for msgs in imu.values()]

        def latest():
            return max(c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks)

        spin_until(executor, lambda: latest() >= max(lasts) - 1e-6, 1.0,
                   f"the fleet's clock to reach the vehicles' stamps {lasts}")
        # on the fleet's time grid (the probe may join after the initial states of t = 0 went out)
        steps = {ns: np.array([stamp_seconds(m) for m in msgs]) / DT for ns, msgs in imu.items()}
        assert all(np.allclose(k, np.round(k), atol=1e-6) for k in steps.values()), steps
    finally:
        code = stop(process)
        executor.remove_node(node)
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert code == 0, log.read_text()


@pytest.mark.ros
def test_a_reset_vehicle_publishes_its_initial_state_first_the_others_fly_on(tmp_path):
    """A fleet vehicle reset by ``~/reset`` publishes its initial state at the fleet's next step and then
    flies the same trajectory again, as a lone simulator does (it used to take a step first, so its new
    initial state never went out); the other vehicle flies on. In one process, ticked by hand."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from nav_msgs.msg import Odometry
    from std_srvs.srv import Trigger

    from glider_sim.ros.fleet_simulator import FleetSimulator
    from glider_sim.ros.spin import RELIABLE
    from ros_helpers import spin_until, stamp_seconds

    path = tmp_path / "fleet.yaml"
    path.write_text(yaml.safe_dump(fleet_doc(("/glider1", "/glider2"))))
    context = rclpy.Context()
    rclpy.init(context=context)
    fleet = FleetSimulator(load_fleet(path), paced=False, context=context, vehicle_kwargs={"context": context})
    probe = rclpy.create_node("reset_probe", context=context)
    odom = {ns: [] for ns in ("/glider1", "/glider2")}
    for ns, msgs in odom.items():
        probe.create_subscription(Odometry, f"{ns}/ground_truth/odom", msgs.append, RELIABLE)
    executor = SingleThreadedExecutor(context=context)
    for node in (fleet, *fleet.vehicles, probe):
        executor.add_node(node)
    before, after = 25, 20                           # steps before the reset, steps after it (fewer)
    try:
        publishers = [p for v in fleet.vehicles for p in v.publishers if p.topic_name.endswith("/ground_truth/odom")]
        spin_until(executor, lambda: all(p.get_subscription_count() for p in publishers)
                   and all(s.get_publisher_count() for s in probe.subscriptions),
                   10.0, "DDS to match the odometry both ways")      # a message sent before is lost
        for k in range(before + 1 + after):
            if k == before + 1:
                fleet.vehicles[0]._on_reset(Trigger.Request(), Trigger.Response())
            fleet.tick()
            spin_until(executor, lambda: all(len(msgs) == k + 1 for msgs in odom.values()), 10.0,
                       f"the odometry of step {k}")
    finally:
        executor.shutdown()
        for node in (fleet, probe):
            node.destroy_node()
        rclpy.shutdown(context=context)

    def positions(msgs):
        return np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for m in msgs])

    for msgs in odom.values():                       # the fleet's grid, one step apart, from its t = 0
        assert np.allclose(np.array([stamp_seconds(m) for m in msgs]), DT * np.arange(len(msgs)), rtol=0, atol=1e-9)
    reset, other = positions(odom["/glider1"]), positions(odom["/glider2"])
    # from the reset on, the first vehicle's ground truth is its flight from t = 0 again
    assert np.array_equal(reset[before + 1:], reset[:after]), np.abs(reset[before + 1:] - reset[:after]).max()
    assert np.linalg.norm(other[-1] - other[0]) > np.linalg.norm(reset[-1] - reset[0]) + 0.1
