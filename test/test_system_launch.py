"""The stock ROS 2 command line on the installed package, as a user runs it (issue 19).

``colcon build`` of the package, ``source install/setup.bash``, then ``ros2 launch glider_sim ...``,
``ros2 run`` and ``ros2 param`` from a folder outside the repository. The stock ros2cli, launch and
launch_ros of Jazzy are not on PyPI: they come from ``../shared/ros-cli`` next to the repository
(installed into the test venv by its ``install.sh``); where that folder is absent (a user's clone)
these tests skip and say so. A probe node in this process reads the topics over DDS.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import rclpy
import yaml
from build_helpers import colcon_build
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_helpers import BUNDLE, install_bundle, ros_env, stamp_seconds
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import BatteryState, FluidPressure, Imu, JointState
from std_msgs.msg import String

from glider_sim.ros.clock import CLOCK_QOS

pytestmark = [pytest.mark.system, pytest.mark.colcon]

# the probe's subscriptions: reliable, and a history that holds every message while the CLI runs
DEEP = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
LAUNCH_SECONDS = 15.0        # wall s each launch runs before it is stopped (10 s of steady rates)
CLI = ("--no-daemon", "--spin-time", "3")       # ros2 param/node: no daemon left behind, discovery time
# the documented rates (docs/ros.md): topic -> (type, Hz of its header stamps in sim time)
SENSORS = {"imu": (Imu, 10.0), "pressure": (FluidPressure, 10.0), "actuator_states": (JointState, 10.0),
           "ground_truth/odom": (Odometry, 10.0), "battery": (BatteryState, 1.0),
           "actuator_cmd": (JointState, 1.0),             # the controller: control_rate
           "estimator/odom": (Odometry, 2.0)}             # the estimator: 10 Hz / measurements_per_update 5
SIMULATED = ("imu", "pressure", "actuator_states", "ground_truth/odom", "battery")      # the simulator's


@pytest.fixture(scope="module")
def stock(tmp_path_factory):
    """(environment, workspace, a working folder outside the repository) with the stock CLI installed
    into this venv and the package built by colcon with this venv's interpreter."""
    if not install_bundle():
        pytest.skip(f"the stock ROS 2 CLI (ros2 launch, launch_ros) is not on PyPI and {BUNDLE} is absent")
    workspace = tmp_path_factory.mktemp("ws")
    colcon_build(workspace, python=sys.executable)
    env = ros_env()
    env.pop("PYTHONPATH")                        # the installed package, not the repository
    env.update(AMENT_PREFIX_PATH=sys.prefix, PATH=f"{Path(sys.executable).parent}:{env['PATH']}",
               ROS_HOME=str(tmp_path_factory.mktemp("ros_home")))
    return env, workspace, tmp_path_factory.mktemp("user")


def sourced(stock, *command: str) -> list[str]:
    """``command`` run by bash after ``source install/setup.bash``."""
    _, workspace, _ = stock
    return ["bash", "-c", f'source {workspace}/install/setup.bash && exec "$@"', "ros2", *command]


def ros2(stock, *args: str) -> subprocess.CompletedProcess:
    env, _, cwd = stock
    return subprocess.run(sourced(stock, "ros2", *args), env=env, cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)


def ros2_together(stock, *calls: tuple[str, ...]) -> list[subprocess.CompletedProcess]:
    """Several ``ros2 param`` calls at once (each spends seconds on discovery), their results in order."""
    with ThreadPoolExecutor(len(calls)) as pool:
        return list(pool.map(lambda args: ros2(stock, "param", *args), calls))


_STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def no_leftovers():
    """After each test, every process group it started is gone (a failed assertion skips its stop; a
    leftover launch would publish into the next test's graph)."""
    yield
    while _STARTED:
        process = _STARTED.pop()
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()


def start(stock, *args: str, log: Path) -> subprocess.Popen:
    """``ros2 ARGS`` in the background, in a session and process group of its own (SIGINT reaches it as
    Ctrl-C would)."""
    env, _, cwd = stock
    process = subprocess.Popen(sourced(stock, "ros2", *args), env=env, cwd=cwd, stdout=open(log, "w"),
                               stderr=subprocess.STDOUT, start_new_session=True)
    _STARTED.append(process)
    return process


def interrupt(process: subprocess.Popen, log: Path) -> tuple[int, str]:
    """Ctrl-C: SIGINT to the process group (as a terminal sends it), then the exit code and output (killed,
    and the test failed, after 60 s)."""
    os.killpg(process.pid, signal.SIGINT)
    try:
        process.wait(60)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        pytest.fail(f"still running 60 s after SIGINT:\n{log.read_text()[-3000:]}")
    return process.returncode, log.read_text()


