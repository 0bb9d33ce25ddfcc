"""Shared helpers for the tests that run real rclpy nodes over DDS.

``test/conftest.py`` keeps DDS on this host and gives each pytest run its own
``ROS_DOMAIN_ID``; subprocesses started here inherit both. Each test module
uses its own namespace, so that nodes of one test never see another's.
"""
from __future__ import annotations

import atexit
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from glider_sim.ros.spin import RELIABLE

REPO = Path(__file__).resolve().parent.parent
# the stock ROS 2 CLI, launch and tf2_msgs of Jazzy, prebuilt (not on PyPI), where CI provides them
BUNDLE = REPO.parent / "shared" / "ros-cli"


def install_bundle() -> bool:
    """The bundle installed into this venv (``install.sh``) unless it is there already (installing again would
    overwrite the libraries this process has loaded); False where the bundle is absent."""
    if not (BUNDLE / "install.sh").is_file():
        return False
    from glider_sim.ros.tf import tf_message
    if tf_message() is not None and (Path(sys.prefix) / "bin" / "ros2").is_file():
        return True
    r = subprocess.run(["bash", str(BUNDLE / "install.sh"), sys.prefix], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr.strip().splitlines()[-1:]
    import importlib
    importlib.invalidate_caches()
    return True


def tf_tree(messages) -> dict[str, str]:
    """child -> parent of every transform in tf2_msgs/TFMessage ``messages``; AssertionError for a frame with
    two parents or a loop."""
    parents: dict[str, str] = {}
    for msg in messages:
        for tr in msg.transforms:
            child, parent = tr.child_frame_id, tr.header.frame_id
            assert parents.setdefault(child, parent) == parent, f"{child}: parents {parents[child]} and {parent}"
    for frame in parents:
        seen = [frame]
        while seen[-1] in parents:
            seen.append(parents[seen[-1]])
            assert seen.count(seen[-1]) == 1, f"a loop: {' -> '.join(seen)}"
    return parents


def ros_env() -> dict[str, str]:
    """The environment for a node subprocess: this run's domain, localhost only, the repo importable."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["PYTHONUNBUFFERED"] = "1"
    return env


_STARTED: list[subprocess.Popen] = []


@atexit.register
def _kill_leftovers() -> None:
    """Kill every node process a test started and did not stop (a failed assertion skips its stop): none
    outlives the run to haunt the next one on the same domain."""
    for process in _STARTED:
        if process.poll() is None:
            process.kill()
            process.wait()


def start(module: str, *args: str, log: Path | None = None) -> subprocess.Popen:
    """``python -m module args...`` in the background, output to ``log`` (or discarded); killed at the end
    of the run if still running."""
    out = open(log, "w") if log else subprocess.DEVNULL
    process = subprocess.Popen([sys.executable, "-m", module, *args], env=ros_env(), cwd=REPO,
                               stdout=out, stderr=subprocess.STDOUT)
    _STARTED.append(process)
    return process


def stop(process: subprocess.Popen, sig: int = signal.SIGINT, timeout: float = 20.0) -> int:
    """Send ``sig`` and wait for the exit code (killed after ``timeout`` s)."""
    if process.poll() is None:
        process.send_signal(sig)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


def ros_args(namespace: str, **parameters) -> list[str]:
    """``--ros-args -r __ns:=NS -p name:=value ...`` (values in YAML form)."""
    args = ["--ros-args", "-r", f"__ns:={namespace}"]
    for name, value in parameters.items():
        text = yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("\n...").strip()
        args += ["-p", f"{name}:={text}"]
    return args


def spin_until(executor, condition, timeout: float, what: str) -> None:
    """Spin until ``condition()`` holds; fail naming ``what`` after ``timeout`` s (a liveness bound,
    not a timing check)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        executor.spin_once(timeout_sec=0.05)


def spin_for(executor, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def stamp_seconds(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def finite_numbers(msg) -> list[float]:
    """Every float in a message, recursively (fields, sequences, arrays)."""
    out = []

    def walk(value):
        if isinstance(value, float):
            out.append(value)
        elif isinstance(value, (str, bytes, bool, int)) or value is None:
            return
        elif hasattr(value, "get_fields_and_field_types"):
            for name in value.get_fields_and_field_types():
                walk(getattr(value, name))
        else:                                   # a sequence, array.array or numpy array
            for item in value:
                walk(item if isinstance(item, (str, bytes)) or hasattr(item, "get_fields_and_field_types")
                     else float(item))

    walk(msg)
    return out


def all_finite(msg) -> bool:
    return all(math.isfinite(v) for v in finite_numbers(msg))


def write_scenario(path: Path, **changes) -> Path:
    """A small scenario file: a 25 deg dive from near the surface in a sheared current, overridable."""
    doc = {
        "description": "test scenario",
        "vehicle": str(REPO / "config" / "glider.yaml"),
        "flow": {"type": "linear", "V0": [0.05, 0.1, 0.0], "G": [[0, 0, 0.002], [0, 0, 0], [0, 0, 0]]},
        "initial": {"position": [0.0, 0.0, 0.2], "euler_deg": [0.0, -20.0, 0.0], "velocity": [0.3, 0.0, 0.0],
                    "velocity_frame": "relative_to_flow",
                    "actuators": {"r_px": 0.0103, "mu": 0.0, "m_b": 1.25}},
        "actuators": {"mode": "hold"},
        "duration": 600.0,
        "dt": 0.1,
        "seed": 7,
    }
    doc.update(changes)
    path.write_text(yaml.safe_dump(doc))
    return path


class SensorFeed:
    """A Simulation publishing the simulator's sensor topics on sim time to one node under test, in one
    executor with a listener node (``self.node``). ``extra_publishers``: more topics the harness feeds."""

    COVARIANCES = [np.eye(3) * 1e-6] * 3

    def __init__(self, context, sim, node_under_test, extra_publishers=()):
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import FluidPressure, Imu, JointState
        self.sim, self.params, self.tested = sim, sim.params, node_under_test
        self.node = Node("harness", context=context)
        self.clock = self.node.create_publisher(Clock, "/clock", RELIABLE)
        self.pub = {name: self.node.create_publisher(kind, name, RELIABLE) for name, kind in
                    (("imu", Imu), ("pressure", FluidPressure), ("actuator_states", JointState),
                     *extra_publishers)}
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.tested)
        self.executor.add_node(self.node)

    def wait_for_discovery(self, timeout: float = 20.0):
        """Until every publisher of the harness has matched the node under test's subscription (a message
        sent before that is lost to it, reliable or not); fails after ``timeout`` s (DDS discovery on one
        host takes 0.1 s or, often, 2.2 to 2.7 s)."""
        spin_until(self.executor, lambda: all(p.get_subscription_count() for p in (*self.pub.values(), self.clock)),
                   timeout, "the node under test to match the harness's publishers")

    def publish_sensors(self, topics, garbage=None, spins=5, timeout=0.005):
        """Publish /clock and the sensors at sim time t (``garbage``: messages replacing some), then spin."""
        from glider_sim.ros import convert as rc
        t, m = self.sim.t, self.sim.measure()
        self.clock.publish(rc.clock_msg(t))
        msgs = {"imu": rc.imu_msg(t, m.q, m.omega, m.specific_force, self.COVARIANCES, "enu"),
                "pressure": rc.pressure_msg(t, m.pressure, 1.0, "enu"),
                "actuator_states": rc.actuator_state_msg(t, m.actuators, m.actuator_rates, np.zeros(3),
                                                         self.params.vehicle.m_b0, "enu")}
        msgs.update(garbage or {})
        for name in topics:
            self.pub[name].publish(msgs[name])
        for _ in range(spins):
            self.executor.spin_once(timeout_sec=timeout)

    def close(self):
        self.executor.shutdown()
        self.tested.destroy_node()
        self.node.destroy_node()


def in_own_context(make_harness):
    """A harness built in a fresh rclpy context, closed and the context shut down afterwards (generator)."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    harness = make_harness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.shutdown(context=context)
