"""The glider as a robot (docs/ros.md, "Robot description"): a URDF generated from the vehicle file, its
fixed joints (the sensor frames, the wings; the rudder of a vehicle without one) on /tf_static, its moving
joints (the moving mass; the rudder, where it has one) on /tf, as robot_state_publisher would give them,
and the simulator's outputs derived from what it publishes (``VehicleOutputs``: TF, the true track, the
markers).

Geometry (m, the body frame's axes, origin at the centre of buoyancy): the hull a cylinder of the vehicle's
``hull_diameter`` D and HULL_LENGTH_D diameters long; wings of WING_SPAN at the CB; the rudder at the tail;
the moving mass at ``[r_px, -R_p sin mu, R_p cos mu]`` (FRD, M1): a prismatic joint ``moving_mass_position``
along the hull axis, then a revolute ``moving_mass_roll`` about it; sensor frames ``imu_link`` at the CB,
``pressure_link`` at the nose, ``gps_link`` atop the tail, ``altimeter_link`` under the nose.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping

import numpy as np
from std_msgs.msg import String

from glider_sim.bathymetry import NO_FLOOR

from glider_sim.frames import FrameConvention, body_vector_to_ros, frame_ids, world_vector_from_ros
from glider_sim.params import GliderParams
from glider_sim.ros import markers
from glider_sim.ros.convert import seconds
from glider_sim.ros.tf import LATCHED, Broadcaster, transform, truth
from glider_sim.ros.track import Track

HULL_LENGTH_D = 7.0      # hull diameters of hull length (a Slocum: 1.5 m by 0.22 m)
WING_SPAN = 1.0          # m
STAMP_TOLERANCE = 1e-6   # s: stamps are whole nanoseconds of a sum of steps


def sensor_frames(params: GliderParams) -> dict[str, np.ndarray]:
    """Each sensor frame's position (m, FRD of the CB)."""
    D = params.vehicle.hull_diameter
    L = HULL_LENGTH_D * D
    return {"imu_link": np.zeros(3), "pressure_link": np.array([L / 2, 0.0, 0.0]),
            "gps_link": np.array([-0.4 * L, 0.0, -1.5 * D]), "altimeter_link": np.array([0.4 * L, 0.0, D / 2])}


def _xyz(v_frd, convention: FrameConvention) -> str:
    return " ".join(f"{c:.6g}" for c in body_vector_to_ros(np.asarray(v_frd, dtype=float), convention))


