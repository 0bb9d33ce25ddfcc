"""``bringup [SCENARIO.yaml] [--out DIR] [--duration S]``: a scenario end to end through the ROS graph.

One process, one single-threaded executor: the simulator, the controller (when the
scenario's actuators mode is ``controller``; otherwise a set-point schedule publishes the
scenario's held or scheduled set-points on ``actuator_cmd``), the estimator (unless
``--no-estimator``) and the recorder, all under ``/glider``, as
fast as the loop allows. Lock-step keeps the closed loop causal and
deterministic at any speed and load: after each physics step the simulator
publishes ``/clock`` and then the sensors and truth at the new time t, and the
executor runs rounds of callbacks until none is left, each round starting only
once every reliable message published so far has been acknowledged by its
readers (so each round sees the same messages on every run). Each node's
clock subscription comes first among its subscriptions, so its clock reads t
before its sensor callbacks run (checked after the first round). Only then does
the simulator step again: every node has handled everything stamped up to t
before the physics moves past t, and the controller's set-point at t holds over
the step from t, as in the headless loop.

The bag goes to ``DIR/bag/`` (replaced if it holds an earlier bag), the figures
to ``DIR/``. Exit code 0 at the scenario's end, 1 if the simulation stopped on a
non-finite state, 2 for a bad scenario or option or a graph that already has a /clock
(another simulator on the same ROS_DOMAIN_ID), 130 after SIGINT or SIGTERM (which stop the
run between two steps, with the bag closed).
"""
from __future__ import annotations

import os
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Mapping

import numpy as np
from rclpy.duration import Duration
from rclpy.event_handler import EventHandler
from rclpy.executors import TimeoutException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from glider_control.ros.controller_node import ControllerNode
from glider_estimation.ros.estimator_node import EstimatorNode
from glider_sim.apps.scenarios import check_scenario
from glider_sim.checks import ArgumentParser, check_output
from glider_sim.errors import ConfigError, NumericalError
from glider_sim.fleet import Fleet, FleetVehicle, load_fleet
from glider_sim.fleet import with_duration as fleet_with_duration
from glider_sim.ros import convert as rc
from glider_sim.ros.fleet_simulator import FleetSimulator
from glider_sim.apps.scenarios import node_parameters
from glider_sim.ros.recorder import Recorder
from glider_sim.ros.clock import CLOCK_QOS, other_clock_publishers
from glider_sim.ros.convert import SIM_TOPICS
from glider_sim.ros.liveview import LiveView
from glider_sim.ros.spin import EXECUTORS, FASTEST, PUBLISHED, RELIABLE, make_executor, ros_session
from glider_sim.scenario import Scenario, default_scenario_path
from glider_sim.ros.glider_node import GliderNode

NAMESPACE = "/glider"
LIVE_PORT = 8765          # Foxglove's default WebSocket port
RECORDED_GLOBALS = ("/clock", "/diagnostics", "/tf", "/tf_static")
SETTLE_TIMEOUT = Duration(seconds=30.0)      # (wall) a reliable message may take to be acknowledged
MAX_ROUNDS = 1000          # rounds of callbacks one stage may take (a loop between nodes otherwise)
CLOCK_NAMING = 5.0          # s (wall) at most the names of two /clock publishers may take to be discovered: the
#                            error names them (one came 1 s and more after its publisher under load, in CI)
LEAN = {"start_parameter_services": False}   # bringup is a batch run: no parameter services
# what the default scenario's graph moves at every step besides /clock: the simulator's topics due every
# step, and the topics the controller and the estimator each subscribe to
EVERY_STEP = ("imu", "pressure", "actuator_states", "ground_truth/odom", "ground_truth/current",
              "ground_truth/flow_gradient")
SENSORS = ("imu", "pressure", "actuator_states")


def overrides(values: Mapping[str, object], use_sim_time: bool) -> list[Parameter]:
    """rclpy parameter overrides (lists as float arrays, as the vehicle file holds them), without the
    type-description service (a batch run answers no queries)."""
    out = [Parameter("use_sim_time", value=use_sim_time), Parameter("start_type_description_service", value=False)]
    for name, value in values.items():
        if isinstance(value, (list, tuple)):
            value = [float(v) for v in value]
        out.append(Parameter(name, value=value))
    return out


