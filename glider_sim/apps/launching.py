"""Launch actions from a plan (glider_sim.ros.launch_plan): each node, and a handler that shuts the
launch down when it exits, naming it and its exit code (``OnProcessExit`` -> ``Shutdown``).

``launch`` and ``launch_ros`` are imported when a launch file runs, not when this module is
imported: neither is on PyPI, and the tests run the launch files against stand-ins.
"""
from __future__ import annotations

from typing import Callable, Mapping, Sequence

from glider_sim.ros.parameters import shutdown_reason


def _node_actions(executable: str, namespace: str, parameters: dict) -> list:
    """The Node action and its exit handler."""
    from launch.actions import RegisterEventHandler, Shutdown
    from launch.event_handlers import OnProcessExit
    from launch_ros.actions import Node

    node = Node(package="glider_sim", executable=executable, namespace=namespace, output="screen",
                parameters=[parameters])
    name = f"{namespace.rstrip('/')}/{executable}"

    def on_exit(event, context):
        return [Shutdown(reason=shutdown_reason(name, event.returncode))]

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