def urdf(params: GliderParams, convention: FrameConvention = "enu", prefix: str = "") -> str:
    """The URDF of the vehicle (module docstring); frames named as the nodes publish them."""
    body = prefix + frame_ids(convention)[1]
    v, a = params.vehicle, params.actuators
    D = v.hull_diameter
    L = HULL_LENGTH_D * D
    x_axis, z_axis = _xyz([1.0, 0.0, 0.0], convention), _xyz([0.0, 0.0, 1.0], convention)
    along = f'rpy="0 {math.pi / 2:.6f} 0"'
    parts = [f'<robot name="{prefix}glider">',
             '  <material name="hull"><color rgba="1.0 0.85 0.1 1"/></material>',
             '  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>',
             f'  <link name="{body}"><visual><origin xyz="0 0 0" {along}/><geometry><cylinder radius="{D / 2:.6g}" '
             f'length="{L:.6g}"/></geometry><material name="hull"/></visual>'
             f'<inertial><mass value="{v.mbar:.6g}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
             '</inertial></link>',
             f'  <link name="{prefix}wings"><visual><geometry><box size="{0.15 * L:.6g} {WING_SPAN:.6g} 0.01"/>'
             '</geometry><material name="dark"/></visual></link>',
             f'  <joint name="{prefix}wings" type="fixed"><parent link="{body}"/><child link="{prefix}wings"/></joint>',
             f'  <link name="{prefix}rudder"><visual><origin xyz="{_xyz([-0.05, 0.0, -0.6 * D], convention)}"/>'
             f'<geometry><box size="0.1 0.01 {0.6 * D:.6g}"/></geometry><material name="dark"/></visual></link>',
             f'  <joint name="rudder_angle" type="{"revolute" if params.actuators.rudder_max > 0 else "fixed"}">'
             f'<parent link="{body}"/><child link="{prefix}rudder"/><origin xyz="{_xyz([-L / 2, 0.0, 0.0], convention)}"/>'
             f'<axis xyz="{z_axis}"/><limit lower="{-a.rudder_max:.6g}" upper="{a.rudder_max:.6g}" effort="0" '
             'velocity="0"/></joint>',
             f'  <link name="{prefix}moving_mass_carriage"/>',
             f'  <joint name="moving_mass_position" type="prismatic"><parent link="{body}"/>'
             f'<child link="{prefix}moving_mass_carriage"/><axis xyz="{x_axis}"/>'
             f'<limit lower="{a.r_px_min:.6g}" upper="{a.r_px_max:.6g}" effort="0" velocity="{a.r_px_rate_max:.6g}"/></joint>',
             f'  <link name="{prefix}moving_mass"><visual><origin xyz="{_xyz([0.0, 0.0, v.R_p], convention)}" {along}/>'
             f'<geometry><cylinder radius="{0.3 * D:.6g}" length="{0.2 * L:.6g}"/></geometry><material name="dark"/>'
             f'</visual><inertial><mass value="{v.m_p:.6g}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
             '</inertial></link>',
             f'  <joint name="moving_mass_roll" type="revolute"><parent link="{prefix}moving_mass_carriage"/>'
             f'<child link="{prefix}moving_mass"/><axis xyz="{x_axis}"/>'
             f'<limit lower="{a.mu_min:.6g}" upper="{a.mu_max:.6g}" effort="0" velocity="{a.mu_rate_max:.6g}"/></joint>']
    for name, r in sensor_frames(params).items():
        parts += [f'  <link name="{prefix}{name}"/>',
                  f'  <joint name="{prefix}{name}" type="fixed"><parent link="{body}"/><child link="{prefix}{name}"/>'
                  f'<origin xyz="{_xyz(r, convention)}"/></joint>']
    return "\n".join(parts + ["</robot>", ""])


def _rotate(q, axis: tuple, angle: float) -> None:
    """Set quaternion message ``q`` to a rotation by ``angle`` (rad) about the unit ``axis``."""
    s = math.sin(angle / 2)
    q.x, q.y, q.z, q.w = s * axis[0], s * axis[1], s * axis[2], math.cos(angle / 2)


def fixed_joints(description: str) -> list[tuple[str, str, np.ndarray]]:
    """(parent, child, origin xyz m) of each fixed joint of a URDF of ``urdf`` (whose joints carry no rotation):
    what robot_state_publisher sends on /tf_static."""
    out = []
    for joint in ET.fromstring(description).iter("joint"):
        if joint.get("type") == "fixed":
            origin = joint.find("origin")
            out.append((joint.find("parent").get("link"), joint.find("child").get("link"),
                        np.zeros(3) if origin is None else np.array(origin.get("xyz").split(), float)))
    return out


class JointTransforms:
    """The moving joints' transforms (URDF ``moving_mass_position``, ``moving_mass_roll`` and, on a vehicle
    with a rudder, ``rudder_angle``) of actuator_states positions [r_px m, mu rad, ballast kg, rudder rad]:
    built once, filled again for each state (building them per step cost as much as publishing them)."""

    def __init__(self, params: GliderParams, convention: FrameConvention, frame):
        """``frame`` names a vehicle's frame (``Broadcaster.frame``)."""
        body = frame(frame_ids(convention)[1])
        self._x, self._z = (tuple(float(c) for c in body_vector_to_ros(np.eye(3)[i], convention)) for i in (0, 2))
        tail = -HULL_LENGTH_D * params.vehicle.hull_diameter / 2 * np.array(self._x)
        identity = (0.0, 0.0, 0.0, 1.0)
        self.msgs = [transform(0.0, body, frame("moving_mass_carriage"), (0.0, 0.0, 0.0), identity),
                     transform(0.0, frame("moving_mass_carriage"), frame("moving_mass"), (0.0, 0.0, 0.0), identity)]
        if params.actuators.rudder_max > 0:              # else a fixed joint (fixed_joints)
            self.msgs.append(transform(0.0, body, frame("rudder"), tail, identity))
        self._carriage = self.msgs[0].transform.translation
        self._mass = self.msgs[1].transform.rotation
        self._rudder = self.msgs[2].transform.rotation if len(self.msgs) == 3 else None

    def fill(self, stamp, positions) -> list:
        """The moving joints' transforms at ``stamp`` (builtin_interfaces/Time) for ``positions``."""
        r_px, mu, _, delta = positions
        c, x = self._carriage, self._x
        c.x, c.y, c.z = r_px * x[0], r_px * x[1], r_px * x[2]
        _rotate(self._mass, x, mu)
        if self._rudder is not None:
            _rotate(self._rudder, self._z, delta)
        for tr in self.msgs:
            tr.header.stamp = stamp
        return self.msgs