def graph_node(node_class, parameters: Mapping[str, object], namespace: str = NAMESPACE) -> Node:
    """A node of the graph under ``namespace`` on sim time, lean (no parameter services), with ``parameters``."""
    return node_class(namespace=namespace, parameter_overrides=overrides(parameters, use_sim_time=True), **LEAN)


class SetpointSchedule(GliderNode):
    """Publishes a scenario's held or scheduled set-points on ``actuator_cmd`` (on change and at t = 0)."""

    def __init__(self, scn: Scenario, **kwargs):
        super().__init__("setpoint_schedule", **kwargs)
        self._scn = scn
        self._last = None
        self._pub = self.create_publisher(JointState, "actuator_cmd", PUBLISHED)

    def publish_at(self, t: float) -> None:
        setpoint = self._scn.setpoint_at(t)
        if self._last is None or not np.array_equal(setpoint, self._last):
            self._pub.publish(rc.joint_state_cmd(t, setpoint, self._scn.params.vehicle.m_b0))
            self._last = setpoint


class LockStep:
    """One single-threaded executor over ``nodes`` that runs a stage to completion (see the module doc).

    ``executor`` ``events`` (the EventsExecutor, the default where rclpy has it): the middleware queues
    an event per message as it is published (in the publishing thread, in publish order), and a round
    runs every event queued before it, up to a marker task put at the end of the queue, then the timers
    that fired in it, in the order of the nodes and their timers (the executor runs timers due at one
    time in no fixed order); rounds repeat until one ran no callback and no timer of the nodes is due. ``wait`` (SingleThreadedExecutor): a
    round runs the callbacks ready at one wait of the executor. Only the nodes that can have work take
    part in the next round: the active nodes of this round that may publish from a callback, and the
    subscribers of what those publish. ``passive`` nodes (the simulator, the recorder) never publish from
    a callback, so a round that ran only them ends the stage. The nodes are GliderNodes: the round learns
    which ran, and holds their timers, through the seam around their callbacks (``glider_node``).
    """

    def __init__(self, nodes: list[Node], passive: list[Node], executor: str = FASTEST):
        self.nodes = nodes
        self.passive = set(passive)
        self.kind = executor
        self.executor = make_executor(executor)
        self._active: set[Node] = set()   # the nodes that ran a callback in this round (events executor)
        self._due: list = []               # ((node index, timer order), callback) of the timers fired in this round
        # QoS event handlers only warn of incompatible QoS, which cannot arise between these nodes, and
        # each costs a slot in every wait: set aside while stepping (``close`` puts them back)
        self._set_aside = {node: [w for w in node.waitables if isinstance(w, EventHandler)] if executor == "wait"
                           else [] for node in nodes}
        for index, (node, handlers) in enumerate(self._set_aside.items()):
            if not isinstance(node, GliderNode):
                raise TypeError(f"lock-step: {node.get_fully_qualified_name()} is not a GliderNode")
            for handler in handlers:
                node.remove_waitable(handler)
            if executor == "events":
                node.run_subscription = self._counted(node)
                node.run_timer = self._deferred(node, index)
            self.executor.add_node(node)
        self.clocked = [n for n in nodes if n.get_parameter("use_sim_time").value]
        self.timers = [timer for n in self.clocked for timer in n.timers]
        subscribers: dict[str, set[Node]] = {}
        for node in nodes:
            for sub in node.subscriptions:
                subscribers.setdefault(sub.topic_name, set()).add(node)
        self.woken = {node: {node} | {s for p in node.publishers for s in subscribers.get(p.topic_name, ())}
                      for node in nodes if node not in self.passive}
        # each node's reliable publishers: what a round waits on to be acknowledged, those that have sent
        # since (only a node that ran a callback can have published since the last round)
        self.reliable = {n: [p for p in n.publishers if p.qos_profile.reliability == ReliabilityPolicy.RELIABLE]
                         for n in nodes}

    def _counted(self, node: GliderNode):
        """``node``'s way to run a subscription callback in a round: noted as active, then run."""
        def run(topic: str, callback, msg) -> None:
            self._active.add(node)
            callback(msg)
        return run

    def _deferred(self, node: GliderNode, index: int):
        """``node``'s way to run a timer callback in a round: held until the end of the round (the executor
        runs timers due at one time in no fixed order; the round runs them in the order of the nodes and
        of their timers)."""
        def hold(order: int, callback) -> None:
            self._active.add(node)
            self._due.append(((index, order), callback))
        return hold

    def _run_due_timers(self) -> None:
        due, self._due = sorted(self._due, key=lambda entry: entry[0]), []
        for _, callback in due:
            callback()

    def settle(self, t: float) -> None:
        """Handle everything published so far at sim time t: first round over every node, which must leave
        every clock at t (else /clock was not delivered with the data), then rounds until none is left.
        Each round starts once what the nodes published so far has been acknowledged: first every node's
        (the simulator published outside a round), then those of the nodes that ran a callback."""
        nodes, ns = self.nodes, round(t * 1e9)
        published = self.nodes
        for round_index in range(MAX_ROUNDS):
            for pub in (p for n in published for p in self.reliable[n] if p.sent):
                if not pub.wait_for_all_acked(SETTLE_TIMEOUT):
                    raise RuntimeError(f"lock-step: {pub.topic_name} not acknowledged within "
                                       f"{SETTLE_TIMEOUT.nanoseconds * 1e-9:g} s")
                pub.sent = False
            if self.kind == "events":
                self._active = set()
                self.executor.spin_until_future_complete(self.executor.create_task(_marker))
                self._run_due_timers()
                published = self._active
                done = not published and not any(timer.time_until_next_call() <= 0 for timer in self.timers)
            else:
                published = self._spin_round(nodes)
                nodes = [n for n in self.nodes if any(n in self.woken[a] for a in published if a in self.woken)]
                done = not nodes
            if round_index == 0 and any(n.get_clock().now().nanoseconds != ns for n in self.clocked):
                self._refuse_other_clocks()
                raise RuntimeError(f"lock-step: /clock at t = {t} s did not arrive with the data stamped t")
            if done:
                return
        raise RuntimeError(f"lock-step: the nodes still had work after {MAX_ROUNDS} rounds at t = {t} s")

    def _refuse_other_clocks(self) -> None:
        """ConfigError if /clock has publishers besides this graph's one (another simulator on the same
        ROS_DOMAIN_ID): their times reach the nodes' clocks between the steps."""
        count = self.nodes[0].count_publishers("/clock")
        if count > 1:
            names = other_clock_publishers(self.nodes[0], 0.0, naming_wait=CLOCK_NAMING)
            domain = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
            raise ConfigError("ROS_DOMAIN_ID", f"{domain}: /clock has {count} publishers on this graph "
                              f"({', '.join(names)}), bringup's and another's: bringup needs a graph without "
                              "another simulator; stop it, or run bringup with another ROS_DOMAIN_ID")

    def close(self) -> None:
        """Give the nodes back their event handlers, shut the executor down and destroy the nodes (the
        events executor holds its nodes' handles until it is shut down: a node destroyed before would
        live on, its /clock publisher seen by every later simulator of the process's graph)."""
        for node, handlers in self._set_aside.items():
            self.executor.remove_node(node)
            for handler in handlers:
                node.add_waitable(handler)
        self.executor.shutdown()
        for node in self._set_aside:
            node.destroy_node()

    def _spin_round(self, nodes: list[Node]) -> set[Node]:
        """Run the callbacks of ``nodes`` ready at one wait; the nodes that ran one."""
        active = set()
        while True:
            try:
                handler, _, node = self.executor.wait_for_ready_callbacks(0.0, nodes)
            except TimeoutException:
                return active
            handler()
            handler.result()          # re-raises an exception of the callback
            active.add(node)


