"""RViz markers on ``markers`` (visualization_msgs/MarkerArray; docs/ros.md, "Markers"), in the world frame:

- the simulator (glider_sim.ros.robot.VehicleOutputs, every EVERY s): the true current at the vehicle (ns ``current_truth``, blue) and, where a
  bathymetry is set, the sea floor under its track (ns ``sea_floor``, a brown line at the floor's depth under
  each pose of ``ground_truth/path``);
- the controller: its waypoints (ns ``waypoints``: spheres, the one steered to red, and the route as a line),
  the current it steers by (ns ``current_in_use``, green) and the estimator's (ns ``current_estimate``,
  orange), at its own position.

A current's arrow is ARROW_SECONDS of drift long (0.1 m/s: 100 m), so that it shows at a track's scale.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from glider_sim.frames import FrameConvention, frame_ids, world_vector_to_ros
from glider_sim.ros.convert import stamp
from glider_sim.ros.spin import PUBLISHED

ARROW_SECONDS = 1000.0   # s of drift an arrow's length is
EVERY = 1.0              # s of sim time between two marker arrays of the simulator
COLOURS = {"current_truth": (0.1, 0.3, 1.0), "current_in_use": (0.1, 0.8, 0.2), "current_estimate": (1.0, 0.6, 0.0),
           "waypoints": (1.0, 1.0, 1.0), "target": (1.0, 0.1, 0.1), "sea_floor": (0.55, 0.35, 0.15)}


def _point(xyz) -> Point:
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


class Markers:
    """A node's ``markers`` publisher, each (ns, id) Marker built once and filled again for each array
    (building a Marker costs more than publishing it)."""

    def __init__(self, node):
        self._pub = node.create_publisher(MarkerArray, "markers", PUBLISHED)
        self._built: dict[tuple[str, int], Marker] = {}
        self._array = MarkerArray()

    def marker(self, t: float, frame: str, ns: str, kind: int, scale: tuple, colour: str, id: int = 0) -> Marker:
        """The (``ns``, ``id``) marker stamped ``t`` in ``frame``: a ``kind`` of ``scale`` (m) in ``colour``
        (a key of COLOURS)."""
        m = self._built.get((ns, id))
        if m is None:
            m = self._built[(ns, id)] = Marker(ns=ns, id=id, type=kind, action=Marker.ADD)
            m.pose.orientation.w = 1.0
            m.scale.x, m.scale.y, m.scale.z = map(float, scale)
            m.color = ColorRGBA(r=COLOURS[colour][0], g=COLOURS[colour][1], b=COLOURS[colour][2], a=0.9)
        m.header.stamp, m.header.frame_id = stamp(t), frame
        return m

    def publish(self, markers: list[Marker]) -> None:
        self._array.markers = markers
        self._pub.publish(self._array)


def current_arrow(out: Markers, t: float, ns: str, at_ned, current_ned, convention: FrameConvention) -> Marker:
    """An arrow of the current ``current_ned`` (m/s) from ``at_ned`` (m), ARROW_SECONDS of drift long."""
    start = world_vector_to_ros(np.asarray(at_ned, dtype=float), convention)
    end = start + ARROW_SECONDS * world_vector_to_ros(np.asarray(current_ned, dtype=float), convention)
    m = out.marker(t, frame_ids(convention)[0], ns, Marker.ARROW, (5.0, 12.0, 15.0), ns)
    m.points = [_point(start), _point(end)]
    return m


def waypoint_markers(out: Markers, t: float, waypoints_ne: np.ndarray, target: int,
                     convention: FrameConvention) -> list[Marker]:
    """The route's waypoints (north, east m) at the surface, the one steered to (index ``target``) red, and the
    route as a line."""
    frame = frame_ids(convention)[0]
    points = [_point(world_vector_to_ros(np.array([n, e, 0.0]), convention)) for n, e in waypoints_ne]
    spheres = out.marker(t, frame, "waypoints", Marker.SPHERE_LIST, (20.0, 20.0, 20.0), "waypoints")
    spheres.points = points
    white, red = (ColorRGBA(r=c[0], g=c[1], b=c[2], a=0.9) for c in (COLOURS["waypoints"], COLOURS["target"]))
    spheres.colors = [red if k == target else white for k in range(len(points))]
    line = out.marker(t, frame, "waypoints", Marker.LINE_STRIP, (3.0, 0.0, 0.0), "waypoints", id=1)
    line.points = points
    return [spheres, line]


def own_markers(out: Markers, t: float, position_ned, route, in_use_ne, estimate_ned,
                convention: FrameConvention) -> None:
    """The controller's markers (module docstring), published: the route (glider_control.navigation.Route, or
    None), the current it steers by (north, east m/s) and the estimator's (NED m/s, or None) at its own
    position."""
    array = [] if route is None else waypoint_markers(out, t, route.waypoints, route.index, convention)
    array.append(current_arrow(out, t, "current_in_use", position_ned, (in_use_ne[0], in_use_ne[1], 0.0), convention))
    if estimate_ned is not None:
        array.append(current_arrow(out, t, "current_estimate", position_ned, estimate_ned, convention))
    out.publish(array)


def floor_line(out: Markers, t: float, under_ned: np.ndarray, floor, convention: FrameConvention) -> Marker:
    """The sea floor ``floor`` (a Bathymetry) under the points (north, east m) of ``under_ned``, as a line."""
    points = np.column_stack([under_ned, floor.depth_at(under_ned[:, 0], under_ned[:, 1])])
    line = out.marker(t, frame_ids(convention)[0], "sea_floor", Marker.LINE_STRIP, (2.0, 0.0, 0.0), "sea_floor")
    line.points = [_point(world_vector_to_ros(p, convention)) for p in points]
    return line
