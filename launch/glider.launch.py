"""Simulator, controller and estimator under one namespace, on sim time (docs/ros.md).

    ros2 launch glider_sim glider.launch.py [scenario:=FILE] [flow:=shear] [real_time_factor:=1.0]
                                            [namespace:=/glider] [publish_clock:=true]
                                            [record:=false] [bag:=DIR] [foxglove:=PORT] [rviz:=true]

The scenario file (default ``config/scenarios/default.yaml``) names the vehicle
file, the flow, the initial state, the mission and the seed; the simulator reads
it itself, the controller and estimator get its nominal vehicle and their
settings as parameters (``glider_sim.apps.scenarios.node_parameters``, as ``bringup``
does). ``flow:=`` replaces the scenario's flow: a shipped name from
``config/flows/`` (``shear``, ``vortex``, ...), a flow YAML file or an inline
mapping. The controller starts when the scenario's actuators mode is
``controller`` (as in ``bringup``). The simulator publishes ``/clock``; the other nodes run with
``use_sim_time``; ``publish_clock:=false`` (a second vehicle in a graph that already
has a clock, docs/ros.md) leaves ``/clock`` to the first one, which the nodes then
follow. ``record:=true`` adds the ``recorder`` (MCAP bag to ``bag:=``); ``foxglove:=PORT`` runs it with its
live view on that port; ``rviz:=true`` opens RViz with ``config/glider.rviz`` where rviz2 is installed.
Unlike ``bringup``, the nodes run in separate processes, paced by the wall
clock, and the run does not stop at the scenario's end. If any node exits
(a bad ``flow:=``, a crash, Ctrl-C in its terminal), the whole launch shuts
down with that node's reason (``OnProcessExit`` -> ``Shutdown``;
``glider_sim.apps.launching.shutdown_reason``). What it starts is
``glider_sim.apps.launching.glider_plan`` (tested without ``launch``); ``fleet.launch.py``
starts several vehicles on one clock.
"""
from glider_sim.apps.launching import GLIDER_ARGUMENTS, glider_plan, launch_description


def generate_launch_description():
    return launch_description(GLIDER_ARGUMENTS, glider_plan)
