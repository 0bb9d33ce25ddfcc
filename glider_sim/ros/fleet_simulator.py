"""``fleet_simulator`` node: every glider of a fleet file stepped in one process, on one ``/clock``.

    fleet_simulator --ros-args -p scenario:=fleet [-p real_time_factor:=1.0] [-p publish_clock:=true]

Each vehicle of the fleet (glider_sim.fleet) is a ``simulator`` node under its namespace (its topics,
``~/reset``, ``~/pause`` and parameters exactly as a lone simulator's, docs/ros.md), built from its
vehicle's scenario; this node, ``/fleet_simulator``, steps them all on one time grid and publishes the
one ``/clock``. Every physics step: each running vehicle takes its RK4 step (its own held set-point),
/clock goes out at the new time t, then each vehicle publishes what is due at t, stamped t. A vehicle
that is paused, stopped or reset stays on the fleet's clock (its stamps are always the fleet's time).
The vehicles step one by one: three RK4 steps cost ~96 us one by one, ~70 us batched, against
milliseconds of messages and callbacks per fleet step, so batching would save under 0.5 % (docs/ros.md,
"Fleets"). ``bringup`` steps the same
object in lock-step (``paced=False``). Started on its own with ``publish_clock`` true, it refuses to
start when another node publishes /clock, as the simulator does.
"""
from __future__ import annotations

import sys

from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg

from glider_sim.checks import as_float
from glider_sim.errors import ConfigError
from glider_sim.fleet import Fleet, load_fleet
from glider_sim.ros import convert as rc
from glider_sim.ros.declare import declare
from glider_sim.ros.pacing import Pace
from glider_sim.ros.parameters import check_real_time_factor
from glider_sim.ros.clock import CLOCK_DISCOVERY, CLOCK_QOS, refuse_a_second_clock
from glider_sim.ros.simulator_node import Simulator
from glider_sim.ros.spin import spin
from glider_sim.ros.glider_node import GliderNode


class FleetSimulator(GliderNode):
    """The fleet's vehicles (``vehicles``: one Simulator node each) on one clock."""

    def __init__(self, fleet: Fleet | None = None, paced: bool = True, clock_discovery: float = 0.0,
                 vehicle_kwargs: dict | None = None, **kwargs):
        """``fleet`` instead of the file the ``scenario`` parameter names; ``vehicle_kwargs``: what each
        vehicle's Simulator node is built with besides its namespace and scenario."""
        super().__init__("fleet_simulator", **kwargs)
        descriptions = {
            "scenario": "fleet (or scenario) YAML, found as the simulator's scenario is",
            "real_time_factor": "simulated s per wall s; 0 = as fast as possible",
            "publish_clock": "publish /clock (the vehicles' nodes then run with use_sim_time)",
            "wait_for": "each vehicle's followers (names in its namespace), waited for at real_time_factor 0"}
        values = declare(self, {"scenario": "" if fleet is None else str(fleet.path), "real_time_factor": 1.0,
                                "publish_clock": True, "wait_for": [""]}, descriptions.get,
                         read_only=("scenario", "publish_clock", "wait_for"))
        path, rtf, wait_for = values["scenario"], values["real_time_factor"], values["wait_for"]
        self.publish_clock_enabled = values["publish_clock"]
        if fleet is None:
            if not path:
                raise ConfigError("scenario", "a fleet file is required (a scenario file with vehicles:), e.g. fleet")
            try:
                fleet = load_fleet(path)
            except ConfigError as e:
                raise ConfigError("scenario", str(e)) from None
        self.real_time_factor = check_real_time_factor(as_float("real_time_factor", rtf))
        self.dt = fleet.dt
        if clock_discovery > 0 and self.publish_clock_enabled:
            refuse_a_second_clock(self, clock_discovery)
        self.pace = Pace(self, self.dt, self)          # its timer only if paced
        # the process's ROS arguments are this node's: a global -r __ns:= would put every vehicle in one
        # namespace; what a vehicle needs from them (wait_for) it gets here
        extra = dict(vehicle_kwargs or {})
        overrides = [Parameter("real_time_factor", value=0.0), Parameter("publish_clock", value=False),
                     Parameter("wait_for", value=list(wait_for)), *extra.pop("parameter_overrides", [])]
        self.vehicles = [Simulator(paced=False, scenario=v.scenario, own_clock=False, wake=self.pace.resume,
                                   frame_prefix=fleet.frame_prefix(v), namespace=v.namespace,
                                   parameter_overrides=overrides, use_global_arguments=False, **extra)
                         for v in fleet.vehicles]
        self.steps = 0
        self._published = -1             # the fleet's step last published
        self._clock_pub = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS) if self.publish_clock_enabled else None
        self.paced = paced
        self.add_on_set_parameters_callback(self._check_parameters)
        if paced:
            self.pace.set(self.real_time_factor)

    def now(self) -> float:
        """The fleet's sim time, s."""
        return self.steps * self.dt

    @property
    def failure(self) -> str | None:
        """Why a vehicle stopped (the first), None while all run."""
        return next((f"{v.get_namespace()}: {v.failure}" for v in self.vehicles if v.failure is not None), None)

    def _check_parameters(self, changes) -> SetParametersResult:
        for p in changes:
            if p.name == "real_time_factor":
                try:
                    self.real_time_factor = check_real_time_factor(as_float(p.name, p.value))
                except ConfigError as e:
                    return SetParametersResult(successful=False, reason=str(e))
                if self.paced:
                    self.pace.set(self.real_time_factor)
        return SetParametersResult(successful=True)

    def tick(self) -> None:
        """One beat (``glider_sim.ros.pacing``)."""
        self.pace.beat()

    def held(self) -> bool:
        """Free-running: whether a vehicle's followers have not yet handled all it sent."""
        return self.real_time_factor == 0.0 and \
            any(v.followers.holding(0.0, v.get_logger()) for v in self.vehicles)

    def step_if_out(self) -> None:
        """A step of every vehicle, none at the first beat (the initial states go out first, as bringup's
        t = 0)."""
        if self._published == self.steps:
            self.advance()

    def publish(self) -> None:
        self.publish_clock()
        self.publish_outputs()
        self._published = self.steps

    def advance(self) -> None:
        """One physics step of every running vehicle whose current state is out (one just reset first
        publishes its initial state, as a lone simulator does); every vehicle's time set to the fleet's."""
        self.steps += 1
        t = self.now()
        for vehicle in self.vehicles:
            vehicle.advance_on(t)

    def publish_clock(self) -> None:
        if self._clock_pub is not None:
            self._clock_pub.publish(rc.clock_msg(self.now()))

    def publish_outputs(self) -> None:
        """What each vehicle has due at the fleet's time (a paused or stopped one: its diagnostics at 1 Hz wall)."""
        for vehicle in self.vehicles:
            vehicle.publish()

    def close(self) -> None:
        for vehicle in self.vehicles:
            vehicle.destroy_node()


def main(args=None) -> int:
    return spin(lambda: FleetSimulator(clock_discovery=CLOCK_DISCOVERY), "fleet_simulator", args)


if __name__ == "__main__":
    sys.exit(main())
