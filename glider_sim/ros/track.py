"""A vehicle's track as nav_msgs/Path: ``ground_truth/path`` (the simulator) and ``navigation/path`` (the
controller: its own position), a pose every EVERY s of sim time, published as each is added; past MAX_POSES
every other pose is dropped and the spacing doubled, so the whole track stays, ever coarser, in a bounded
message."""
from __future__ import annotations

import copy
import math

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path

from glider_sim.ros.convert import seconds
from glider_sim.ros.spin import PUBLISHED

EVERY = 10.0             # s of sim time between two poses of a track, at first
MAX_POSES = 1000         # poses of a track, at most


class Track:
    """A Path on ``topic`` of the poses of the Odometry messages offered (their frame and stamps)."""

    def __init__(self, node, topic: str):
        self._pub = node.create_publisher(Path, topic, PUBLISHED)
        self._msg = Path()
        self.every, self._last = EVERY, -math.inf

    @property
    def poses(self) -> list:
        """The track's poses (PoseStamped), oldest first."""
        return self._msg.poses

    def offer(self, odom: Odometry) -> None:
        t = seconds(odom.header.stamp)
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
