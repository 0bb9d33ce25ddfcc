"""What the launch files start, and the launch actions that start it.

A plan is plain data, a list of ``(executable, namespace, parameters)``, one per node, from the launch
arguments (strings, as ``LaunchConfiguration.perform`` gives them), testable without ``launch`` or
``launch_ros``: ``launch/glider.launch.py`` runs ``glider_plan`` (one vehicle), ``launch/fleet.launch.py``
``fleet_plan`` (one ``fleet_simulator`` process for every vehicle, a controller and an estimator per
vehicle). ``launch_description`` turns a plan into launch actions: each node, and a handler that shuts
the launch down when it exits while the launch runs: a log line of the launch itself naming the node and
how it ended (``LogInfo``, words of ``shutdown_reason``), then ``Shutdown``; a node that failed (a
non-zero exit code, or killed by a signal) also makes ``ros2 launch`` exit 1 (an action that raises
``NodeFailed``, which stock launch logs as an error and turns into its exit code). A node that the launch's
shutdown (Ctrl-C) stops, cleanly or by launch's SIGINT or SIGTERM, is not reported; one that fails then
(a crash while it closes its bag, say) is.

``launch`` and ``launch_ros`` are imported when a launch file runs, not when this module is imported:
neither is on PyPI.
"""
from __future__ import annotations

import shutil
import signal
from typing import Callable, Mapping, Sequence

from glider_sim.apps.scenarios import node_parameters
from glider_sim.checks import as_float
from glider_sim.errors import ConfigError
from glider_sim.fleet import load_fleet
from glider_sim.scenario import Scenario, default_scenario_path, load_scenario
from glider_sim.share import share_dir

SIM_TIME = {"use_sim_time": True}
# (name, default, description) of the launch arguments
COMMON_ARGUMENTS = (
    ("real_time_factor", "1.0", "simulated s per wall s; 0 = as fast as possible"),
    ("publish_clock", "true", "publish /clock (false: follow the /clock already on the graph)"),
    ("record", "false", "also run the recorder"),
    ("bag", "glider_bag", "bag folder for record:=true"),
    ("foxglove", "0", "serve the graph live to Foxglove on ws://localhost:PORT (0: off; it runs the recorder)"),
)
GLIDER_ARGUMENTS = (
    ("scenario", "", "scenario YAML or shipped name, as given, else relative to the package share dir "
                     "(default: the shipped default)"),
    ("flow", "", "flow override: shipped name, file or inline YAML"),
    ("namespace", "/glider", "the vehicle's namespace"),
    ("rviz", "false", "also start RViz with config/glider.rviz (where rviz2 is installed)"),
    *COMMON_ARGUMENTS,
)
FLEET_ARGUMENTS = (
    ("scenario", "fleet", "fleet YAML (a scenario with vehicles:) or shipped name (default: the shipped fleet)"),
    *COMMON_ARGUMENTS,
)


def flag(text: str) -> bool:
    """A launch argument's truth value: true, 1 or yes (any case)."""
    return text.strip().lower() in ("true", "1", "yes")


def _vehicle_nodes(scn: Scenario, namespace: str, parameters: Mapping[str, dict],
                   free_running: bool) -> list[tuple[str, str, dict]]:
    """The controller (closed-loop scenarios) and the estimator of one vehicle, on sim time; free-running,
    each reports what it has handled (the simulator waits for them)."""
    extra = {**SIM_TIME, "report_handled": True} if free_running else SIM_TIME
    nodes = [("controller", namespace, {**parameters["controller"], **extra})] \
        if scn.actuator_mode == "controller" else []
    return nodes + [("estimator", namespace, {**parameters["estimator"], **extra})]


def _simulator(parameters: Mapping[str, object], args: Mapping[str, str], followers: list[str]) -> dict:
    """A simulator's parameters: pace and clock from the arguments; free-running, the followers it waits for."""
    rtf = as_float("real_time_factor:=", args["real_time_factor"].strip())
    return {**parameters, "real_time_factor": rtf, "publish_clock": flag(args["publish_clock"]),
            **({"wait_for": followers} if rtf == 0.0 else {})}


def _followers(scn: Scenario) -> list[str]:
    return (["controller"] if scn.actuator_mode == "controller" else []) + ["estimator"]


