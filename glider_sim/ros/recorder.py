"""``recorder`` node: writes topics, serialized as they arrive, to a rosbag2 bag with ``rosbags``.

For machines without ``ros2 bag``. The bag (MCAP by default, sqlite3 on request)
reads in ``ros2 bag info``/``play``, Foxglove and PlotJuggler. Subscriptions are
raw (the CDR bytes go to the bag unparsed), with the reliability the publishers
offer. Default topics: everything under the node's namespace plus ``/clock``
and ``/diagnostics``, discovered every ``discovery_period`` s, or the explicit
``topics`` list. Each message is stamped with the recorder's clock at receipt
(sim time with ``use_sim_time``), as ``ros2 bag record --use-sim-time`` does.

Crash guarantee. SIGINT/SIGTERM close the bag cleanly (index, summary,
``metadata.yaml``). A recorder killed outright (SIGKILL, OOM) leaves an MCAP file
whose complete chunks (written every 1 MiB of messages) are intact but which
has no summary and no ``metadata.yaml``; ``recorder --recover BAG`` cuts it
after the last complete record and rebuilds a complete bag from it: every
message up to the last written chunk is kept, the ones still buffered in
memory (under 1 MiB) are lost. A killed sqlite3 recording keeps nothing (the
writer commits once, at close), so use MCAP for long unattended runs.
"""
from __future__ import annotations

import argparse
import importlib
import shutil
import struct
import sys
import time
from pathlib import Path
from typing import Mapping

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_typestore

from glider_sim.ros.spin import spin_until_signal

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
ALWAYS = ("/clock", "/diagnostics")
INFRASTRUCTURE = ("/rosout", "/parameter_events")
DEPTH = 100          # subscription queue, messages per topic
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


