"""``GliderNode``: rclpy's ``Node`` with a seam around its callbacks, the base of every node of the package.

Each subscription callback runs as ``node.run_subscription(topic, callback, msg)`` and each timer
callback as ``node.run_timer(order, callback)``; by default they just call it. A driver replaces them
on the node, never on rclpy's objects: ``bringup``'s lock-step notes which nodes ran and runs the
timers of a round in a fixed order, ``report_handled`` reports what a subscription has handled
(``glider_sim.ros.spin``). Its publishers are ``NotedPublisher``s, which note that they have sent (the
lock-step waits for the acknowledgement of those only). It overrides ``create_subscription``,
``create_timer`` and ``create_publisher`` only, with their documented signatures.
"""
from __future__ import annotations

import itertools
from typing import Callable

from rclpy.node import Node
from rclpy.publisher import Publisher


def _call_subscription(topic: str, callback: Callable, msg) -> None:
    callback(msg)


def _call_timer(order: int, callback: Callable) -> None:
    callback()


class NotedPublisher(Publisher):
    """A Publisher with ``sent``: True once it has published, until its user sets it False again."""

    sent = False

    def publish(self, msg) -> None:
        super().publish(msg)
        self.sent = True


class GliderNode(Node):
    """A Node whose subscription and timer callbacks go through ``run_subscription`` and ``run_timer``."""

    def __init__(self, node_name: str, **kwargs):
        # set before Node's own start-up, which may subscribe (to /clock, with use_sim_time)
        self.run_subscription: Callable[[str, Callable, object], None] = _call_subscription
        self.run_timer: Callable[[int, Callable], None] = _call_timer
        self._timer_orders = itertools.count()      # a timer's place among the node's, by creation
        super().__init__(node_name, **kwargs)

    def create_subscription(self, msg_type, topic: str, callback: Callable, qos_profile, **kwargs):
        """``Node.create_subscription``, its callback run as ``run_subscription(full topic name, callback, msg)``."""
        name = self.resolve_topic_name(topic)
        return super().create_subscription(msg_type, topic, lambda msg: self.run_subscription(name, callback, msg),
                                           qos_profile, **kwargs)

    def create_timer(self, timer_period_sec: float, callback: Callable, callback_group=None, clock=None,
                     autostart: bool = True):
        """``Node.create_timer``, its callback run as ``run_timer(order, callback)`` (``order``: its place
        among the node's timers, by creation)."""
        order = next(self._timer_orders)
        return super().create_timer(timer_period_sec, lambda: self.run_timer(order, callback), callback_group,
                                    clock, autostart=autostart)

    def create_publisher(self, msg_type, topic: str, qos_profile, **kwargs):
        """``Node.create_publisher``, of a NotedPublisher unless ``publisher_class`` says otherwise."""
        return super().create_publisher(msg_type, topic, qos_profile, **{"publisher_class": NotedPublisher, **kwargs})
