"""The recorder node over DDS: bags of a live simulator, read back with rosbags (an independent reader).

One simulator process serves three recorders: MCAP stopped by SIGINT, sqlite3 stopped by SIGTERM,
and MCAP killed outright then repaired with ``recorder --recover``.
"""
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from ros_helpers import REPO, ros_args, ros_env, start, stop, write_scenario

NS = "/rec_test"
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
RATES = {f"{NS}/imu": 10.0, f"{NS}/pressure": 10.0, f"{NS}/actuator_states": 10.0, f"{NS}/battery": 1.0,
         f"{NS}/ground_truth/odom": 10.0, f"{NS}/ground_truth/current": 10.0, "/diagnostics": 1.0}
UNSTAMPED = (f"{NS}/ground_truth/flow_gradient", "/clock")
EXPECTED = set(RATES) | set(UNSTAMPED)


@pytest.fixture(scope="module")
def simulator(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("recsim")
    process = start("glider_sim.ros.simulator_node", *ros_args(NS, scenario=str(write_scenario(tmp / "s.yaml")),
                                                 real_time_factor=25.0), log=tmp / "simulator.log")
    yield process
    assert stop(process) == 0, (tmp / "simulator.log").read_text()[-3000:]


def record(bag, seconds: float, sig: int, storage: str = "mcap") -> int:
    """Run a recorder on NS (sim time) until it records every topic, ``seconds`` of wall time more, then
    signal it; its exit code. (How much gets recorded does not matter: what is recorded is checked.)"""
    log = bag.parent / f"{bag.name}.log"
    process = start("glider_sim.ros.recorder", *ros_args(NS, output=str(bag), storage=storage, use_sim_time=True),
                    log=log)
    deadline = time.monotonic() + 60.0
    while log.read_text().count("recording ") < len(EXPECTED) + 1:       # + gps
        assert process.poll() is None, log.read_text()
        assert time.monotonic() < deadline, f"the recorder did not subscribe within 60 s:\n{log.read_text()}"
        time.sleep(0.1)
    time.sleep(seconds)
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


def check_bag(topics):
    """Every topic, none missing a message between its first and last, stamps in sim time."""
    assert set(topics) - {f"{NS}/gps"} == EXPECTED, set(topics) ^ EXPECTED   # gps: only near the surface
    sim_end = max(m.clock.sec + 1e-9 * m.clock.nanosec for m in topics["/clock"][1])
    for topic, rate in RATES.items():
        bag_times, msgs = topics[topic]
        stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
        assert np.all(np.diff(stamps) > 0), topic
        expected = int(round((stamps[-1] - stamps[0]) * rate)) + 1
        assert len(msgs) == expected, f"{topic}: {len(msgs)} messages between its first and last, want {expected}"
        assert np.all(np.diff(bag_times) >= 0), f"{topic}: bag times go backwards"
        # stamped at receipt with the recorder's sim-time clock: sim time, not wall time
        assert 0.0 <= bag_times[0] and bag_times[-1] <= sim_end + 1.0, topic     # /clock is best effort
        assert np.median(np.abs(np.array(bag_times) - stamps)) < 1.0, f"{topic}: bag time is not sim time"
    clock_bag, clocks = topics["/clock"]
    clock_times = np.array([c.clock.sec + 1e-9 * c.clock.nanosec for c in clocks])
    assert np.all(np.diff(clock_times) > 0)
    # no header: published with the odometry, so as many (give or take the subscriptions' start-up)
    n_odom = len(topics[f"{NS}/ground_truth/odom"][1])
    assert n_odom >= 200, f"only {n_odom} odometry messages: too short a recording to check"
    assert len(topics[f"{NS}/ground_truth/flow_gradient"][1]) == pytest.approx(n_odom, rel=0.1)


def test_recorder_mcap_stopped_by_sigint(simulator, tmp_path):
    bag = tmp_path / "bag_mcap"
    assert record(bag, 3.0, signal.SIGINT) == 0, (tmp_path / "bag_mcap.log").read_text()
    assert (bag / "metadata.yaml").is_file() and (bag / "bag_mcap.mcap").is_file()
    check_bag(read(bag))


def test_recorder_sqlite3_stopped_by_sigterm(simulator, tmp_path):
    bag = tmp_path / "bag_db3"
    assert record(bag, 3.0, signal.SIGTERM, storage="sqlite3") == 0, (tmp_path / "bag_db3.log").read_text()
    assert (bag / "metadata.yaml").is_file() and (bag / "bag_db3.db3").is_file()
    check_bag(read(bag))


def test_killed_recorder_leaves_a_bag_that_recover_repairs(simulator, tmp_path):
    bag = tmp_path / "bag_killed"
    assert record(bag, 6.0, signal.SIGKILL) == -signal.SIGKILL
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
    check_bag(topics)
