"""The ``controller`` node over DDS: fed the simulator's topics (from a Simulation, on sim time), it
publishes actuator_cmd and mission_state, survives garbage, refuses infeasible set-points, and goes
to ABORT when the imu stream stops."""
import math

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from glider_control.ros.controller_node import RELIABLE, ControllerNode
from glider_control.trim import glide_trim
from glider_sim.ros import convert as rc
from glider_sim.actuators import travel_limits
from glider_sim.flow import UniformFlow
from glider_sim.params import GliderParams
from glider_sim.simulation import Simulation
from ros_helpers import SensorFeed, in_own_context

TIMEOUT = 2.0        # s, the node's sensor_timeout here
DT = 0.1             # s, physics step = sensor period


class Harness(SensorFeed):
    """The simulator's sensor topics from a Simulation, a listener of the controller's outputs, and the
    last command applied to the simulation before each step."""

    def __init__(self, context):
        params = GliderParams()
        trim = glide_trim(params, 0.35, math.radians(25.0))
        sim = Simulation(params, UniformFlow([0.0, 0.0, 0.0]), trim.state(X=(0.0, 0.0, 10.0)), DT, seed=1)
        self.controller = ControllerNode(context=context, parameter_overrides=[
            Parameter("use_sim_time", value=True), Parameter("sensor_timeout", value=TIMEOUT),
            Parameter("control_rate", value=2.0)])
        super().__init__(context, sim, self.controller)
        self.commands, self.states = [], []
        self.node.create_subscription(JointState, "actuator_cmd", lambda m: self.commands.append((self.sim.t, m)),
                                      RELIABLE)
        self.node.create_subscription(String, "mission_state", lambda m: self.states.append((self.sim.t, m.data)),
                                      RELIABLE)
        self.wait_for_discovery()

    def step(self, topics=("imu", "pressure", "actuator_states"), garbage=None):
        """Publish clock and sensors at sim time t, let the nodes work, apply the last command, step."""
        self.publish_sensors(topics, garbage)
        if self.commands:
            sp, problems = rc.setpoint_from_joint_state(self.commands[-1][1], self.sim.setpoint,
                                                        self.params.vehicle.m_b0)
            assert sp is not None and not problems, \
                f"t = {self.sim.t:.1f} s: the controller's actuator_cmd is refused: {problems}"
            self.sim.set_setpoint(sp)
        self.sim.step()


@pytest.fixture(scope="module")
def flight():
    """One harness run in four phases, recorded for the tests below: 10 s of a dive; 1 s of garbage on
    every input; three run-time parameter changes; the imu stream stopped until ABORT (at most 3 timeouts)."""
    context = in_own_context(Harness)
    h = next(context)
    try:
        record = {"params": h.params, "lo_hi": travel_limits(h.params.actuators, h.params.vehicle)}
        for _ in range(100):                          # 10 s of a dive
            h.step()
        record["dive"] = {"t": h.sim.t, "commands": list(h.commands), "states": list(h.states)}

        nan_imu = rc.imu_msg(0.0, np.full(4, np.nan), np.zeros(3), np.zeros(3), SensorFeed.COVARIANCES, "enu")
        bad_joints = JointState(name=["moving_mass_position", "propeller"], position=[0.01])
        unknown_joints = JointState(name=["propeller"], position=[1.0], velocity=[0.0])
        nan_pressure = rc.pressure_msg(0.0, float("nan"), 1.0, "enu")
        n_before = len(h.commands)
        for k in range(10):                           # 1 s of garbage on every input
            garbage = [{"imu": nan_imu}, {"actuator_states": bad_joints}, {"actuator_states": unknown_joints},
                       {"pressure": nan_pressure}][k % 4]
            h.step(garbage=garbage)
        record["garbage"] = {"t": h.sim.t, "commands_during": len(h.commands) - n_before,
                             "state": h.controller.core.state, "status": dict(h.controller.core.status())}

        changes = {}
        for name, value in (("glide_angle_deg", 50.0), ("cycles", 5), ("speed", 0.3)):
            result = h.controller.set_parameters([Parameter(name, value=value)])[0]
            changes[name] = (result.successful, result.reason, h.controller.get_parameter(name).value)
        record["parameters"] = {"changes": changes, "speed": h.controller.core.config.speed}

        t_stop = h.sim.t
        while h.sim.t < t_stop + 3 * TIMEOUT and "ABORT" not in [s for _, s in h.states]:
            h.step(topics=("pressure", "actuator_states"))
        record["silent_imu"] = {"t_stop": t_stop, "t_end": h.sim.t, "aborts": [t for t, s in h.states if s == "ABORT"],
                                "reason": h.controller.core.mission.reason,
                                "last_command": np.array(h.commands[-1][1].position) if h.commands else None}
    finally:
        context.close()                                # the harness closed, its rclpy context shut down
    return record