class VehicleOutputs:
    """What the simulator publishes besides its sensor topics: robot_description and the fixed frames on
    /tf_static (once, transient-local), then from the messages of each step (``sent``): the true pose
    (ground_truth/path; /tf at most every ``tf_period`` s, with the moving joints of the last actuator_states:
    one TF message) and the markers (the true current, the floor under the track)."""

    def __init__(self, node, params: GliderParams, convention: FrameConvention, prefix: str, floor, tf_period: float):
        """``tf_period``: s at least between two /tf messages (the node's ``tf_rate``)."""
        self._tf, self._convention = Broadcaster(node, prefix), convention
        self.tf_period, self._tf_at, self._joints_at = tf_period, -math.inf, -math.inf
        self._path = Track(node, "ground_truth/path")
        self._markers = markers.Markers(node)
        self._floor, self._marked = floor, -math.inf
        self._under = None                   # the floor line under the track, and the track it was drawn under
        self._drawn_under = None             # (its pose count, its last pose's stamp)
        self._joints = JointTransforms(params, convention, self._tf.frame)
        self._truth = None                   # the true pose's transform, filled again for the next
        self._description = node.create_publisher(String, "robot_description", LATCHED)
        description = urdf(params, convention, prefix)
        self._description.publish(String(data=description))
        self._tf.send_static([transform(0.0, parent, child, xyz, (0.0, 0.0, 0.0, 1.0))
                              for parent, child, xyz in fixed_joints(description)])

    def sent(self, last: Mapping[str, object], due: Mapping[str, bool]) -> None:
        """After a step: ``last`` each simulator topic's last message (relative names), ``due`` which went out
        in this step (glider_sim.stepper)."""
        if not due["ground_truth"]:
            return
        odom = last["ground_truth/odom"]
        t = seconds(odom.header.stamp)
        self._path.offer(odom)
        if t - self._tf_at >= self.tf_period - STAMP_TOLERANCE:
            self._tf_at, self._truth = t, truth(odom, self._tf.frame, self._truth)
            joints = last.get("actuator_states")
            fresh = joints is not None and seconds(joints.header.stamp) > self._joints_at   # tf2 refuses a repeat
            if fresh:
                self._joints_at = seconds(joints.header.stamp)
            self._tf.send([self._truth, *(self._joints.fill(joints.header.stamp, joints.position) if fresh else ())])
        if t - self._marked >= markers.EVERY - STAMP_TOLERANCE:
            self._marked = t
            self._mark(t, odom.pose.pose.position, last["ground_truth/current"])

    def _mark(self, t: float, at, current) -> None:
        """The markers (glider_sim.ros.markers): the true current at the vehicle (``at``: its position,
        published convention), the floor under the true track (drawn again when the track has a new pose)."""
        v = current.twist.linear
        out = [markers.current_arrow(self._markers, t, "current_truth", world_vector_from_ros(np.array([at.x, at.y, at.z]),
                                     self._convention), world_vector_from_ros(np.array([v.x, v.y, v.z]),
                                     self._convention), self._convention)]
        poses = self._path.poses
        if self._floor is not NO_FLOOR and poses:
            track = (len(poses), seconds(poses[-1].header.stamp))
            if track != self._drawn_under:
                under = np.array([world_vector_from_ros(np.array([q.pose.position.x, q.pose.position.y, 0.0]),
                                                        self._convention)[:2] for q in poses])
                self._under, self._drawn_under = markers.floor_line(self._markers, t, under, self._floor,
                                                                    self._convention), track
            self._under.header.stamp = current.header.stamp
            out.append(self._under)
        self._markers.publish(out)
