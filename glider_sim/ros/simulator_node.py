"""``simulator`` node: steps a glider (``glider_sim.stepper``) and publishes sensors, truth and clock.

Topics, frames, QoS and parameters: INTERFACES.md and docs/ros.md. Each physics step advances sim time by
``1 / physics_rate``; each topic goes out every N steps (physics_rate / its rate), stamped with sim time.
Its pace (``glider_sim.ros.pacing``): its own timer, another node's /clock, or its caller's (a fleet,
``bringup``). ``~/reset`` restarts from the initial state, sim time going on one step later.
"""
from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from glider_sim.errors import ConfigError, NumericalError
from glider_sim.ros import convert as rc
from glider_sim.ros.clock import CLOCK_DISCOVERY, CLOCK_QOS, refuse_a_second_clock
from glider_sim.ros.declare import declare, given, typed
from glider_sim.ros.followers import Followers
from glider_sim.ros.glider_node import GliderNode
from glider_sim.ros.pacing import Pace
from glider_sim.ros.parameters import READ_ONLY, describe, parameter_defaults, scenario_of, sim_config
from glider_sim.ros.spin import PUBLISHED, RELIABLE, spin
from glider_sim.ros.robot import VehicleOutputs
from glider_sim.scenario import Scenario
from glider_sim.simulation import Simulation
from glider_sim.stepper import Stepper

WARN_EVERY = 5.0   # s (wall) between two warnings about actuator_cmd