def type_name(msg_type) -> str:
    """``pkg/msg/Name`` of a generated message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def message_class(name: str):
    """The generated message class of ``pkg/msg/Name``."""
    package, _, cls = name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), cls)


def _bag_qos(qos: QoSProfile) -> Qos:
    """The rosbags form of an offered QoS (the fields ``ros2 bag play`` adapts to)."""
    reliable = qos.reliability == ReliabilityPolicy.RELIABLE
    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, qos.depth, QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.VOLATILE, zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class Recorder(Node):
    """Records ``topics`` {name: (message class, offered QoS)} if given, else what discovery finds."""

    def __init__(self, topics: Mapping[str, tuple[type, QoSProfile]] | None = None, **kwargs):
        super().__init__("recorder", **kwargs)
        output = self.declare_parameter("output", time.strftime("bag_%Y%m%d_%H%M%S"), ParameterDescriptor(
            description="bag folder to create (must not exist)", read_only=True)).value
        storage = self.declare_parameter("storage", "mcap", ParameterDescriptor(
            description="mcap or sqlite3", read_only=True)).value
        wanted = list(self.declare_parameter("topics", [""], ParameterDescriptor(
            description="topics to record; [''] (the default): the namespace, /clock and /diagnostics",
            read_only=True)).value)
        period = self.declare_parameter("discovery_period", 0.5, ParameterDescriptor(
            description="s between two looks for new topics", read_only=True)).value
        if storage not in STORAGES:
            raise ValueError(f"storage: must be one of {', '.join(STORAGES)}, got {storage!r}")
        self.path = Path(output)
        self.writer = Writer(self.path, version=Writer.VERSION_LATEST, storage_plugin=STORAGES[storage])
        self.writer.open()
        self.counts: dict[str, int] = {}
        self._wanted = [self.resolve_topic_name(t) for t in wanted if t]
        if topics is not None:
            for name, (msg_type, qos) in topics.items():
                self._record(name, msg_type, qos)
        else:
            self._discover()
            self._timer = self.create_timer(period, self._discover)

    def _wants(self, topic: str) -> bool:
        if self._wanted:
            return topic in self._wanted
        ns = self.get_namespace()
        if topic in ALWAYS:
            return True
        if ns == "/":
            return topic not in INFRASTRUCTURE and "/_" not in topic
        return topic.startswith(ns + "/")

    def _discover(self) -> None:
        """Subscribe to each new wanted topic, with the reliability all its publishers offer."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.counts or not self._wants(topic) or len(types) != 1:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in publishers)
            qos = QoSProfile(depth=DEPTH, reliability=ReliabilityPolicy.RELIABLE if reliable
                             else ReliabilityPolicy.BEST_EFFORT)
            try:
                msg_type = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"{topic}: type {types[0]} not importable, not recorded")
                continue
            self._record(topic, msg_type, qos)

    def _record(self, topic: str, msg_type, offered: QoSProfile) -> None:
        name = type_name(msg_type)
        if name not in TYPESTORE.types:
            self.get_logger().warning(f"{topic}: type {name} unknown to the rosbags typestore, not recorded")
            return
        connection = self.writer.add_connection(topic, name, typestore=TYPESTORE,
                                                offered_qos_profiles=[_bag_qos(offered)])
        self.counts[topic] = 0
        clock = self.get_clock()

        def write(data: bytes) -> None:
            self.writer.write(connection, clock.now().nanoseconds, data)
            self.counts[topic] += 1

        qos = QoSProfile(depth=max(DEPTH, offered.depth), reliability=offered.reliability)
        self.create_subscription(msg_type, topic, write, qos, raw=True,
                                 event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))
        self.get_logger().info(f"recording {topic} ({name})")

    def close(self) -> None:
        """Finish the bag (index, summary, metadata.yaml); idempotent."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None
            if self.context.ok():             # after a shutdown (SIGINT) the log has nowhere to go
                total = sum(self.counts.values())
                self.get_logger().info(f"bag {self.path} closed: {total} messages on {len(self.counts)} topics")


# ---------------------------------------------------------------- recovering a killed recording

MCAP_MAGIC = b"\x89MCAP0\r\n"
OP_DATA_END, OP_FOOTER = 0x0F, 0x02


def recover(bag: Path) -> int:
    """Make the MCAP bag of a killed recorder complete again; returns the number of messages kept.

    The file is cut after its last complete record, closed with a DataEnd record and a Footer
    without summary, and copied message by message into a fresh bag of the same name.
    """
    bag = Path(bag)
    (mcap,) = bag.glob("*.mcap")
    data = mcap.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        raise ValueError(f"{mcap}: not an MCAP file")
    end = pos = len(MCAP_MAGIC)
    while pos + 9 <= len(data):
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        if op == OP_DATA_END or pos + 9 + length > len(data):
            break
        pos = end = pos + 9 + length
    with mcap.open("r+b") as f:
        f.truncate(end)
        f.seek(end)
        f.write(bytes([OP_DATA_END]) + struct.pack("<QI", 4, 0))
        f.write(bytes([OP_FOOTER]) + struct.pack("<QQQI", 20, 0, 0, 0) + MCAP_MAGIC)
    rebuilt = bag.parent / f".{bag.name}.recovering" / bag.name
    shutil.rmtree(rebuilt.parent, ignore_errors=True)
    count = 0
    with Reader(mcap) as reader, Writer(rebuilt, version=Writer.VERSION_LATEST,
                                        storage_plugin=StoragePlugin.MCAP) as writer:
        # a bare MCAP file keeps the message definitions but not their hashes: the typestore has them
        out = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                           rihs01=c.digest or TYPESTORE.hash_rihs01(c.msgtype),
                                           offered_qos_profiles=c.ext.offered_qos_profiles)
               for c in reader.connections}
        for connection, timestamp, raw in reader.messages():
            writer.write(out[connection.id], timestamp, raw)
            count += 1
    shutil.rmtree(bag)
    rebuilt.rename(bag)
    rebuilt.parent.rmdir()
    return count


def main(args=None) -> int:
    parser = argparse.ArgumentParser(prog="recorder", description="Record topics to a rosbag2 bag "
                                     "(ROS arguments after --ros-args), or repair a killed recording.")
    parser.add_argument("--recover", metavar="BAG", help="rebuild a bag left by a killed recorder, then exit")
    argv = sys.argv[1:] if args is None else args
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    options = parser.parse_args(own)
    if options.recover:
        print(f"recorder: {options.recover}: {recover(Path(options.recover))} messages recovered")
        return 0
    rclpy.init(args=[parser.prog, *argv], signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = Recorder()
        spin_until_signal(node)
    except (ValueError, WriterError) as e:
        print(f"recorder: {e}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