class Probe:
    """A node of this process, spinning in a thread of its own while the test runs the CLI, that keeps the
    header stamps (sim s) of each topic it subscribes to."""

    def __init__(self, topics: dict[str, type]):
        self.context = Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("system_probe", context=self.context)
        self.stamps = {topic: [] for topic in topics}
        for topic, kind in topics.items():
            self.node.create_subscription(kind, topic, lambda msg, t=topic: self.stamps[t].append(
                stamp_seconds(msg) if hasattr(msg, "header") else None), CLOCK_QOS if kind is Clock else DEEP)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def wait(self, condition, what: str, timeout: float = 120.0) -> None:
        """Until ``condition()`` holds (a liveness bound of ``timeout`` s, not a timing check)."""
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f"timed out after {timeout} s waiting for {what()}"
            time.sleep(0.05)

    def wait_for_all(self) -> None:
        self.wait(lambda: all(self.stamps.values()),
                  lambda: f"a message on {sorted(t for t, s in self.stamps.items() if not s)}")

    def wait_for_nodes(self, names: set[str]) -> None:
        """Until the graph holds every node of ``names`` (full names)."""
        def seen():
            return {f"{ns.rstrip('/')}/{n}" for n, ns in self.node.get_node_names_and_namespaces()}
        self.wait(lambda: names <= seen(), lambda: f"the nodes {sorted(names - seen())}")

    def close(self) -> None:
        self.executor.shutdown()
        self.thread.join()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def check_rates(stamps: dict[str, list[float]], rates: dict[str, float]) -> None:
    """Each topic (names relative to the vehicle's namespace) at its documented rate (sim time) once its node runs (after the first 5 s of stamps: a
    node started after the simulator catches up with its clock). The simulator's own topics are on its
    step grid, one period apart, none missing; the others come from timers of their nodes on the /clock
    they receive, at the documented rate on average: within 10 %, since a node on a loaded machine that
    falls behind the wall-clock pace skips a period now and then (measured: 5.5 % low with a load of 6
    on the two cores), never publishes more often."""
    for topic, hz in rates.items():
        steady = [t for t in stamps[topic] if t >= stamps[topic][0] + 5.0]
        steps = [b - a for a, b in zip(steady, steady[1:])]
        assert len(steps) >= 5, (topic, steps)
        if topic in SIMULATED:
            assert all(abs(s - 1.0 / hz) < 1e-6 for s in steps), (topic, hz, steps)
        else:
            assert 0.9 * hz < len(steps) / (steady[-1] - steady[0]) < 1.01 * hz, (topic, hz, steps)


def test_glider_launch_on_the_stock_cli(stock, tmp_path):
    """``ros2 launch glider_sim glider.launch.py``: every node up, the topics at their rates, a mission
    set-point read as a double and changed, a bad change refused with the type kept; a killed node
    brings the launch down with a line of the launch naming it, and ros2 launch exits 1."""
    log = tmp_path / "launch.log"
    launch = start(stock, "launch", "glider_sim", "glider.launch.py", log=log)
    probe = Probe({f"/glider/{t}": kind for t, (kind, _) in SENSORS.items()} | {"/glider/mission_state": String})
    try:
        probe.wait_for_all()
        t0 = time.monotonic()
        probe.wait_for_nodes({"/glider/simulator", "/glider/controller", "/glider/estimator"})
        controller = (*CLI, "/glider/controller", "dive_depth")
        get, refused, wrong = ros2_together(stock, ("get", *controller), ("set", *controller, "20000"),
                                            ("set", *controller, "abc"))
        assert get.stdout.strip() == "Double value is: 100.0", get
        assert "Setting parameter failed" in refused.stdout and "[1, 11000]" in refused.stdout, refused
        assert "Setting parameter failed" in wrong.stdout, wrong
        described, taken = ros2_together(stock, ("describe", *controller), ("set", *controller, "80"))  # after them
        assert "Type: double" in described.stdout, described
        assert "Set parameter successful" in taken.stdout, taken
        time.sleep(max(0.0, LAUNCH_SECONDS - (time.monotonic() - t0)))
        check_rates({t.removeprefix("/glider/"): s for t, s in probe.stamps.items()},
                    {t: hz for t, (_, hz) in SENSORS.items()})
        assert len(probe.stamps["/glider/mission_state"]) >= 5          # on change and at 1 Hz
    finally:
        probe.close()
    controller = subprocess.run(["pgrep", "-f", "-s", str(launch.pid), "lib/glider_sim/controller"],
                                capture_output=True, text=True).stdout.split()
    assert len(controller) == 1, controller
    subprocess.run(["kill", "-KILL", controller[0]], check=True)
    try:
        code = launch.wait(60)
    except subprocess.TimeoutExpired:
        os.killpg(launch.pid, signal.SIGKILL)
        pytest.fail(f"the launch went on after its controller was killed:\n{log.read_text()[-3000:]}")
    out = log.read_text()
    assert code == 1, out[-3000:]
    assert "[launch.user]: /glider/controller was killed by SIGKILL: shutting the launch down" in out, out[-3000:]
    assert "Traceback" not in out, out


