"""The live view (``bringup --foxglove PORT``, the recorder's ``foxglove_port``; docs/ros.md, "Live view"): a
real WebSocket client speaking the Foxglove protocol connects while a mission runs, reads the channel list
and one message, and decodes it as the simulator sent it; a port in use is one line and exit 2."""
import json
import math
import signal
import socket
import struct
import subprocess
import sys
import time

import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu
from websockets.sync.client import connect

from ros_helpers import REPO, ros_env, start, stop

pytestmark = pytest.mark.system
SUBPROTOCOL = "foxglove.sdk.v1"          # foxglove-sdk 0.30 (it was foxglove.websocket.v1)
MESSAGE_DATA = 0x01      # the server's binary opcode of a message


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_websocket_client_sees_the_channels_and_a_message_while_the_mission_runs(tmp_path):
    port = free_port()
    log = tmp_path / "bringup.log"
    process = start("glider_sim.apps.bringup", "--out", str(tmp_path / "out"), "--duration", "3600", "--no-plots",
                    "--no-estimator", "--foxglove", str(port), log=log)
    try:
        deadline, ws = time.monotonic() + 60.0, None
        while ws is None:
            try:
                ws = connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=2.0)
            except OSError:
                assert time.monotonic() < deadline and process.poll() is None, log.read_text()[-2000:]
                time.sleep(0.2)
        with ws:
            assert ws.subprotocol == SUBPROTOCOL
            channels, imu = {}, None
            while imu is None:
                frame = ws.recv(timeout=30.0)
                if isinstance(frame, str):
                    msg = json.loads(frame)
                    if msg["op"] == "advertise":
                        channels.update({c["topic"]: c for c in msg["channels"]})
                        if "/glider/imu" in channels:
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                                {"id": 7, "channelId": channels["/glider/imu"]["id"]}]}))
                elif frame[0] == MESSAGE_DATA:
                    subscription, stamp = struct.unpack_from("<IQ", frame, 1)
                    assert subscription == 7
                    imu = deserialize_message(bytes(frame[13:]), Imu)
        c = channels["/glider/imu"]
        assert (c["encoding"], c["schemaName"], c["schemaEncoding"]) == ("cdr", "sensor_msgs/msg/Imu", "ros2msg")
        assert "geometry_msgs/Quaternion orientation" in c["schema"]
        assert {"/glider/pressure", "/glider/ground_truth/odom", "/clock"} <= set(channels)
        q = imu.orientation
        assert imu.header.frame_id == "base_link" and math.isclose(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2, 1.0)
        assert stamp == imu.header.stamp.sec * 10 ** 9 + imu.header.stamp.nanosec      # logged at its bag time
    finally:
        code = stop(process, signal.SIGINT, timeout=60.0)
    assert code == 130 and "the bag is closed" in log.read_text(), log.read_text()[-2000:]


def test_a_port_in_use_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "glider_sim.apps.bringup", "--out", str(tmp_path), "--duration",
                            "10", "--foxglove", str(port)], env=ros_env(), cwd=REPO, capture_output=True, text=True,
                           timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert lines[0].startswith(f"bringup: error: --foxglove: port {port} cannot be served") and "in use" in lines[0]


def test_the_recorder_node_serves_its_topics_live(tmp_path):
    """The launch files' foxglove:=PORT: the recorder node with foxglove_port serves what it records (a
    simulator under /glider): the client sees its channels, /glider/imu among them."""
    from ros_helpers import ros_args, write_scenario
    port = free_port()
    sim = start("glider_sim.ros.simulator_node", *ros_args("/glider", scenario=str(write_scenario(tmp_path / "s.yaml")),
                                                           real_time_factor=5.0), log=tmp_path / "sim.log")
    rec = start("glider_sim.ros.recorder", *ros_args("/glider", output=str(tmp_path / "bag"), foxglove_port=port,
                                                    use_sim_time=True), log=tmp_path / "rec.log")
    try:
        deadline, channels = time.monotonic() + 60.0, {}
        while "/glider/imu" not in channels:
            assert time.monotonic() < deadline and rec.poll() is None, (tmp_path / "rec.log").read_text()[-2000:]
            try:
                with connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL], open_timeout=2.0) as ws:
                    while "/glider/imu" not in channels:
                        msg = json.loads(ws.recv(timeout=10.0))
                        if msg["op"] == "advertise":
                            channels.update({c["topic"]: c for c in msg["channels"]})
            except (OSError, TimeoutError):
                time.sleep(0.5)
        assert channels["/glider/imu"]["schemaName"] == "sensor_msgs/msg/Imu"
    finally:
        assert stop(rec) == 0, (tmp_path / "rec.log").read_text()[-2000:]
        stop(sim)
