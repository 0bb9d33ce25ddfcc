"""What the launch files start, as plain data (unit-testable without ``launch`` or ``launch_ros``).

A plan is a list of ``(executable, namespace, parameters)``, one per node, from the launch arguments
(strings, as ``LaunchConfiguration.perform`` gives them). ``launch/glider.launch.py`` runs
``glider_plan`` (one vehicle), ``launch/fleet.launch.py`` ``fleet_plan`` (one ``fleet_simulator``
process for every vehicle, a controller and an estimator per vehicle); ``glider_sim.apps.launching``
turns a plan into launch actions that shut the launch down when any node exits.
"""
from __future__ import annotations

from typing import Mapping

from glider_sim.checks import as_float
from glider_sim.errors import ConfigError
from glider_sim.fleet import load_fleet
from glider_sim.ros.parameters import node_parameters
from glider_sim.scenario import Scenario, default_scenario_path, load_scenario

SIM_TIME = {"use_sim_time": True}
# (name, default, description) of the launch arguments
COMMON_ARGUMENTS = (
    ("real_time_factor", "1.0", "simulated s per wall s; 0 = as fast as possible"),
    ("publish_clock", "true", "publish /clock (false: follow the /clock already on the graph)"),
    ("record", "false", "also run the recorder"),
    ("bag", "glider_bag", "bag folder for record:=true"),
)
GLIDER_ARGUMENTS = (
    ("scenario", "", "scenario YAML or shipped name, as given, else relative to the package share dir "
                     "(default: the shipped default)"),
    ("flow", "", "flow override: shipped name, file or inline YAML"),
    ("namespace", "/glider", "the vehicle's namespace"),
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
    if flag(args["record"]):
        plan.append(("recorder", namespace, {"output": args["bag"], **SIM_TIME}))
    return plan


def fleet_plan(args: Mapping[str, str]) -> list[tuple[str, str, dict]]:
    """One fleet_simulator for every vehicle, a controller and an estimator per vehicle under its
    namespace (and a recorder of every topic)."""
    fleet = load_fleet(args["scenario"] or "fleet", "scenario:=")
    if fleet.path is None:
        raise ConfigError("scenario:=", "a fleet file is required")
    simulator = _simulator({"scenario": str(fleet.path)}, args, _followers(fleet.vehicles[0].scenario))
    plan = [("fleet_simulator", "/", simulator)]
    for vehicle in fleet.vehicles:
        plan += _vehicle_nodes(vehicle.scenario, vehicle.namespace, node_parameters(vehicle.scenario),
                               "wait_for" in simulator)
    if flag(args["record"]):
        plan.append(("recorder", "/", {"output": args["bag"], **SIM_TIME}))
    return plan
