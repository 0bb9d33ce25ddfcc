"""The recorder node over DDS: bags of a live simulator, read back with rosbags (an independent reader).

One simulator process serves three recorders: MCAP stopped by SIGINT, sqlite3 stopped by SIGTERM,
and MCAP killed outright then repaired with ``recorder --recover``.
"""
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from glider_sim.ros.recorder import ReceiveTimes
from glider_sim.ros.tf import tf_message
from ros_helpers import REPO, install_bundle, ros_args, ros_env, start, stop, write_scenario

NS = "/rec_test"
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
RTF = 25.0             # the simulator's real-time factor here
RECEIPT_LAG = 0.5      # wall s: how late a loaded machine's recorder may take a message (1 Hz topics wait longest)
RATES = {f"{NS}/imu": 10.0, f"{NS}/pressure": 10.0, f"{NS}/actuator_states": 10.0, f"{NS}/battery": 1.0,
         f"{NS}/ground_truth/odom": 10.0, f"{NS}/ground_truth/current": 10.0, "/diagnostics": 1.0}
UNSTAMPED = (f"{NS}/ground_truth/flow_gradient", "/clock")
# once each (transient-local), and the tracks every 10 s; TF where tf2_msgs imports (the ros-cli bundle)
OTHERS = {f"{NS}/robot_description", f"{NS}/ground_truth/fix", f"{NS}/ground_truth/path", f"{NS}/markers"}
TF = {"/tf", "/tf_static"}


def recorded_topics() -> set[str]:
    """The topics a recording holds (besides gps); TF where tf2_msgs imports in this venv (the simulator's)."""
    return set(RATES) | set(UNSTAMPED) | OTHERS | (TF if tf_message() is not None else set())