def test_fleet_launch_on_the_stock_cli(stock, tmp_path):
    """``ros2 launch glider_sim fleet.launch.py``: one /clock, each glider's topics at their rates and its
    mission flown; Ctrl-C stops every process cleanly within launch's SIGINT grace, no traceback."""
    log = tmp_path / "fleet.log"
    launch = start(stock, "launch", "glider_sim", "fleet.launch.py", log=log)
    gliders = ("/glider1", "/glider2", "/glider3")
    topics = {f"{ns}/{t}": SENSORS[t][0] for ns in gliders for t in ("imu", "actuator_cmd", "estimator/odom")}
    probe = Probe(topics)
    try:
        probe.wait_for_all()
        probe.wait_for_nodes({"/fleet_simulator", *(f"{ns}/{n}" for ns in gliders for n in ("controller", "estimator"))})
        assert probe.node.count_publishers("/clock") == 1
        time.sleep(LAUNCH_SECONDS)
        for ns in gliders:
            check_rates({t.removeprefix(f"{ns}/"): s for t, s in probe.stamps.items() if t.startswith(f"{ns}/")},
                        {t: SENSORS[t][1] for t in ("imu", "actuator_cmd", "estimator/odom")})
    finally:
        probe.close()
    code, out = interrupt(launch, log)
    assert code == 0, out[-3000:]
    assert out.count("process has finished cleanly") == 7, out[-3000:]   # fleet_simulator, 3 x 2 nodes
    assert "escalating to 'SIGTERM'" not in out and "Traceback" not in out, out


def holds_sigint(pid: int) -> bool:
    """Whether process ``pid`` has SIGINT blocked: glider_sim.apps.executables is imported, and its node's
    module still imports."""
    status = Path(f"/proc/{pid}/status").read_text()
    (blocked,) = (line.split()[1] for line in status.splitlines() if line.startswith("SigBlk:"))
    return bool(int(blocked, 16) & (1 << (signal.SIGINT - 1)))


@pytest.mark.parametrize("delay", [0.0, 1.0, 2.5])
def test_a_sigint_during_start_up_ends_every_node_quietly(stock, tmp_path, delay):
    """Ctrl-C ``delay`` s after each node has blocked SIGINT (the first line of its executables module),
    while they load the compiled model (about 2 s) or look for another /clock (4 s): each ends with no
    traceback and exit code 0. (One before that line, in the interpreter's start-up and the console
    script's look-up of its entry point, is Python's.)"""
    log = tmp_path / "early.log"
    launch = start(stock, "launch", "glider_sim", "glider.launch.py", log=log)
    deadline = time.monotonic() + 60.0
    while len(pids := re.findall(r"process started with pid \[(\d+)\]", log.read_text())) < 3:
        assert time.monotonic() < deadline and launch.poll() is None, log.read_text()
        time.sleep(0.05)                   # the launch's own output: there is no event to wait on
    waiting = {int(p) for p in pids}
    while waiting:                         # each holds SIGINT for a second or more: a 5 ms look sees it
        waiting = {p for p in waiting if not holds_sigint(p)}
        assert time.monotonic() < deadline, f"{waiting} never held SIGINT:\n{log.read_text()}"
        time.sleep(0.005)
    time.sleep(delay)                      # within the nodes' start-up (imports, the /clock look)
    code, out = interrupt(launch, log)
    assert code == 0 and "Traceback" not in out, out
    assert out.count("process has finished cleanly") == 3, out


def test_ros2_run_with_a_parameter_file_of_lists(stock, tmp_path):
    """``ros2 run glider_sim simulator --ros-args --params-file F`` with lists as launch_ros writes them
    (``!!python/tuple``) and integers where doubles go: the node takes them as rcl does."""
    params = tmp_path / "lists.yaml"
    params.write_text("/**:\n  ros__parameters:\n    r_rb: !!python/tuple\n    - 0.0\n    - 0.0\n    - 0.005\n"
                      "    gyro_bias: [0, 0, 0]\n    real_time_factor: 2\n")
    log = tmp_path / "run.log"
    node = start(stock, "run", "glider_sim", "simulator", "--ros-args", "-r", "__ns:=/listed",
                 "--params-file", str(params), log=log)
    probe = Probe({"/listed/imu": Imu})
    try:
        probe.wait_for_all()
        probe.wait_for_nodes({"/listed/simulator"})
    finally:
        probe.close()
    dumped = ros2(stock, "param", "dump", *CLI, "/listed/simulator")
    got = yaml.safe_load(dumped.stdout)["/listed/simulator"]["ros__parameters"]
    assert got["r_rb"] == [0.0, 0.0, 0.005] and got["gyro_bias"] == [0.0, 0.0, 0.0], dumped.stdout
    assert got["real_time_factor"] == 2.0 and isinstance(got["real_time_factor"], float), dumped.stdout
    code, out = interrupt(node, log)
    assert code == 0 and "Traceback" not in out, out
