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

from ros_helpers import REPO, ros_env

DURATION = 30.0                       # s of the default scenario
STEPS = int(DURATION / 0.1)
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FIGURES = ("depth", "attitude", "glide", "actuators", "track", "energy")
WALL_CLOCK = "(wall clock)"           # diagnostics keys measured on the wall clock (docs/ros.md)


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


def test_bringup_exits_0_and_leaves_a_bag_and_figures(runs):
    for out, result in runs:
        assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-4000:]
        assert (out / "bag" / "metadata.yaml").is_file()
        assert list((out / "bag").glob("*.mcap"))
        for name in FIGURES:
            assert (out / f"{name}.png").stat().st_size > 10_000, name


def test_bag_has_every_simulator_message_of_the_run(runs):
    raw, diagnostics = messages(runs[0][0] / "bag")
    for topic in ("imu", "pressure", "actuator_states", "ground_truth/odom", "ground_truth/current",
                  "ground_truth/flow_gradient"):
        assert len(raw[f"/glider/{topic}"]) == STEPS + 1, topic
    assert len(raw["/clock"]) == STEPS + 1
    assert len(raw["/glider/battery"]) == DURATION + 1
    simulator = [d for d in diagnostics if d[3][0][0] == "simulator: physics"]
    assert len(simulator) == DURATION + 1
    assert "/glider/actuator_cmd" in raw, "the set-points (controller or schedule) are recorded"
    stamps = [stamp for stamp, _ in raw["/clock"]]
    assert stamps == [round(k * 0.1 * 1e9) for k in range(STEPS + 1)], "bag time is sim time, one step apart"


def test_same_seed_gives_the_same_bag_even_on_a_loaded_machine(runs):
    (raw_a, diag_a), (raw_b, diag_b) = (messages(out / "bag") for out, _ in runs)
    assert raw_a.keys() == raw_b.keys()
    for topic in raw_a:
        assert len(raw_a[topic]) == len(raw_b[topic]), topic
        first = next((i for i, (a, b) in enumerate(zip(raw_a[topic], raw_b[topic])) if a != b), None)
        assert first is None, f"{topic}: message {first} differs between the two runs"
    assert diag_a == diag_b