@pytest.fixture(scope="module")
def simulator(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recsim")
    install_bundle()
    process = start("glider_sim.ros.simulator_node", *ros_args(NS, scenario=str(write_scenario(tmp / "s.yaml")),
                                                 real_time_factor=RTF), log=tmp / "simulator.log")
    yield process
    assert stop(process) == 0, (tmp / "simulator.log").read_text()[-3000:]


@pytest.fixture(scope="module")
def graph():
    """A node of this process that only looks at the graph (outside NS, no parameter services, no rosout:
    nothing of it is under NS for a recorder to record). Graph queries read the middleware's discovery
    cache: no spinning needed."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("rec_test_graph", context=context, start_parameter_services=False,
                             enable_rosout=False)
    yield node
    node.destroy_node()
    context.try_shutdown()


_EARLIER_RECORDERS: set[tuple] = set()     # endpoint gids of the recorders already run: gone, maybe still listed


def recorder_subscriptions(graph, topics) -> dict[str, set[tuple]] | None:
    """{topic: gids} of a new recorder's subscriptions under NS on every topic, or None while one is missing."""
    found = {}
    for topic in topics:
        gids = {tuple(info.endpoint_gid) for info in graph.get_subscriptions_info_by_topic(topic)
                if info.node_name == "recorder" and info.node_namespace == NS} - _EARLIER_RECORDERS
        if not gids:
            return None
        found[topic] = gids
    return found


def record(graph, bag, seconds: float, sig: int, storage: str = "mcap", stall: float = 0.0) -> int:
    """Run a recorder on NS (sim time) until the graph shows its subscription on every topic, ``seconds``
    of wall time more (``stall`` s of them stopped, SIGSTOP, halfway), then signal it; its exit code. (How
    much gets recorded does not matter: what is recorded is checked.)"""
    log = bag.parent / f"{bag.name}.log"
    process = start("glider_sim.ros.recorder", *ros_args(NS, output=str(bag), storage=storage, use_sim_time=True),
                    log=log)
    topics = recorded_topics() | {f"{NS}/gps"}
    deadline = time.monotonic() + 60.0
    while (subscribed := recorder_subscriptions(graph, topics)) is None:
        assert process.poll() is None, log.read_text()
        assert time.monotonic() < deadline, f"the recorder did not subscribe within 60 s:\n{log.read_text()}"
        time.sleep(0.05)                    # polling the discovery cache, not a wait for readiness
    _EARLIER_RECORDERS.update(*subscribed.values())
    time.sleep(seconds / 2)                 # the recording itself
    if stall:
        process.send_signal(signal.SIGSTOP)
        time.sleep(stall)
        process.send_signal(signal.SIGCONT)
    time.sleep(seconds / 2)
    return stop(process, sig)


def read(bag):
    """{topic: (bag timestamps s, messages)} of a bag folder or file."""
    out = {}
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, stamp, raw in reader.messages():
            times, msgs = out.setdefault(connection.topic, ([], []))
            times.append(stamp * 1e-9)
            msgs.append(reader.deserialize(raw, connection.msgtype))
    return out


def own_time(msg) -> float | None:
    """A message's own sim time (s): its header stamp, a /clock message's clock; None if it has neither."""
    stamp = msg.header.stamp if hasattr(msg, "header") else getattr(msg, "clock", None)
    return None if stamp is None else stamp.sec + 1e-9 * stamp.nanosec


def logged_losses(log: str) -> dict[str, int]:
    """{topic: messages} DDS reported lost to the recorder, from its warnings (each gives the count so far)."""
    lost = {}
    for topic, count in re.findall(r"(\S+): \d+ messages lost before the recorder took them \((\d+) so far\)", log):
        lost[topic] = max(lost.get(topic, 0), int(count))
    return lost


def check_bag(topics, log: str = ""):
    """Every topic, none missing a message between its first and last but those the recorder's ``log`` says
    DDS lost (a loaded machine), stamps in sim time; a receive time is 0 only while the simulation is at t =
    0 (never a clock not yet started), and every one is within the recording's sim-time interval (issue 13)."""
    lost = logged_losses(log)
    assert set(topics) - {f"{NS}/gps"} == recorded_topics(), set(topics) ^ recorded_topics()   # gps: only near the surface
    sim_end = max(own_time(m) for m in topics["/clock"][1])
    sim_start = min(own_time(m) for t in (*RATES, "/clock") for m in topics[t][1][:1])
    for topic, (bag_times, msgs) in topics.items():
        for bag_time, msg in zip(bag_times, msgs):       # the simulator publishes its initial state at t = 0
            if bag_time == 0.0:
                assert own_time(msg) in (0.0, None) and sim_start == 0.0, \
                    f"{topic}: a receive time of 0 for a message of t = {own_time(msg)} s"
        assert sim_start - 1.0 <= min(bag_times) and max(bag_times) <= sim_end + 1.0, \
            f"{topic}: receive times {min(bag_times):.3f}-{max(bag_times):.3f} s outside the recording's " \
            f"sim time {sim_start:.3f}-{sim_end:.3f} s"
    for topic, rate in RATES.items():
        bag_times, msgs = topics[topic]
        stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
        assert np.all(np.diff(stamps) > 0), topic
        expected = int(round((stamps[-1] - stamps[0]) * rate)) + 1 - lost.get(topic, 0)
        assert len(msgs) == expected, f"{topic}: {len(msgs)} messages between its first and last, want {expected}" \
                                      f" (the recorder: {log[-2000:]})"
        assert np.all(np.diff(bag_times) >= 0), f"{topic}: bag times go backwards"
        # stamped at receipt with the recorder's sim-time clock: sim time, not wall time
        assert 0.0 <= bag_times[0] and bag_times[-1] <= sim_end + 1.0, topic     # /clock is best effort
        lag = np.median(np.abs(np.array(bag_times) - stamps))       # sim s; wall time would be about 1.8e9 s off
        assert lag < RECEIPT_LAG * RTF, f"{topic}: bag time is not sim time ({lag:.3g} s from the stamps)"
    clock_bag, clocks = topics["/clock"]
    clock_times = np.array([c.clock.sec + 1e-9 * c.clock.nanosec for c in clocks])
    assert np.all(np.diff(clock_times) > 0)
    # no header: published with the odometry, so as many (give or take the subscriptions' start-up)
    n_odom = len(topics[f"{NS}/ground_truth/odom"][1])
    assert n_odom >= 200, f"only {n_odom} odometry messages: too short a recording to check"
    assert len(topics[f"{NS}/ground_truth/flow_gradient"][1]) == pytest.approx(n_odom, rel=0.1)


@pytest.mark.system
def test_recorder_mcap_stopped_by_sigint(simulator, graph, tmp_path):
    bag = tmp_path / "bag_mcap"
    assert record(graph, bag, 3.0, signal.SIGINT) == 0, (tmp_path / "bag_mcap.log").read_text()
    assert (bag / "metadata.yaml").is_file() and (bag / "bag_mcap.mcap").is_file()
    check_bag(read(bag), (tmp_path / f"{bag.name}.log").read_text())


@pytest.mark.system
def test_recorder_sqlite3_stopped_by_sigterm(simulator, graph, tmp_path):
    bag = tmp_path / "bag_db3"
    assert record(graph, bag, 3.0, signal.SIGTERM, storage="sqlite3") == 0, (tmp_path / "bag_db3.log").read_text()
    assert (bag / "metadata.yaml").is_file() and (bag / "bag_db3.db3").is_file()
    check_bag(read(bag), (tmp_path / f"{bag.name}.log").read_text())


@pytest.mark.system
def test_a_stalled_recorder_says_its_gaps(simulator, graph, tmp_path):
    """A recorder stopped for 1.5 s, longer than its publishers' history (100 messages) holds at 25 times
    real time: its closing line names each topic's lost messages, exactly as many as the bag lacks."""
    bag = tmp_path / "bag_stalled"
    assert record(graph, bag, 2.0, signal.SIGINT, stall=1.5) == 0
    closing = (tmp_path / "bag_stalled.log").read_text().split(" closed: ")[-1].splitlines()[0]
    lost = {t: int(n) for t, n in (item.rsplit(" ", 1) for item in closing.partition("; lost: ")[2].split(", ") if item)}
    topics = read(bag)
    for topic, rate in RATES.items():
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in topics[topic][1]]
        missing = int(round((stamps[-1] - stamps[0]) * rate)) + 1 - len(stamps)
        assert missing == lost.get(topic, 0), f"{topic}: {missing} messages missing, the recorder says {closing!r}"
    assert lost.get(f"{NS}/imu", 0) > 100, closing       # 375 published during the stall