def _marker() -> None:
    """The task that ends a round of the events executor (queued after every event of the round)."""


def _say(line: str) -> None:
    print(line, flush=True)


def run(scn: Scenario | Fleet, out: Path, duration: float, storage: str = "mcap", estimator: bool = True,
        progress=_say, executor: str = FASTEST, live=None) -> dict:
    """Fly ``scn`` (a scenario, under NAMESPACE, or a fleet, each vehicle under its namespace) for
    ``duration`` s through the ROS graph, recording to ``out/bag``; returns a summary.
    ``estimator=False`` leaves the estimators out; ``executor`` is a kind of glider_sim.ros.spin.EXECUTORS;
    ``live`` a LiveView (glider_sim.ros.liveview) given every message recorded."""
    fleet = scn if isinstance(scn, Fleet) else Fleet(scn.path, (FleetVehicle(NAMESPACE, scn),))
    sim = FleetSimulator(fleet, paced=False, **LEAN, parameter_overrides=overrides(
        {"real_time_factor": 0.0, "publish_clock": True}, use_sim_time=False),
        vehicle_kwargs={**LEAN, "parameter_overrides": overrides({}, use_sim_time=False)})
    nodes: list[Node] = [sim, *sim.vehicles]
    schedules = []
    for vehicle in fleet.vehicles:
        vehicle_scn, ns = vehicle.scenario, vehicle.namespace
        params = node_parameters(vehicle_scn, frame_prefix=fleet.frame_prefix(vehicle))
        if vehicle_scn.actuator_mode == "controller":
            nodes.append(graph_node(ControllerNode, params["controller"], ns))
        else:
            schedules.append(SetpointSchedule(vehicle_scn, namespace=ns, **LEAN,
                                              parameter_overrides=overrides({}, use_sim_time=False)))
        if estimator:
            nodes.append(graph_node(EstimatorNode, params["estimator"], ns))
    nodes += schedules
    topics = {p.topic_name: (p.msg_type, p.qos_profile) for n in nodes for p in n.publishers
              if p.topic_name in RECORDED_GLOBALS
              or any(p.topic_name.startswith(v.namespace + "/") for v in fleet.vehicles)}
    bag = out / "bag"
    if bag.exists():
        if not (bag / "metadata.yaml").is_file():
            raise ConfigError("--out", f"{bag} exists and is not a bag; not replacing it")
        shutil.rmtree(bag)
    out.mkdir(parents=True, exist_ok=True)
    recorder = Recorder(topics, tap=None if live is None else live.log,
                        namespace=fleet.vehicles[0].namespace if len(fleet.vehicles) == 1 else "/", **LEAN,
                        parameter_overrides=overrides({"output": str(bag), "storage": storage}, use_sim_time=True))
    lock = LockStep(nodes + [recorder], passive=[sim, *sim.vehicles, recorder], executor=executor)
    n_steps = int(round(duration / sim.dt))
    report_every = max(1, n_steps // 10)
    names = [n.get_name() if len(fleet.vehicles) == 1 else n.get_fully_qualified_name() for n in lock.nodes
             if n is not sim]
    stop = []          # SIGINT/SIGTERM end the run between two steps, the bag closed
    previous = {sig: signal.signal(sig, lambda *_: stop.append(sig)) for sig in (signal.SIGINT, signal.SIGTERM)}
    wall0 = time.perf_counter()
    try:
        for k in range(n_steps + 1):
            if stop:
                break
            if k:
                sim.advance()
                if sim.failure is not None:
                    break
            t = sim.now()
            sim.publish_clock()
            sim.publish_outputs()
            for schedule in schedules:
                schedule.publish_at(t)
            lock.settle(t)
            if k and k % report_every == 0:
                progress(f"bringup: t = {t:.0f} s of {duration:g} s, "
                         f"{t / (time.perf_counter() - wall0):.0f}x real time")
    finally:
        wall = time.perf_counter() - wall0
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        recorder.close()
        counts = dict(recorder.counts)
        lock.close()
    return {"simulated_s": sim.now(), "wall_s": wall, "real_time_factor": sim.now() / wall,
            "failure": sim.failure, "interrupted": bool(stop), "bag": bag, "counts": counts, "nodes": names}


def run_plumbing(duration: float, dt: float, out: Path, executor: str = FASTEST) -> float:
    """x real time of ``run``'s graph without its computation (``bench-ros``: the ceiling rclpy sets), on
    ``executor``: at every step of ``dt`` s, /clock and a message of each EVERY_STEP topic (default-valued,
    four joints, nine gradient entries) from one node; two sim-time nodes (as the controller and the
    estimator) subscribed to SENSORS with callbacks that do nothing, and the recorder writing every topic
    to a bag in ``out`` (removed after), in the lock-step."""
    ns = NAMESPACE
    source = GliderNode("simulator", namespace=ns, **LEAN, parameter_overrides=overrides({}, use_sim_time=False))
    clock = source.create_publisher(Clock, "/clock", CLOCK_QOS)
    messages = {topic: SIM_TOPICS[topic]() for topic in EVERY_STEP}
    joints = messages["actuator_states"]
    joints.name, joints.position, joints.velocity, joints.effort = ["joint"] * 4, [0.0] * 4, [0.0] * 4, [0.0] * 4
    messages["ground_truth/flow_gradient"].data = [0.0] * 9
    publishers = {topic: source.create_publisher(SIM_TOPICS[topic], topic, PUBLISHED) for topic in EVERY_STEP}
    sinks = [GliderNode(name, namespace=ns, **LEAN, parameter_overrides=overrides({}, use_sim_time=True))
             for name in ("controller", "estimator")]
    for sink in sinks:
        for topic in SENSORS:
            sink.create_subscription(SIM_TOPICS[topic], topic, lambda _: None, RELIABLE)
    recorded = [p for p in source.publishers                 # what run records of them
                if p.topic_name in RECORDED_GLOBALS or p.topic_name.startswith(ns + "/")]
    recorder = Recorder({p.topic_name: (p.msg_type, p.qos_profile) for p in recorded}, namespace=ns, **LEAN,
                        parameter_overrides=overrides({"output": str(out / "plumbing_bag")}, use_sim_time=True))
    lock = LockStep([source, *sinks, recorder], passive=[source, recorder], executor=executor)
    n_steps = int(round(duration / dt))
    wall0 = time.perf_counter()
    try:
        for k in range(n_steps + 1):
            stamp = rc.clock_msg(k * dt)
            clock.publish(stamp)
            for topic, msg in messages.items():
                if hasattr(msg, "header"):
                    msg.header.stamp = stamp.clock
                publishers[topic].publish(msg)
            lock.settle(k * dt)
        return n_steps * dt / (time.perf_counter() - wall0)
    finally:
        recorder.close()
        lock.close()
        shutil.rmtree(out / "plumbing_bag")


def main(argv=None) -> int:
    parser = ArgumentParser(prog="bringup", description=__doc__.split("\n")[0].split(": ", 1)[-1])
    parser.add_argument("scenario", nargs="?", default=None, help=f"scenario YAML or shipped name, as given, else relative to the share dir "
                        f"(default {default_scenario_path()})")
    parser.add_argument("--out", default="out", type=Path, help="output folder (default out/)")
    parser.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--storage", choices=("mcap", "sqlite3"), default="mcap")
    parser.add_argument("--no-plots", action="store_true", help="record the bag only")
    parser.add_argument("--no-estimator", action="store_true", help="leave the estimator out (faster)")
    parser.add_argument("--executor", choices=EXECUTORS, default=FASTEST,
                        help=f"rclpy executor (default {FASTEST}, the fastest this rclpy has)")
    parser.add_argument("--foxglove", type=int, nargs="?", const=LIVE_PORT, metavar="PORT",
                        help=f"serve the topics live to Foxglove on ws://localhost:PORT (default {LIVE_PORT})")
    args = parser.parse_args(argv)
    try:
        fleet = load_fleet(args.scenario or default_scenario_path())
        for vehicle in fleet.vehicles:
            check_scenario(vehicle.scenario)
        if args.duration is not None:           # finite, > 0, within the step bound: it caps the run
            fleet = fleet_with_duration(fleet, args.duration)
        duration = fleet.duration
        check_output("--out", args.out, folder=True)
        if (args.out / "bag").exists() and not (args.out / "bag" / "metadata.yaml").is_file():
            raise ConfigError("--out", f"{args.out / 'bag'} exists and is not a bag; not replacing it")
        live = None if args.foxglove is None else LiveView(args.foxglove)
        try:
            with ros_session():
                summary = run(fleet, args.out, duration, args.storage, estimator=not args.no_estimator,
                              executor=args.executor, live=live)
        finally:
            if live is not None:
                live.close()
    except ConfigError as e:
        print(f"bringup: error: {e}", file=sys.stderr)
        return 2
    except NumericalError as e:        # valid input on which the numerics failed (a trim, a blow-up)
        print(f"bringup: error: {e}", file=sys.stderr)
        return 1
    print(f"bringup: {', '.join(summary['nodes'])}: simulated {summary['simulated_s']:.1f} s in "
          f"{summary['wall_s']:.1f} s wall = {summary['real_time_factor']:.1f}x real time; "
          f"bag {summary['bag']} ({sum(summary['counts'].values())} messages)")
    if summary["interrupted"]:
        print("bringup: interrupted; the bag is closed", file=sys.stderr)
        return 130
    if summary["failure"] is not None:
        print(f"bringup: the simulation stopped: {summary['failure']}", file=sys.stderr)
        return 1
    if not args.no_plots:
        from glider_sim.apps.plots import plot_bag
        for path in plot_bag(summary["bag"], args.out):
            print(f"bringup: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
