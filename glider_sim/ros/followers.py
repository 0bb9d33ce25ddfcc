"""What a free-running simulator waits for: the nodes it feeds, each reporting on ``handled`` the latest
stamp it has handled on each topic (glider_sim.ros.spin.report_handled; docs/ros.md, "Free-running").

At ``real_time_factor`` 0 a simulator with ``wait_for`` takes its next step only once every listed node
has handled, on every topic it has reported on, the last message the simulator sent there: a lock-step
over DDS, so a follower never holds more than one step of messages, none is dropped however slow it
is, and no message of a step arrives before the last step's are handled. A listed node counts from the
start once it subscribes to the simulator's ``watched`` topic (its first reports follow the first
messages it gets).
"""
from __future__ import annotations

from rclpy.node import Node
from std_msgs.msg import Header

from glider_sim.ros.spin import HANDLED, RELIABLE, handled_report


class Followers:
    """The ``names`` (resolved in ``node``'s namespace) that ``node`` waits for, each subscribed on every
    topic of ``watched`` (DDS matches a node's subscriptions one topic at a time: a follower seen on one
    topic can still miss the first messages of another)."""

    def __init__(self, node: Node, names: list[str], watched: tuple[str, ...]):
        self.node = node
        self.wake = None                              # called when the followers have caught up (a resume)
        ns = node.get_namespace().rstrip("/")
        self.names = {name if name.startswith("/") else f"{ns}/{name}" for name in names}
        self.watched = [node.resolve_topic_name(topic) for topic in watched]
        self.subscribed: set[str] = set()            # followers seen on every topic of ``watched``
        self.handled: dict[tuple[str, str], int] = {}  # (follower, topic) -> latest stamp handled (ns)
        self.last_sent: dict[str, int] = {}           # topic -> stamp (ns) of the last message sent
        if self.names:
            node.create_subscription(Header, HANDLED, self._on_handled, RELIABLE)

    def _on_handled(self, msg: Header) -> None:
        follower, topic = handled_report(msg)
        if follower in self.names:
            ns = msg.stamp.sec * 1_000_000_000 + msg.stamp.nanosec
            self.handled[follower, topic] = max(self.handled.get((follower, topic), -1), ns)
            if self.wake is not None and self.caught_up():
                self.wake()

    def sent(self, topic: str, msg) -> None:
        """Note a message sent on ``topic`` (full name); one without a header is not reported on."""
        if self.names and hasattr(msg, "header"):
            self.last_sent[topic] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    @property
    def all_subscribed(self) -> bool:
        return len(self.subscribed) == len(self.names)

    def caught_up(self) -> bool:
        """Every follower has subscribed and handled the last message sent on each topic it reports on."""
        if len(self.subscribed) < len(self.names):
            seen = [{f"{info.node_namespace.rstrip('/')}/{info.node_name}"
                     for info in self.node.get_subscriptions_info_by_topic(topic)} for topic in self.watched]
            self.subscribed = set.intersection(*seen) & self.names
            if len(self.subscribed) < len(self.names):
                return False
        return all(stamp >= self.last_sent.get(topic, -1) for (_, topic), stamp in self.handled.items())

    def waiting_for(self) -> list[str]:
        """The followers that hold the simulator (for its log)."""
        return sorted({f for f in self.names if f not in self.subscribed} |
                      {f for (f, topic), stamp in self.handled.items() if stamp < self.last_sent.get(topic, -1)})