@pytest.mark.system
def test_killed_recorder_leaves_a_bag_that_recover_repairs(simulator, graph, tmp_path):
    bag = tmp_path / "bag_killed"
    assert record(graph, bag, 6.0, signal.SIGKILL) == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists(), "a killed recorder cannot have finished the bag"
    size = (bag / "bag_killed.mcap").stat().st_size
    assert size > 2 ** 20, f"only {size} bytes: not even one 1 MiB chunk was written"
    result = subprocess.run([sys.executable, "-m", "glider_sim.ros.recorder", "--recover", str(bag)],
                            env=ros_env(), cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert (bag / "metadata.yaml").is_file()
    topics = read(bag)
    kept = sum(len(msgs) for _, msgs in topics.values())
    assert f"{kept} messages recovered" in result.stdout
    check_bag(topics, (tmp_path / "bag_killed.log").read_text())     # the gaps it said before it was killed


@pytest.mark.unit
def test_recover_replaces_receive_times_of_0(tmp_path):
    """A bag whose first messages were written with receive time 0 (an older recorder before the first
    /clock): recover stamps them with their header stamp, an unstamped one with the first time known."""
    from rosbags.rosbag2 import Writer
    from rosbags.rosbag2 import StoragePlugin
    from glider_sim.ros.recorder import recover
    Imu = TYPESTORE.types["sensor_msgs/msg/Imu"]
    Header = TYPESTORE.types["std_msgs/msg/Header"]
    Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
    Array = TYPESTORE.types["std_msgs/msg/Float64MultiArray"]
    Layout = TYPESTORE.types["std_msgs/msg/MultiArrayLayout"]
    bag = tmp_path / "old"
    with Writer(bag, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP) as writer:
        c_imu = writer.add_connection("/imu", "sensor_msgs/msg/Imu", typestore=TYPESTORE)
        c_arr = writer.add_connection("/array", "std_msgs/msg/Float64MultiArray", typestore=TYPESTORE)
        blank = TYPESTORE.deserialize_cdr(TYPESTORE.serialize_cdr(
            Imu(header=Header(stamp=Time(sec=0, nanosec=0), frame_id=""),
                orientation=TYPESTORE.types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
                orientation_covariance=np.zeros(9), angular_velocity=TYPESTORE.types["geometry_msgs/msg/Vector3"](
                    x=0.0, y=0.0, z=0.0), angular_velocity_covariance=np.zeros(9),
                linear_acceleration=TYPESTORE.types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                linear_acceleration_covariance=np.zeros(9)), Imu.__msgtype__), Imu.__msgtype__)
        array = TYPESTORE.serialize_cdr(Array(layout=Layout(dim=[], data_offset=0), data=np.zeros(2)),
                                        "std_msgs/msg/Float64MultiArray")
        writer.write(c_arr, 0, array)                                   # no stamp, before any time
        for i, t in enumerate((100.0, 100.1, 100.2, 100.3)):
            blank.header.stamp = Time(sec=int(t), nanosec=int(round((t % 1) * 1e9)))
            raw = TYPESTORE.serialize_cdr(blank, Imu.__msgtype__)
            writer.write(c_imu, 0 if i < 2 else int(t * 1e9) + 5_000_000, raw)   # the first two at 0
            writer.write(c_arr, 0 if i < 2 else int(t * 1e9) + 6_000_000, array)
    (bag / "metadata.yaml").unlink()
    assert recover(bag) == 9
    topics = read(bag)
    imu_times = topics["/imu"][0]
    assert imu_times == pytest.approx([100.0, 100.1, 100.205, 100.305], abs=1e-6)
    # the unstamped ones: the latest time known when they came (the first held until the first time)
    assert topics["/array"][0] == pytest.approx([100.0, 100.0, 100.1, 100.206, 100.306], abs=1e-6)
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        assert reader.start_time == int(100.0 * 1e9) and reader.end_time >= int(100.306 * 1e9)


@pytest.mark.unit
def test_receive_times_never_go_back_across_topics():
    """Before the first time known (the recorder's sim-time clock still at 0) messages wait; then a header
    stamp counts up to that first time, one of another clock far ahead is capped at it, an unstamped one
    takes the latest stamp before it, and the times written stay in order across topics (an unindexed
    MCAP, what a killed recorder leaves, is recovered only in time order). A /clock message is a time; one
    of t = 0 is written at 0, and what comes at 0 after it waits for a later time (it may be the next step's)."""
    header = lambda ns: ((lambda raw: ns), False)       # noqa: E731 - a header stamp reader
    clock = lambda ns: ((lambda raw: ns), True)         # noqa: E731 - a /clock message's time
    times = ReceiveTimes()
    assert times.stamp("flow_gradient", 0, b"a") == []
    assert times.stamp("imu", 0, b"b", header(3_000_000_000)) == []
    assert times.stamp("wall_node", 0, b"c", header(1_700_000_000_000_000_000)) == []   # another clock
    assert times.stamp("flow_gradient", 0, b"d") == []
    first = times.stamp("pressure", 3_100_000_000, b"e")
    assert [(c, t) for c, t, _ in first] == [("flow_gradient", 3_000_000_000), ("imu", 3_000_000_000),
                                             ("wall_node", 3_100_000_000), ("flow_gradient", 3_100_000_000),
                                             ("pressure", 3_100_000_000)]
    later = times.stamp("imu", 3_050_000_000, b"f") + times.stamp("imu", 0, b"g") + \
        times.stamp("imu", 3_200_000_000, b"h")
    assert [t for _, t, _ in later] == [3_100_000_000, 3_100_000_000, 3_200_000_000]
    on_clock = ReceiveTimes()
    assert on_clock.stamp("imu", 0, b"i", header(5_000_000_000)) == []
    assert [t for _, t, _ in on_clock.stamp("/clock", 0, b"j", clock(4_900_000_000))] == [4_900_000_000] * 2
    never = ReceiveTimes()                           # no time ever known: at the end, at their own stamps
    for connection, raw, reader in (("flow_gradient", b"k", None), ("imu", b"l", header(7)), ("imu", b"m", header(6))):
        assert never.stamp(connection, 0, raw, reader) == []
    assert [t for _, t, _ in never.release()] == [7, 7, 7]
    at_start = ReceiveTimes()                        # the simulation at t = 0 (its initial state): 0 is a time
    assert at_start.stamp("imu", 0, b"n", header(0)) == []
    assert [t for _, t, _ in at_start.stamp("/clock", 0, b"o", clock(0))] == [0, 0]
    assert at_start.stamp("flow_gradient", 0, b"p") == []          # held: the clock still reads 0
    assert at_start.stamp("imu", 0, b"q", header(100_000_000)) == []   # the next step, the clock not yet
    assert [t for _, t, _ in at_start.stamp("/clock", 0, b"r", clock(100_000_000))] == \
        [0, 100_000_000, 100_000_000]
    paused_at_start = ReceiveTimes()                 # ended at t = 0: what is held goes out at 0
    assert [t for _, t, _ in paused_at_start.stamp("/clock", 0, b"s", clock(0))] == [0]
    assert paused_at_start.stamp("flow_gradient", 0, b"t") == []
    assert [t for _, t, _ in paused_at_start.release()] == [0]
