"""What a free-running simulator waits for: the nodes it feeds, each reporting on ``handled`` the latest
stamp it has handled (glider_sim.ros.spin.report_handled; docs/ros.md, "Free-running").

At ``real_time_factor`` 0 a simulator with ``wait_for`` steps past t only while every listed node has
handled everything stamped up to t - ``lag`` (s), ``lag`` being half the keep-last depth of the sensor
topics at the fastest rate: its subscriptions never hold more than half their depth, so no message is
dropped however slow it is, and its stamps are never more than ``lag`` behind the clock. A listed node
counts from the start once it subscribes to the simulator's sensors (its first report follows the
first messages it gets).
"""
from __future__ import annotations

from rclpy.node import Node
from std_msgs.msg import Header

from glider_sim.ros.spin import HANDLED, RELIABLE


class Followers:
    """The ``names`` (resolved in ``node``'s namespace) that ``node`` waits for, seen on ``watched``."""

    def __init__(self, node: Node, names: list[str], watched: str, lag: float):
        self.node, self.lag = node, lag
        ns = node.get_namespace().rstrip("/")
        self.names = {name if name.startswith("/") else f"{ns}/{name}" for name in names}
        self.watched = node.resolve_topic_name(watched)
        self.handled: dict[str, float] = {}       # name -> latest stamp handled (s); 0 once subscribed
        if self.names:
            node.create_subscription(Header, HANDLED, self._on_handled, RELIABLE)

    def _on_handled(self, msg: Header) -> None:
        if msg.frame_id in self.names:
            self.handled[msg.frame_id] = max(self.handled.get(msg.frame_id, 0.0),
                                             msg.stamp.sec + msg.stamp.nanosec * 1e-9)

    def _look_for_subscribers(self) -> None:
        for info in self.node.get_subscriptions_info_by_topic(self.watched):
            name = f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            if name in self.names:
                self.handled.setdefault(name, 0.0)

    def caught_up(self, t: float) -> bool:
        """Every follower has handled what is stamped up to t - lag (s)."""
        if len(self.handled) < len(self.names):
            self._look_for_subscribers()
            if len(self.handled) < len(self.names):
                return False
        return all(stamp >= t - self.lag - 1e-9 for stamp in self.handled.values())

    def waiting_for(self, t: float) -> list[str]:
        """The followers that hold the simulator at t (for its log)."""
        return sorted(n for n in self.names if self.handled.get(n, -1.0) < t - self.lag - 1e-9)
