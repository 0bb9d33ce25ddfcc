"""Simulator, controller and estimator under one namespace, on sim time (docs/ros.md).

    ros2 launch glider_sim glider.launch.py [scenario:=FILE] [flow:=shear] [real_time_factor:=1.0]
                                            [namespace:=/glider] [publish_clock:=true]
                                            [record:=false] [bag:=DIR]

The scenario file (default ``config/scenarios/default.yaml``) names the vehicle
file, the flow, the initial state, the mission and the seed; the simulator reads
it itself, the controller and estimator get its nominal vehicle and their
settings as parameters (``glider_sim.ros.parameters.node_parameters``, as ``bringup``
does). ``flow:=`` replaces the scenario's flow: a shipped name from
``config/flows/`` (``shear``, ``vortex``, ...), a flow YAML file or an inline
mapping. The controller starts when the scenario's actuators mode is
``controller`` (as in ``bringup``). The simulator publishes ``/clock``; the other nodes run with
``use_sim_time``; ``publish_clock:=false`` (a second vehicle in a graph that already
has a clock, docs/ros.md) leaves ``/clock`` to the first one, which the nodes then
follow. ``record:=true`` adds the ``recorder`` (MCAP bag to ``bag:=``).
Unlike ``bringup``, the nodes run in separate processes, paced by the wall
clock, and the run does not stop at the scenario's end. If any node exits
(a bad ``flow:=``, a crash, Ctrl-C in its terminal), the whole launch shuts
down with that node's reason (``OnProcessExit`` -> ``Shutdown``;
``glider_sim.ros.parameters.shutdown_reason``).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, RegisterEventHandler, Shutdown
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _shutdown_on_exit(node, name):
    """Shut the launch down when ``node`` exits, naming it and its exit code."""
    from glider_sim.ros.parameters import shutdown_reason

    def on_exit(event, context):
        return [Shutdown(reason=shutdown_reason(name, event.returncode))]

    return RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit))


def _flag(text):
    return text.strip().lower() in ("true", "1", "yes")


def _nodes(context):
    from glider_sim.ros.parameters import node_parameters
    from glider_sim.scenario import default_scenario_path, load_scenario

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    # as given, else relative to the share dir; a bare name is config/scenarios/<name>.yaml
    scn = load_scenario(arg("scenario") or default_scenario_path(), "scenario:=")
    parameters = node_parameters(scn, flow=arg("flow"))
    namespace = arg("namespace")
    sim_time = {"use_sim_time": True}
    executables = [("simulator", {**parameters["simulator"], "real_time_factor": float(arg("real_time_factor")),
                                  "publish_clock": _flag(arg("publish_clock"))})]
    if scn.actuator_mode == "controller":
        executables.append(("controller", {**parameters["controller"], **sim_time}))
    executables.append(("estimator", {**parameters["estimator"], **sim_time}))
    if _flag(arg("record")):
        executables.append(("recorder", {"output": arg("bag"), **sim_time}))
    actions = []
    for executable, values in executables:
        node = Node(package="glider_sim", executable=executable, namespace=namespace, output="screen",
                    parameters=[values])
        actions += [node, _shutdown_on_exit(node, f"{namespace.rstrip('/')}/{executable}")]
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="",
                              description="scenario YAML or shipped name, as given, else relative to the "
                                          "package share dir (default: the shipped default)"),
        DeclareLaunchArgument("flow", default_value="", description="flow override: shipped name, file or inline YAML"),
        DeclareLaunchArgument("real_time_factor", default_value="1.0", description="0 = as fast as possible"),
        DeclareLaunchArgument("namespace", default_value="/glider"),
        DeclareLaunchArgument("publish_clock", default_value="true",
                              description="false: a second vehicle follows the /clock already on the graph"),
        DeclareLaunchArgument("record", default_value="false", description="also run the recorder"),
        DeclareLaunchArgument("bag", default_value="glider_bag", description="bag folder for record:=true"),
        OpaqueFunction(function=_nodes),
    ])