class Simulator(GliderNode):
    """The simulated glider on the ROS graph; ``paced=False`` leaves the stepping to the caller."""

    def __init__(self, paced: bool = True, clock_discovery: float = 0.0, scenario: Scenario | None = None,
                 own_clock: bool = True, wake=None, frame_prefix: str = "", **kwargs):
        """``clock_discovery`` > 0: refuse a second /clock (``glider_sim.ros.clock``). A fleet's vehicle:
        ``scenario`` instead of the parameter's file, ``own_clock`` False (never a /clock publisher),
        ``wake`` what its followers call once caught up (the fleet's pace; default its own)."""
        super().__init__("simulator", **kwargs)
        path = typed("scenario", given(self, "scenario") or ("" if scenario is None else str(scenario.path)),
                     Parameter.Type.STRING)
        self._scenario = scenario if scenario is not None else scenario_of(path)
        defaults = parameter_defaults(self._scenario)
        self._names = tuple(defaults)
        wait_for = declare(self, {"scenario": path, **defaults, "wait_for": [""]}, describe,
                           read_only=READ_ONLY)["wait_for"]
        self.config = sim_config(self._values(), self._scenario)
        if clock_discovery > 0 and self.config.publish_clock:
            refuse_a_second_clock(self, clock_discovery)
        self._pub = {name: self.create_publisher(kind, name, PUBLISHED) for name, kind in rc.SIM_TOPICS.items()}
        self._last = {}                      # topic -> its last message, filled again for the next (convert)
        # a /clock publisher only with publish_clock true (read-only), never a fleet's vehicle's
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS) if self.config.publish_clock and own_clock else None
        self._diag_pub = self.create_publisher(DiagnosticArray, "/diagnostics", PUBLISHED)
        self.create_subscription(JointState, "actuator_cmd", self._on_actuator_cmd, RELIABLE)
        self.pace = Pace(self, self.config.dt, self)          # its timer only if paced
        self.followers = Followers(self, [n for n in wait_for if n], ("imu", "pressure", "actuator_states"),
                                   wake=wake or self.pace.resume)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_service(SetBool, "~/pause", self._on_pause)
        self.add_on_set_parameters_callback(self._check_parameters)
        self._start(t_origin=0.0)
        self._outputs = VehicleOutputs(self, self.sim.params, self.config.convention, frame_prefix, self.sim.plant.floor, self.config.tf_period)
        # stand-alone with publish_clock false: a follower of the graph's /clock (its node clock on sim time)
        self.paced, self.follows_clock = paced, paced and own_clock and not self.config.publish_clock
        if self.follows_clock:
            self.set_parameters([Parameter("use_sim_time", value=True)])
            self.pace.follow()
        else:
            self._repace()

    def _values(self, changes=()) -> dict:
        return {name: self.get_parameter(name).value for name in self._names} | {p.name: p.value for p in changes}

    def _check_parameters(self, changes) -> SetParametersResult:
        """Refuse a change that makes the configuration invalid; pacing and publishing follow at once,
        the vehicle, flow, initial state and seed from the next ~/reset."""
        try:
            config = sim_config(self._values(changes), self._scenario)
        except (ConfigError, NumericalError) as e:
            return SetParametersResult(successful=False, reason=str(e))
        pace_changed = config.real_time_factor != self.config.real_time_factor
        self.config, self.stepper.every, self._outputs.tf_period = config, dict(config.every), config.tf_period
        if pace_changed:
            self._repace()
        return SetParametersResult(successful=True)

    def _start(self, t_origin: float, paused: bool = False) -> None:
        """A fresh simulation from the configured initial state; ROS time = t_origin + sim.t."""
        self.stepper = Stepper(self.config.simulation(), self.config.every, t_origin, paused)
        self._cmd_problems = []              # since the last diagnostics
        self._diag_wall = (time.monotonic(), self.now())

    @property
    def sim(self) -> Simulation:     # the Simulation stepped
        return self.stepper.sim

    @property
    def failure(self) -> str | None:     # why stepping stopped (until ~/reset), else None
        return self.stepper.failure

    def now(self) -> float:
        """ROS (sim) time of the current state, s."""
        return self.stepper.now()

    def held(self) -> bool:
        """Whether a beat waits for the followers (free-running, they have not handled all sent so far)."""
        return self.stepper.running and not self.follows_clock and self.followers.holding(self.config.real_time_factor, self.get_logger())

    def step_if_out(self) -> None:
        """A step if running and the current state is out (the initial one goes out before the first)."""
        if self.stepper.running and self.stepper.out():
            self.advance()

    def advance(self) -> None:
        """One physics step (stopped: none, until ~/reset); a numerical failure stops it (ERROR on /diagnostics)."""
        if self.stepper.step():
            self._stopped()

    def advance_on(self, t: float) -> None:
        """A fleet's step to its time ``t`` (``step_if_out``), then this vehicle's time is ``t``."""
        self.step_if_out()
        self.stepper.t_origin = t - self.sim.t

    def _stopped(self) -> None:
        self.get_logger().error(f"simulation stopped: {self.failure}; call ~/reset to start again")
        self._repace()

    def _repace(self) -> None:
        if self.paced and not self.follows_clock:   # paced by its timer (not by a fleet or bringup)
            self.pace.set(self.config.real_time_factor, self.stepper.running)

    def publish(self) -> None:
        """/clock (with ``publish_clock`` true) and every topic due, once per step (free-running with ``wait_for``:
        once the followers are matched, none lost to them); paused or stopped, diagnostics at 1 Hz wall."""
        if self.failure is None and not self.stepper.out() and \
                (self.followers.started or self.config.real_time_factor > 0.0):
            if self._clock_pub is not None:
                self._clock_pub.publish(rc.clock_msg(self.now()))
            self.publish_outputs()
        elif time.monotonic() - self._diag_wall[0] >= 1.0:
            self._publish_diagnostics()

    def publish_outputs(self) -> None:
        """Every topic due at the current step, stamped with its sim time (a state that is unphysical, not
        finite or just outside a gridded field's domain stops the stepping instead)."""
        sample = self.stepper.take()
        if sample is None:
            return self._stopped()
        for topic, build, args in rc.sample_messages(sample, self.sim, self.config):
            msg = self._last[topic] = build(*args, msg=self._last.get(topic))
            self._pub[topic].publish(msg)
            self.followers.sent(self._pub[topic].topic_name, msg)     # for a free-running step's wait
        self._outputs.sent(self._last, sample.due)
        if sample.due["diagnostics"]:
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        wall, t = time.monotonic(), self.now()
        achieved = (t - self._diag_wall[1]) / max(wall - self._diag_wall[0], 1e-9)
        self._diag_wall = (wall, t)
        problems, self._cmd_problems = self._cmd_problems, []
        state = f"stopped: {self.failure}" if self.failure else "paused" if self.stepper.paused else "running"
        self._diag_pub.publish(rc.simulator_diagnostics(t, state, problems, achieved, self.config, self.sim,
                                                        self.get_namespace()))

    def _on_actuator_cmd(self, msg: JointState) -> None:
        """Hold the commanded set-points (any subset); refuse malformed, clamp out-of-range ones."""
        problems = rc.apply_actuator_cmd(msg, self.sim)
        if problems:
            self._cmd_problems += problems
            self.get_logger().warning("actuator_cmd: " + "; ".join(problems), throttle_duration_sec=WARN_EVERY)

    def _on_reset(self, request, response):
        self._start(t_origin=self.now() + self.sim.dt, paused=self.stepper.paused)
        self._repace()
        response.success, response.message = True, f"reset to the initial state at t = {self.now():.3f} s"
        return response

    def _on_pause(self, request, response):
        response.success = request.data or self.failure is None     # a stopped simulation resumes by ~/reset only
        if response.success:
            self.stepper.paused = request.data
            self._repace()
        response.message = ("paused" if request.data else "running") if response.success else f"stopped ({self.failure}); call ~/reset"
        return response


def main(args=None) -> int:
    return spin(lambda: Simulator(clock_discovery=CLOCK_DISCOVERY), "simulator", args)


if __name__ == "__main__":
    sys.exit(main())