def test_controller_node_flies_a_dive_with_set_points_within_travel(flight):
    dive, (lo, hi) = flight["dive"], flight["lo_hi"]
    m_b0 = flight["params"].vehicle.m_b0
    assert dive["commands"], f"no actuator_cmd in the first {dive['t']:.1f} s"
    states = [s for _, s in dive["states"]]
    assert "DIVE" in states, f"mission_state in the first {dive['t']:.1f} s: {sorted(set(states))}, no DIVE"
    for t, msg in dive["commands"]:
        assert tuple(msg.name) == rc.JOINT_NAMES, f"t = {t:.1f} s: actuator_cmd joints {tuple(msg.name)}"
        position = np.array(msg.position) + [0.0, 0.0, m_b0]   # ballast relative to neutral
        assert np.all(np.isfinite(position)) and np.all(position >= lo - 1e-12) and np.all(position <= hi + 1e-12), \
            f"t = {t:.1f} s: set-point [r_px, mu, m_b] = {position} outside [{lo}, {hi}]"


def test_controller_node_survives_garbage_on_every_input(flight):
    g = flight["garbage"]
    assert g["commands_during"] > 0, f"no actuator_cmd during 1 s of garbage (up to t = {g['t']:.1f} s)"
    assert g["state"] == "DIVE", f"after 1 s of garbage the mission is in {g['state']}, not DIVE"
    status = g["status"]
    rejected = {k: status[k] for k in ("imu_rejected", "actuator_states_rejected", "pressure_rejected")}
    assert rejected["imu_rejected"] >= 2 and rejected["actuator_states_rejected"] >= 5 \
        and rejected["pressure_rejected"] >= 2, f"rejection counts {rejected} (expected >= 2, 5, 2)"


def test_controller_node_refuses_infeasible_and_non_run_time_parameters(flight):
    changes = flight["parameters"]["changes"]
    ok, reason, value = changes["glide_angle_deg"]
    assert not ok and "mission.glide_angle_deg" in reason and "r_px" in reason, \
        f"glide_angle_deg 50: successful {ok}, reason {reason!r}"
    assert value == 25.0, f"glide_angle_deg is {value} after the refused change, not 25"
    ok, reason, _ = changes["cycles"]
    assert not ok and "cycles" in reason, f"cycles 5 at run time: successful {ok}, reason {reason!r}"
    ok, reason, value = changes["speed"]
    assert ok and value == 0.3, f"speed 0.3: successful {ok} ({reason!r}), parameter {value}"
    assert flight["parameters"]["speed"] == 0.3, f"the core flies {flight['parameters']['speed']} m/s, not 0.3"


def test_controller_node_aborts_on_a_silent_imu_with_the_safe_set_point(flight):
    s, (lo, _) = flight["silent_imu"], flight["lo_hi"]
    m_b0 = flight["params"].vehicle.m_b0
    assert s["aborts"], f"no ABORT by t = {s['t_end']:.1f} s, imu silent since {s['t_stop']:.1f} s"
    # sim time: timeout + control period + delivery
    assert s["aborts"][0] <= s["t_stop"] + TIMEOUT + 1.0, \
        f"ABORT at {s['aborts'][0]:.1f} s, {s['aborts'][0] - s['t_stop']:.1f} s after the imu stopped (timeout {TIMEOUT} s)"
    assert "imu" in s["reason"], f"abort reason {s['reason']!r} does not name the imu"
    safe = s["last_command"]
    assert safe is not None, "no actuator_cmd at all"
    assert safe[0] == lo[0] and safe[1] == 0.0 and safe[2] == pytest.approx(lo[2] - m_b0), \
        f"last actuator_cmd {safe}, expected the safe set-point [{lo[0]}, 0, {lo[2] - m_b0}]"
