"""A free-running graph (issue 13 item 4): ``real_time_factor:=0``, simulator, controller and estimator in
separate processes over DDS, started as the launch file starts them (glider_sim.ros.launch_plan).

The simulator waits for the nodes it feeds (each reports what it has handled), so however far ahead of
real time it runs, the estimator keeps up: it never resets and uses every measurement (no sample dropped,
refused, unpaired or skipped), and the controller flies the dive without ABORT.
"""
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String

from glider_sim.ros.launch_plan import glider_plan
from glider_sim.ros.spin import RELIABLE
from ros_helpers import ros_args, spin_until, start, stop, write_scenario

NS = "/free_run"
MODULES = {"simulator": "glider_sim.ros.simulator_node", "controller": "glider_control.ros.controller_node",
           "estimator": "glider_estimation.ros.estimator_node"}
SIM_SECONDS = 240.0     # simulated s the run goes to (a liveness bound of 240 s wall, not a timing check)
COUNTERS = ("n_dropped_nonfinite", "n_dropped_out_of_order", "n_rejected_stamp", "n_rejected_actuators",
            "n_skipped_slot", "n_skipped_steps", "n_resets", "unpaired imu", "skipped imu",
            "rejected imu", "rejected pressure", "rejected actuator_states", "rejected stamp imu",
            "rejected stamp pressure", "rejected stamp actuator_states")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("free_run")
    # starts at 2 m, below the estimator's min_depth (1 m): no pause, so no grid step left open at a restart
    scenario = write_scenario(tmp / "s.yaml", actuators={"mode": "controller"}, duration=3600.0,
                              initial={"position": [0.0, 0.0, 2.0], "euler_deg": [0.0, -20.0, 0.0],
                                       "velocity": [0.3, 0.0, 0.0], "velocity_frame": "relative_to_flow",
                                       "actuators": {"r_px": 0.0103, "mu": 0.0, "m_b": 1.25}},
                              mission={"dive_depth": 60, "climb_depth": 5, "cycles": 2},
                              estimator={"measurements_per_update": 5})
    plan = glider_plan({"scenario": str(scenario), "flow": "", "namespace": NS, "real_time_factor": "0",
                        "publish_clock": "true", "record": "false", "bag": ""})
    assert [p[0] for p in plan] == ["simulator", "controller", "estimator"]
    assert plan[0][2]["wait_for"] == ["controller", "estimator"]
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    node = rclpy.create_node("free_run_probe", namespace=NS, context=context)
    seen = {"clock": [0.0], "estimator": [], "states": []}
    node.create_subscription(Clock, "/clock", lambda m: seen["clock"].append(m.clock.sec + m.clock.nanosec * 1e-9),
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: seen["estimator"].extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if s.name == "estimator"), RELIABLE)
    node.create_subscription(String, "mission_state", lambda m: seen["states"].append(m.data), RELIABLE)
    executor.add_node(node)
    processes = {exe: start(MODULES[exe], *ros_args(NS, **values), log=tmp / f"{exe}.log")
                 for exe, _, values in plan}
    wall0 = time.monotonic()
    try:
        spin_until(executor, lambda: seen["clock"][-1] >= SIM_SECONDS or any(p.poll() is not None
                                                                             for p in processes.values()),
                   240.0, f"the free-running simulator to reach {SIM_SECONDS:g} s")
        wall = time.monotonic() - wall0
        spin_until(executor, lambda: seen["estimator"], 30.0, "estimator diagnostics")
    finally:
        codes = {exe: stop(p) for exe, p in processes.items()}
        executor.remove_node(node)
        node.destroy_node()
        rclpy.shutdown(context=context)
    logs = {exe: (tmp / f"{exe}.log").read_text() for exe in plan_names(plan)}
    print(f"\nfree-running launch: {seen['clock'][-1]:.0f} s simulated in {wall:.1f} s wall "
          f"= {seen['clock'][-1] / wall:.0f}x real time (with the clock discovery wait)")
    return seen, codes, logs


def plan_names(plan):
    return [exe for exe, _, _ in plan]


def test_every_node_runs_to_the_end(run):
    seen, codes, logs = run
    assert seen["clock"][-1] >= SIM_SECONDS, f"stopped at {seen['clock'][-1]:.1f} s: {logs}"
    assert all(code == 0 for code in codes.values()), f"exit codes {codes}: {logs}"


def test_the_estimator_never_resets_and_uses_every_measurement(run):
    seen, _, logs = run
    last = seen["estimator"][-1]
    counted = {key: int(float(last[key])) for key in COUNTERS if key in last}
    assert set(counted) == set(COUNTERS), f"diagnostics without {set(COUNTERS) - set(counted)}: {last}"
    assert not any(counted.values()), f"measurements dropped, refused or the filter reset: {counted}\n" \
                                      f"{logs['estimator'][-3000:]}"
    assert int(float(last["n_updates"])) > 0, f"no filter update in {seen['clock'][-1]:.0f} s: {last}"
    assert "reset" not in logs["estimator"], logs["estimator"][-3000:]


def test_the_controller_flies_without_abort(run):
    seen, _, _ = run
    assert seen["states"] and "ABORT" not in seen["states"], seen["states"][-20:]
