"""Simulator, controller and estimator under one namespace, on sim time (docs/ros.md).

    ros2 launch glider_sim glider.launch.py [scenario:=FILE] [flow:=shear] [real_time_factor:=1.0]
                                            [namespace:=/glider] [record:=false] [bag:=DIR]

The scenario file (default ``config/scenarios/default.yaml``) names the vehicle
file, the flow, the initial state, the mission and the seed; the simulator reads
it itself, the controller and estimator get its nominal vehicle and their
settings as parameters (``glider_sim.ros.parameters.node_parameters``, as ``bringup``
does). ``flow:=`` replaces the scenario's flow: a shipped name from
``config/flows/`` (``shear``, ``vortex``, ...), a flow YAML file or an inline
mapping. The controller starts when the scenario's actuators mode is
``controller`` (as in ``bringup``). The simulator publishes ``/clock``; the other nodes run with
``use_sim_time``. ``record:=true`` adds the ``recorder`` (MCAP bag to ``bag:=``).
Unlike ``bringup``, the nodes run in separate processes, paced by the wall
clock, and the run does not stop at the scenario's end.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def _nodes(context):
    from glider_sim.ros.parameters import node_parameters
    from glider_sim.scenario import default_scenario_path, load_scenario

    def arg(name):
        return LaunchConfiguration(name).perform(context)

    scn = load_scenario(arg("scenario") or default_scenario_path())
    parameters = node_parameters(scn, flow=arg("flow"))
    namespace = arg("namespace")
    sim_time = {"use_sim_time": True}
    nodes = [Node(package="glider_sim", executable="simulator", namespace=namespace, output="screen",
                  parameters=[{**parameters["simulator"], "real_time_factor": float(arg("real_time_factor"))}])]
    if scn.actuator_mode == "controller":
        nodes.append(Node(package="glider_sim", executable="controller", namespace=namespace, output="screen",
                          parameters=[{**parameters["controller"], **sim_time}]))
    nodes.append(Node(package="glider_sim", executable="estimator", namespace=namespace, output="screen",
                      parameters=[{**parameters["estimator"], **sim_time}]))
    if arg("record").lower() in ("true", "1", "yes"):
        nodes.append(Node(package="glider_sim", executable="recorder", namespace=namespace, output="screen",
                          parameters=[{"output": arg("bag"), **sim_time}]))
    return nodes


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value="", description="scenario YAML (default: the shipped default)"),
        DeclareLaunchArgument("flow", default_value="", description="flow override: shipped name, file or inline YAML"),
        DeclareLaunchArgument("real_time_factor", default_value="1.0", description="0 = as fast as possible"),
        DeclareLaunchArgument("namespace", default_value="/glider"),
        DeclareLaunchArgument("record", default_value="false", description="also run the recorder"),
        DeclareLaunchArgument("bag", default_value="glider_bag", description="bag folder for record:=true"),
        OpaqueFunction(function=_nodes),
    ])
