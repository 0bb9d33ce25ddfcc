"""A vehicle's track as nav_msgs/Path, and what the simulator derives from its ground truth.

``Track``: ``ground_truth/path`` (the simulator) and ``navigation/path`` (the controller: its own position),
a pose every EVERY s of sim time, published as each is added; past MAX_POSES every other pose is dropped
and the spacing doubled, so the whole track stays, ever coarser, in a bounded message.
``TruthOutputs``: the simulator's /tf ``map -> base_link_truth`` (glider_sim.ros.tf) and its
``ground_truth/path``, both from each ``ground_truth/odom`` it sends.
"""
from __future__ import annotations

import copy
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path

from glider_sim.ros.spin import PUBLISHED
from glider_sim.ros.tf import Broadcaster, truth

EVERY = 10.0             # s of sim time between two poses of a track, at first
MAX_POSES = 1000         # poses of a track, at most


class Track:
    """A Path on ``topic`` of the poses of the Odometry messages offered (their frame and stamps)."""

    def __init__(self, node, topic: str):
        self._pub = node.create_publisher(Path, topic, PUBLISHED)
        self._msg = Path()
        self.every, self._last = EVERY, -math.inf

    def offer(self, odom: Odometry) -> None:
        t = odom.header.stamp.sec + 1e-9 * odom.header.stamp.nanosec
        if t - self._last < self.every:
            return
        self._last = t
        # copies: a node fills the same message again for its next one (glider_sim.ros.convert)
        self._msg.poses.append(PoseStamped(header=copy.deepcopy(odom.header), pose=copy.deepcopy(odom.pose.pose)))
        if len(self._msg.poses) > MAX_POSES:
            self._msg.poses = self._msg.poses[::2]
            self.every *= 2.0
        self._msg.header = self._msg.poses[-1].header
        self._pub.publish(self._msg)


class TruthOutputs:
    """/tf map -> base_link_truth (a frame of ``prefix``) and ground_truth/path from the simulator's truth."""

    def __init__(self, node, prefix: str = ""):
        self._tf = Broadcaster(node, prefix)
        self._path = Track(node, "ground_truth/path")

    def published(self, topic: str, msg) -> None:
        """A simulator's message just sent (``topic`` relative): the true pose goes on /tf and the path."""
        if topic == "ground_truth/odom":
            self._tf.send([truth(msg, self._tf.frame)])
            self._path.offer(msg)
