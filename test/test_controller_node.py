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
            assert sp is not None and not problems
            self.sim.set_setpoint(sp)
        self.sim.step()


@pytest.fixture
def harness():
    yield from in_own_context(Harness)


def test_controller_node_flies_survives_garbage_refuses_infeasible_and_aborts_on_a_silent_imu(harness):
    h = harness
    for _ in range(100):                          # 10 s of a dive
        h.step()
    assert h.commands and ("DIVE" in [s for _, s in h.states])
    lo, hi = travel_limits(h.params.actuators, h.params.vehicle)
    for _, msg in h.commands:
        assert tuple(msg.name) == rc.JOINT_NAMES
        position = np.array(msg.position) + [0.0, 0.0, h.params.vehicle.m_b0]   # ballast relative to neutral
        assert np.all(np.isfinite(position)) and np.all(position >= lo - 1e-12) and np.all(position <= hi + 1e-12)

    nan_imu = rc.imu_msg(0.0, np.full(4, np.nan), np.zeros(3), np.zeros(3), SensorFeed.COVARIANCES, "enu")
    bad_joints = JointState(name=["moving_mass_position", "propeller"], position=[0.01])
    unknown_joints = JointState(name=["propeller"], position=[1.0], velocity=[0.0])
    nan_pressure = rc.pressure_msg(0.0, float("nan"), 1.0, "enu")
    n_before = len(h.commands)
    for k in range(10):                           # 1 s of garbage on every input
        garbage = [{"imu": nan_imu}, {"actuator_states": bad_joints}, {"actuator_states": unknown_joints},
                   {"pressure": nan_pressure}][k % 4]
        h.step(garbage=garbage)
    assert len(h.commands) > n_before and h.controller.core.state == "DIVE"
    status = h.controller.core.status()
    assert status["imu_rejected"] >= 2 and status["actuator_states_rejected"] >= 5 and status["pressure_rejected"] >= 2

    result = h.controller.set_parameters([Parameter("glide_angle_deg", value=50.0)])[0]
    assert not result.successful and "mission.glide_angle_deg" in result.reason and "r_px" in result.reason
    assert h.controller.get_parameter("glide_angle_deg").value == 25.0
    result = h.controller.set_parameters([Parameter("cycles", value=5)])[0]
    assert not result.successful and "cycles" in result.reason
    result = h.controller.set_parameters([Parameter("speed", value=0.3)])[0]
    assert result.successful and h.controller.core.config.speed == 0.3

    t_stop = h.sim.t
    while h.sim.t < t_stop + 3 * TIMEOUT and "ABORT" not in [s for _, s in h.states]:
        h.step(topics=("pressure", "actuator_states"))
    aborts = [t for t, s in h.states if s == "ABORT"]
    assert aborts and aborts[0] <= t_stop + TIMEOUT + 1.0         # sim time: timeout + control period + delivery
    assert "imu" in h.controller.core.mission.reason
    safe = np.array(h.commands[-1][1].position)
    assert safe[0] == lo[0] and safe[1] == 0.0 and safe[2] == pytest.approx(lo[2] - h.params.vehicle.m_b0)
