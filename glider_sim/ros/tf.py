"""TF (REP-105) from the nodes, wherever ``tf2_msgs`` imports (every ROS 2 install has it; the pip route does
not: a colcon build of geometry2's tf2_msgs adds it). Frames (docs/ros.md, "TF"):

    map -> odom -> base_link        the controller: odom -> base_link its own dead reckoning (continuous),
                                     map -> odom the correction its GPS fixes make
    map -> base_link_truth          the simulator: the true pose

each prefixed by the node's ``frame_prefix`` (a fleet's vehicle: its namespace), ``map`` shared. Without
tf2_msgs a node says so in one line at start-up and publishes no TF.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import TransformStamped
from nav_msgs.msg import Odometry
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from glider_sim.frames import FrameConvention, frame_ids, quat_to_ros, world_vector_to_ros
from glider_sim.ros.convert import stamp

def tf_message():
    """tf2_msgs' TFMessage, None where it does not import (the pip route without a tf2_msgs build)."""
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)      # tf2's for /tf
# /tf_static's and robot_description's, as robot_state_publisher offers them: a later subscriber gets the last
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def transform(t: float | None, parent: str, child: str, translation, rotation_xyzw,
              msg: TransformStamped | None = None) -> TransformStamped:
    """``parent`` -> ``child`` at sim time ``t`` (None: the caller stamps it): translation (m, parent axes),
    rotation (x, y, z, w) normalised; ``msg`` a transform to fill again (a message built per step costs as
    much as its publishing)."""
    msg = TransformStamped() if msg is None else msg
    if t is not None:
        msg.header.stamp = stamp(t)
    msg.header.frame_id, msg.child_frame_id = parent, child
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = map(float, translation)
    x, y, z, w = map(float, rotation_xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = x / n, y / n, z / n, w / n
    return msg


def truth(odom: Odometry, frame, msg: TransformStamped | None = None) -> TransformStamped:
    """map -> base_link_truth: the pose of a ground_truth/odom message (its stamp; its frames, taken when
    ``msg`` is None: a node's frames are fixed at start; its quaternion as it is: the integrator keeps it
    normalised), ``frame`` naming a vehicle's frame (``Broadcaster.frame``); ``msg`` the one of the last call,
    to fill again."""
    if msg is None:
        msg = TransformStamped()
        msg.header.frame_id, msg.child_frame_id = odom.header.frame_id, frame(odom.child_frame_id + "_truth")
    msg.header.stamp = odom.header.stamp
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    t, r = msg.transform.translation, msg.transform.rotation
    t.x, t.y, t.z = p.x, p.y, p.z
    r.x, r.y, r.z, r.w = o.x, o.y, o.z, o.w
    return msg


def dead_reckoning(t: float, position: np.ndarray, odom: np.ndarray, q: np.ndarray, convention: FrameConvention,
                   frame, msgs: list[TransformStamped] | None = None) -> list[TransformStamped]:
    """map -> odom (the fixes' correction: ``position`` minus ``odom``, horizontal) and odom -> base_link (the
    continuous dead reckoning ``odom`` (north, east m) at the measured depth ``position[2]``, attitude ``q``:
    NED <- FRD) in the published convention; ``frame`` names a vehicle's frame (``Broadcaster.frame``);
    ``msgs`` the two of the last call, to fill again."""
    world, body = frame_ids(convention)
    odom_frame = frame("odom" if world == "map" else "odom_ned")
    correction = world_vector_to_ros(np.array([position[0] - odom[0], position[1] - odom[1], 0.0]), convention)
    w, x, y, z = quat_to_ros(q, convention)                 # scalar first
    at = world_vector_to_ros(np.array([odom[0], odom[1], position[2]]), convention)
    msgs = msgs or [None, None]
    return [transform(t, world, odom_frame, correction, (0.0, 0.0, 0.0, 1.0), msgs[0]),
            transform(t, odom_frame, frame(body), at, (x, y, z, w), msgs[1])]


class Broadcaster:
    """/tf from ``node`` (None without tf2_msgs: said once, in one line)."""

    def __init__(self, node, prefix: str = ""):
        self.prefix = prefix
        self._message = tf_message()
        self._out = None if self._message is None else self._message()      # filled again for each send
        self._pub = None if self._message is None else node.create_publisher(self._message, "/tf", TF_QOS)
        self._static = None if self._message is None else node.create_publisher(self._message, "/tf_static",
                                                                                LATCHED)
        if self._pub is None:
            node.get_logger().info("TF off: tf2_msgs does not import (not on PyPI: docs/ros.md, \"TF\")")

    def frame(self, name: str) -> str:
        """A frame of this node's vehicle (``map`` is everyone's)."""
        return name if name.startswith("map") else self.prefix + name

    def send(self, transforms: list[TransformStamped]) -> None:
        if self._pub is not None:
            self._out.transforms = transforms
            self._pub.publish(self._out)

    def send_static(self, transforms: list[TransformStamped]) -> None:
        """The fixed frames, once: transient-local, so a later subscriber gets them (as tf2 expects)."""
        if self._static is not None:
            self._static.publish(self._message(transforms=transforms))
