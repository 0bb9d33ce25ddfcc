"""How every node of the package runs as a process: init, build the node, spin until SIGINT/SIGTERM."""
from __future__ import annotations

import signal
import sys
from typing import Callable

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from glider_sim.errors import ConfigError

# sensors, truth and commands (INTERFACES.md): reliable, keep-last 10
RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def spin_until_signal(node: Node) -> None:
    """Spin ``node`` until SIGINT or SIGTERM. The signal only sets a flag, so the loop ends between
    two callbacks: no exception lands in the middle of one (of a bag write, say)."""
    stop = []
    previous = {sig: signal.signal(sig, lambda *_: stop.append(True)) for sig in (signal.SIGINT, signal.SIGTERM)}
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.remove_node(node)
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def spin(make_node: Callable[[], Node], name: str, argv=None) -> int:
    """Run one node until a signal: 0 on a clean stop, 2 (one line naming the parameter) when refused."""
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = make_node()
    except ConfigError as e:
        print(f"{name}: invalid parameter {e}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        spin_until_signal(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
