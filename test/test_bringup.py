"""``bringup`` end to end: the default scenario, shortened, through the ROS graph in one process.

Run twice with the same seed, once with the other core kept busy: the two bags must hold the
same messages, topic by topic, bit for bit (the lock-step makes the loop deterministic), except
the diagnostics values measured on the wall clock. Prints the real-time factor (a benchmark, not
a check).
"""
import re
import subprocess
import sys

import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from figure_checks import assert_figure_has_content
from ros_helpers import REPO, install_bundle, ros_env

pytestmark = pytest.mark.system

DURATION = 30.0                       # s of the default scenario
STEPS = int(DURATION / 0.1)
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FIGURES = ("depth", "attitude", "glide", "actuators", "track", "energy")
WALL_CLOCK = "(wall clock)"           # diagnostics keys measured on the wall clock (docs/ros.md)
RUNS = ("run a", "run b (other core busy)")


def bringup(out, busy: bool = False) -> subprocess.CompletedProcess:
    """``bringup --out OUT --duration 30`` (default scenario); with ``busy``, a process spins on the other core."""
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    try:
        return subprocess.run([sys.executable, "-m", "glider_sim.apps.bringup", "--out", str(out),
                               "--duration", str(DURATION)], env=ros_env(), cwd=REPO,
                              capture_output=True, text=True, timeout=600)
    finally:
        if burner is not None:
            burner.kill()
            burner.wait()


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    install_bundle()                 # tf2_msgs where the ros-cli bundle is beside the repository: TF in the bag
    out = [tmp_path_factory.mktemp("run_a"), tmp_path_factory.mktemp("run_b")]
    results = [bringup(out[0]), bringup(out[1], busy=True)]
    for result in results:
        rtf = re.search(r"= ([0-9.]+)x real time", result.stdout)
        print(f"\nbringup benchmark: {rtf.group(1) if rtf else '?'}x real time "
              f"({DURATION:g} s of the default scenario, all topics at their default rates)")
    return list(zip(out, results))


def messages(bag):
    """{topic: [(bag timestamp ns, raw CDR bytes)]} in bag order, and a reader-deserialised copy of
    /diagnostics with the wall-clock values blanked."""
    raw, diagnostics = {}, []
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        for connection, stamp, data in reader.messages():
            if connection.topic == "/diagnostics":
                msg = reader.deserialize(data, connection.msgtype)
                diagnostics.append((stamp, msg.header.stamp.sec, msg.header.stamp.nanosec,
                                    [(s.name, s.level, s.message,
                                      [(kv.key, "" if kv.key.endswith(WALL_CLOCK) else kv.value) for kv in s.values])
                                     for s in msg.status]))
            else:
                raw.setdefault(connection.topic, []).append((stamp, bytes(data)))
    return raw, diagnostics


def test_bringup_exits_0(runs):
    for label, (_, result) in zip(RUNS, runs):
        assert result.returncode == 0, (f"{label}: exit code {result.returncode}\n"
                                        + result.stdout[-2000:] + result.stderr[-4000:])


def test_bringup_leaves_a_bag(runs):
    for label, (out, _) in zip(RUNS, runs):
        assert (out / "bag" / "metadata.yaml").is_file(), f"{label}: no {out / 'bag' / 'metadata.yaml'}"
        assert list((out / "bag").glob("*.mcap")), f"{label}: no .mcap file in {out / 'bag'}"


def test_bringup_leaves_figures_with_data_in_them(runs):
    out, _ = runs[0]
    for name in FIGURES:
        assert (out / f"{name}.png").is_file(), f"run a: no {name}.png in {out}"
        assert_figure_has_content(out / f"{name}.png")