def glider_plan(args: Mapping[str, str]) -> list[tuple[str, str, dict]]:
    """Simulator, controller, estimator (and recorder) of one vehicle under ``namespace``."""
    scn = load_scenario(args["scenario"] or default_scenario_path(), "scenario:=")
    parameters = node_parameters(scn, flow=args["flow"])
    namespace = args["namespace"]
    simulator = _simulator(parameters["simulator"], args, _followers(scn))
    plan = [("simulator", namespace, simulator)]
    plan += _vehicle_nodes(scn, namespace, parameters, "wait_for" in simulator)
    plan += _recorder(args, namespace)
    if flag(args.get("rviz", "false")):
        if shutil.which("rviz2") is None:
            raise ConfigError("rviz:=", "RViz (rviz2) is not installed here: foxglove:=PORT gives a live view")
        plan.append(("rviz2", namespace, {"config": str(share_dir() / "config" / "glider.rviz")}))
    return plan


def _recorder(args: Mapping[str, str], namespace: str) -> list[tuple[str, str, dict]]:
    """The recorder, with record:=true or a foxglove:= port (its live view)."""
    text = args.get("foxglove", "0").strip()
    if not text.isdigit() or int(text) > 65535:
        raise ConfigError("foxglove:=", "must be a TCP port in [1, 65535], or 0 (off)", text)
    port = int(text)
    if not (flag(args["record"]) or port):
        return []
    return [("recorder", namespace, {"output": args["bag"], **SIM_TIME, **({"foxglove_port": port} if port else {})})]


def fleet_plan(args: Mapping[str, str]) -> list[tuple[str, str, dict]]:
    """One fleet_simulator for every vehicle, a controller and an estimator per vehicle under its
    namespace (and a recorder of every topic)."""
    fleet = load_fleet(args["scenario"] or "fleet", "scenario:=")
    if fleet.path is None:
        raise ConfigError("scenario:=", "a fleet file is required")
    simulator = _simulator({"scenario": str(fleet.path)}, args, _followers(fleet.vehicles[0].scenario))
    plan = [("fleet_simulator", "/", simulator)]
    for vehicle in fleet.vehicles:
        plan += _vehicle_nodes(vehicle.scenario, vehicle.namespace,
                               node_parameters(vehicle.scenario, frame_prefix=fleet.frame_prefix(vehicle)),
                               "wait_for" in simulator)
    return plan + _recorder(args, "/")


def shutdown_reason(node: str, returncode: int | None) -> str:
    """Why a launch ends when one of its nodes exits (``launch_description``):
    the node and its exit code, or the signal that ended it (a negative return code)."""
    if returncode is None:
        how = "exited"
    elif returncode < 0:
        try:
            how = f"was killed by {signal.Signals(-returncode).name}"
        except ValueError:
            how = f"was killed by signal {-returncode}"
    elif returncode == 0:
        how = "exited (code 0)"
    else:
        how = f"failed (exit code {returncode}; its log above says why)"
    return f"{node} {how}: shutting the launch down"


# how a node ends when the launch shuts it down: cleanly, or by launch's SIGINT or SIGTERM
STOPPED = (0, -signal.SIGINT, -signal.SIGTERM)


class NodeFailed(RuntimeError):
    """A node of the launch failed: its message is the shutdown reason (node, exit code)."""


def _node_actions(executable: str, namespace: str, parameters: dict) -> list:
    """The Node action and its exit handler."""
    from launch.actions import LogInfo, OpaqueFunction, RegisterEventHandler, Shutdown
    from launch.event_handlers import OnProcessExit
    from launch_ros.actions import Node

    if executable == "rviz2":                # another package's executable: its config file as an argument
        node = Node(package="rviz2", executable="rviz2", namespace=namespace, output="screen",
                    arguments=["-d", parameters["config"]])
    else:
        node = Node(package="glider_sim", executable=executable, namespace=namespace, output="screen",
                    parameters=[parameters])
    name = f"{namespace.rstrip('/')}/{executable}"

    def fail(context, reason):
        raise NodeFailed(reason)

    def on_exit(event, context):
        if context.is_shutdown and event.returncode in STOPPED:   # stopped by the launch's own shutdown
            return []
        reason = shutdown_reason(name, event.returncode)
        actions = [LogInfo(msg=reason), Shutdown(reason=reason)]
        if event.returncode != 0:
            actions.append(OpaqueFunction(function=fail, args=[reason]))
        return actions

    return [node, RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit))]


def launch_description(arguments: Sequence[tuple[str, str, str]],
                       plan: Callable[[Mapping[str, str]], list[tuple[str, str, dict]]]):
    """The LaunchDescription of ``arguments`` (name, default, description) and the nodes ``plan`` gives."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.substitutions import LaunchConfiguration

    def nodes(context):
        values = {name: LaunchConfiguration(name).perform(context) for name, _, _ in arguments}
        return [action for entry in plan(values) for action in _node_actions(*entry)]

    return LaunchDescription([*(DeclareLaunchArgument(name, default_value=default, description=description)
                                for name, default, description in arguments),
                              OpaqueFunction(function=nodes)])
