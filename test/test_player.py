"""The player node plays a bag into the graph, and the estimator node runs on a real flight through it (issue 21
item 6, issue 24 item 5): dbdreader's amadeus log as a bag (glider-sim log2bag), played with /clock at 200
times its speed from 25 minutes in; the estimator, with the log's settings and the identified vehicle, makes
filter steps on it and publishes finite estimates; it compares roll, pitch, yaw and depth (no rates)."""
import json

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64MultiArray

from glider_sim.apps import cli
from glider_sim.apps.logestimate import LOG_SETTINGS
from glider_sim.ros.recorder import TYPESTORE
from glider_sim.share import share_dir
from glider_sim.slocum import shipped_log
from ros_helpers import all_finite, ros_args, spin_until, start, stop

pytestmark = pytest.mark.ros

NS = "/player_test"
START = 1500.0             # s into the bag
DATA = share_dir() / "test" / "data"
AMADEUS = [shipped_log().parent / f"amadeus-2014-204-05-000.{ext}" for ext in ("dbd", "ebd")]


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("player") / "amadeus"
    assert cli.main(["log2bag", *map(str, AMADEUS), "--cache-dir", str(DATA / "dbd-cache"), "--vehicle",
                     "amadeus_identified", "--out", str(out)]) == 0
    return out


def test_the_estimator_node_runs_on_a_played_log(bag, tmp_path):
    with AnyReader([bag], default_typestore=TYPESTORE) as reader:
        after = sum(1 for _, t, _ in reader.messages() if t >= reader.start_time + int(START * 1e9))
    vehicle = share_dir() / "config" / "vehicles" / "amadeus_identified.yaml"
    settings = {**LOG_SETTINGS, "attitude_noise": float(np.radians(0.5)), "depth_noise": 0.1,
                "estimator_rate": 1.0, "use_sim_time": True}
    args = ros_args(NS, **settings)
    estimator = start("glider_estimation.ros.estimator_node", "--ros-args", "--params-file", str(vehicle),
                      *args[1:], log=tmp_path / "estimator.log")
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("player_test_listener", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    gradients, reports = [], []
    node.create_subscription(Float64MultiArray, f"{NS}/flow_gradient", gradients.append, 1000)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: reports.extend(
        s for s in m.status if s.name.endswith("estimator")), 100)
    try:
        spin_until(executor, lambda: node.count_subscribers(f"{NS}/imu") > 0, 60.0, "the estimator's subscriptions")
        remaps = [a for t in ("imu", "pressure", "actuator_states", "gps") for a in ("-r", f"/{t}:={NS}/{t}")]
        player = start("glider_sim.ros.player", str(bag), "--rate", "200", "--start", str(START), "--delay", "2",
                       "--clock", "--ros-args", *remaps, log=tmp_path / "player.log")
        spin_until(executor, lambda: player.poll() is not None, 120.0, "the player to reach the end of the bag")
        spin_until(executor, lambda: len(reports) > 0, 10.0, "an estimator report")
    finally:
        code = stop(estimator)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    assert player.returncode == 0, (tmp_path / "player.log").read_text()
    assert f"played {after} messages" in (tmp_path / "player.log").read_text()
    assert code == 0, (tmp_path / "estimator.log").read_text()[-2000:]
    assert len(gradients) > 100 and all(all_finite(g) for g in gradients)
    values = {kv.key: kv.value for kv in reports[-1].values}
    assert int(values["n_updates"]) > 100
    assert {"innovation_rms roll", "innovation_rms pitch", "innovation_rms yaw", "innovation_rms depth"} <= set(values)
    assert "innovation_rms p" not in values
    json.dumps(values)


@pytest.mark.parametrize("options, words", [
    (["--rate", "0"], "--rate: must be > 0"),
    (["--rate", "nan"], "--rate: must be > 0"),
    (["--start", "-1"], "--start: must be >= 0 s"),
    (["--topics", "/nosuch"], "--topics: /nosuch not in"),
])
def test_bad_player_options_are_one_line_and_exit_2(bag, capsys, options, words):
    """A rate of 0 or NaN, a negative start, a topic the bag lacks: one line naming the option, exit 2,
    nothing played; so a folder that is not a bag."""
    from glider_sim.ros import player
    assert player.main([str(bag), *options]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_a_folder_that_is_not_a_bag_is_refused(tmp_path, capsys):
    from glider_sim.ros import player
    (tmp_path / "notes.txt").write_text("no bag here")
    assert player.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("player: bag: ") and "not a readable bag" in err[0], err