def test_bag_has_every_simulator_message_of_the_run(runs):
    raw, diagnostics = messages(runs[0][0] / "bag")
    counts = {topic: len(messages) for topic, messages in raw.items()}
    for topic in ("imu", "pressure", "actuator_states", "ground_truth/odom", "ground_truth/current",
                  "ground_truth/flow_gradient"):
        assert counts.get(f"/glider/{topic}") == STEPS + 1, \
            f"/glider/{topic}: {counts.get(f'/glider/{topic}')} messages in {DURATION:g} s, expected {STEPS + 1}"
    assert counts.get("/clock") == STEPS + 1, f"/clock: {counts.get('/clock')} messages, expected {STEPS + 1}"
    assert counts.get("/glider/battery") == DURATION + 1, \
        f"/glider/battery: {counts.get('/glider/battery')} messages, expected {DURATION + 1:g} (1 Hz)"
    simulator = [d for d in diagnostics if d[3][0][0] == "simulator: physics"]
    assert len(simulator) == DURATION + 1, f"'simulator: physics' diagnostics: {len(simulator)}, expected {DURATION + 1:g}"
    assert "/glider/actuator_cmd" in raw, f"the set-points (controller or schedule) are not recorded: {sorted(raw)}"
    stamps = [stamp for stamp, _ in raw["/clock"]]
    wrong = next((k for k, stamp in enumerate(stamps) if stamp != round(k * 0.1 * 1e9)), None)
    assert wrong is None, f"bag time is not sim time one step apart: /clock message {wrong} at {stamps[wrong]} ns"


def test_same_seed_gives_the_same_bag_even_on_a_loaded_machine(runs):
    (raw_a, diag_a), (raw_b, diag_b) = (messages(out / "bag") for out, _ in runs)
    assert raw_a.keys() == raw_b.keys(), f"topics only in one run: {sorted(raw_a.keys() ^ raw_b.keys())}"
    for topic in raw_a:
        assert len(raw_a[topic]) == len(raw_b[topic]), f"{topic}: {len(raw_a[topic])} against {len(raw_b[topic])} messages"
        first = next((i for i, (a, b) in enumerate(zip(raw_a[topic], raw_b[topic])) if a != b), None)
        assert first is None, (f"{topic}: message {first} (bag time {raw_a[topic][first][0] * 1e-9:.1f} s) differs "
                               f"between the two runs")
    assert len(diag_a) == len(diag_b), f"/diagnostics: {len(diag_a)} against {len(diag_b)} messages"
    first = next((i for i, (a, b) in enumerate(zip(diag_a, diag_b)) if a != b), None)
    assert first is None, f"/diagnostics message {first} (bag time {diag_a[first][0] * 1e-9:.1f} s) differs: " \
                          f"{diag_a[first]} against {diag_b[first]}"


def test_the_graphs_tf_tree_has_one_parent_per_frame_and_no_loop(runs):
    """The bag of the running graph (simulator, controller, estimator): /tf and /tf_static as the nodes sent
    them make one tree per root -- map -> odom -> base_link (the controller), map -> base_link_truth (the
    simulator), the joints and sensor frames under base_link -- one parent per frame, no loop; the robot
    description recorded once (transient-local)."""
    from glider_sim.ros.tf import tf_message
    from ros_helpers import tf_tree
    raw, _ = messages(runs[0][0] / "bag")
    assert len(raw["/glider/robot_description"]) == 1
    if tf_message() is None:
        pytest.skip("tf2_msgs does not import here (no ros-cli bundle beside the repository)")
    tf = [TYPESTORE.deserialize_cdr(data, "tf2_msgs/msg/TFMessage") for topic in ("/tf", "/tf_static")
          for _, data in raw[topic]]
    assert tf_tree(tf) == {"odom": "map", "base_link": "odom", "base_link_truth": "map",
                           "moving_mass_carriage": "base_link", "moving_mass": "moving_mass_carriage",
                           "rudder": "base_link", "wings": "base_link", "imu_link": "base_link", "pressure_link": "base_link",
                           "gps_link": "base_link", "altimeter_link": "base_link"}
