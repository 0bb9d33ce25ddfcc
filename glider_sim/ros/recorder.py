"""``recorder`` node: writes topics, serialized as they arrive, to a rosbag2 bag with ``rosbags``.

For machines without ``ros2 bag``. The bag (MCAP by default, sqlite3 on request)
reads in ``ros2 bag info``/``play``, Foxglove and PlotJuggler. Subscriptions are
raw (the CDR bytes go to the bag unparsed), with the reliability the publishers
offer (and transient-local where they all offer it: ``robot_description``, ``/tf_static``). Default topics:
everything under the node's namespace plus ``/clock``, ``/diagnostics``, ``/tf`` and ``/tf_static``,
discovered every ``discovery_period`` s (wall: a steady-clock timer), or the explicit
``topics`` list. Each message is stamped with the recorder's clock at receipt
(sim time with ``use_sim_time``), as ``ros2 bag record --use-sim-time`` does.
Before the first ``/clock`` reaches a sim-time recorder its clock reads 0: such a
message is held until a time is known (the clock's, or a ``/clock`` message's own),
then written at its header stamp capped at that first time, one without a header
at the latest stamp before it (``ReceiveTimes``; no message gets 0 unless the
simulation itself is at t = 0).

Crash guarantee. SIGINT/SIGTERM close the bag cleanly (index, summary,
``metadata.yaml``). A recorder killed outright (SIGKILL, OOM) leaves an MCAP file
whose complete chunks (written every 1 MiB of messages) are intact but which
has no summary and no ``metadata.yaml``; ``recorder --recover BAG`` cuts it
after the last complete record and rebuilds a complete bag from it: every
message up to the last written chunk is kept, with its receive time (a 0 in a
bag of an older recorder is replaced as above, so the bag spans only the
recorded interval), the ones still buffered in
memory (under 1 MiB) are lost. A killed sqlite3 recording keeps nothing (the
writer commits once, at close), so use MCAP for long unattended runs.
"""
from __future__ import annotations

import importlib
import shutil
import struct
import sys
import time
from pathlib import Path
from typing import Mapping

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import NameValidationException
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, get_typestore
import yaml

from glider_sim.checks import ArgumentParser, as_float, check_range
from glider_sim.errors import ConfigError
from glider_sim.ros.declare import declare
from glider_sim.ros.liveview import LiveView
from glider_sim.ros.spin import one_line, rcl_error_line, spin
from glider_sim.ros.glider_node import GliderNode

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
ALWAYS = ("/clock", "/diagnostics", "/tf", "/tf_static")
INFRASTRUCTURE = ("/rosout", "/parameter_events")
DEPTH = 1000         # subscription queue, messages per topic: 4 s of a 10 Hz topic at 25 times real time
DISCOVERY_PERIOD = (0.01, 3600.0)    # s, the allowed range of discovery_period
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
BAG_VERSION, ROS_DISTRO = 9, "jazzy"      # what rosbag2 of Jazzy writes
STAMP_TYPES = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")   # first fields holding a stamp


def stamp_reader(msgtype: str):
    """(read, is_clock) for types whose first field is a Header or a Time, None for the other types: ``read``
    a function of a message's CDR bytes giving its stamp (ns: the header's, or Clock's time; None if
    unreadable), ``is_clock`` whether that stamp is the time itself (rosgraph_msgs/Clock)."""
    try:
        fields = TYPESTORE.fielddefs[msgtype][1]
    except KeyError:
        return None
    if not fields or fields[0][1][1] not in STAMP_TYPES:
        return None

    def read(raw: bytes) -> int | None:
        if len(raw) < 12:
            return None
        sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
        ns = sec * 10 ** 9 + nanosec
        return ns if ns >= 0 else None

    return read, msgtype == "rosgraph_msgs/msg/Clock"


class ReceiveTimes:
    """Receive times from a clock that reads 0 until it starts (a sim-time clock before the first /clock).

    Until a time after 0 is known (a clock reading, or a /clock message's own time) the messages received
    at 0 are held (a /clock of t = 0 is written at 0, but the clock may still read 0 when the next step's
    messages come); then each held one is written at its header stamp capped at that first time (a stamp
    of another clock, far ahead, cannot carry the bag with it), one without a header at the latest stamp
    before it (the first stamp, for those before any). Times never go back, across all topics: an
    unindexed MCAP (what a killed recorder leaves) is recovered only in time order, and on the events
    executor a message can be handled before the /clock sent ahead of it. A message received at 0 once a
    time after 0 is known (a simulation reset to 0) gets the latest time."""

    def __init__(self):
        self.latest: int | None = None                           # the latest time given (ns)
        self.held: list[tuple[object, bytes, int | None]] = []  # (connection, raw, own stamp)

    def stamp(self, connection, now: int, raw: bytes, reader=None) -> list[tuple[object, int, bytes]]:
        """The (connection, time, raw) to write now for a message received at ``now`` (ns); ``reader`` its
        type's stamp_reader."""
        if now <= 0 and not self.latest:             # no time after 0 known yet
            own = reader[0](raw) if reader is not None else None
            if own is None or not reader[1]:
                self.held.append((connection, raw, own))
                return []
            now = own                              # a /clock message: its time is the time
        t = now if self.latest is None else max(self.latest, now)
        held = self.release(t)
        self.latest = t
        return held + [(connection, t, raw)]

    def release(self, first: int | None = None) -> list[tuple[object, int, bytes]]:
        """The held messages, in order, at their own stamps capped at ``first`` (the first time after 0
        known; None at the end of a recording that never knew one: uncapped), none before the latest time
        given (a /clock of t = 0 before them); none if no time is known at all."""
        if not self.held:                          # the common case: a callback once the clock runs
            return []
        stamps = [own for _, _, own in self.held if own is not None]
        cap = first if first is not None else max(stamps, default=self.latest)   # at the end: uncapped
        if cap is None:
            return []
        # the unstamped before any stamp: at the time known before them, else at the first stamp
        t = self.latest if self.latest is not None else min(stamps[0], cap) if stamps else cap
        out = []
        for connection, raw, own in self.held:
            if own is not None:
                t = max(t, min(own, cap))
            out.append((connection, t, raw))
        self.held = []
        return out


def type_name(msg_type) -> str:
    """``pkg/msg/Name`` of a generated message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def message_class(name: str):
    """The generated message class of ``pkg/msg/Name``."""
    package, _, cls = name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), cls)


def bag_qos(qos: QoSProfile) -> Qos:
    """The rosbags form of an offered QoS, every field as given (``ros2 bag play`` adapts to it; a
    discovered publisher's history and depth are reported unknown and 0 by the graph, as in rosbag2's
    bags); rmw's numbering in both."""
    def span(d) -> QosTime:
        ns = d.nanoseconds
        return QosTime(ns // 10 ** 9, ns % 10 ** 9)

    return Qos(QosHistory(int(qos.history)), qos.depth, QosReliability(int(qos.reliability)),
               QosDurability(int(qos.durability)), span(qos.deadline), span(qos.lifespan),
               QosLiveliness(int(qos.liveliness)), span(qos.liveliness_lease_duration),
               qos.avoid_ros_namespace_conventions)


class Recorder(GliderNode):
    """Records ``topics`` {name: (message class, offered QoS)} if given, else what discovery finds."""

    def __init__(self, topics: Mapping[str, tuple[type, QoSProfile]] | None = None, tap=None, **kwargs):
        """``tap(connection, raw, time ns)``: also given every message written (a live view)."""
        super().__init__("recorder", **kwargs)
        self.writer = None
        descriptions = {
            "output": "bag folder to create (must not exist)", "storage": "mcap or sqlite3",
            "topics": "topics to record; [''] (the default): the namespace, /clock, /diagnostics, /tf and /tf_static",
            "discovery_period": f"s between two looks for new topics, in [{DISCOVERY_PERIOD[0]:g}, "
                                f"{DISCOVERY_PERIOD[1]:g}]",
            "foxglove_port": "serve what is recorded live to Foxglove on ws://localhost:PORT (0: off)"}
        values = declare(self, {"output": time.strftime("bag_%Y%m%d_%H%M%S"), "storage": "mcap", "topics": [""],
                                "discovery_period": 0.5, "foxglove_port": 0}, descriptions.get,
                         read_only=tuple(descriptions))
        output, storage, wanted, period = (values[n] for n in ("output", "storage", "topics", "discovery_period"))
        if storage not in STORAGES:
            raise ConfigError("storage", f"must be one of {', '.join(STORAGES)}", storage)
        period = as_float("discovery_period", period)
        check_range("discovery_period", period, *DISCOVERY_PERIOD, unit="s")
        self._wanted = [self._topic_name(t) for t in (wanted or []) if t]      # [] (no value) as ['']
        if not output.strip():
            raise ConfigError("output", "must be the path of a bag folder to create", output)
        self.path = Path(output)
        # after the checks, so that a refused recorder holds no port; before the bag, so that a port in use
        # leaves no empty bag behind
        self._live = LiveView(values["foxglove_port"], "foxglove_port") if values["foxglove_port"] else None
        self._tap = self._live.log if self._live is not None and tap is None else tap
        self.writer = open_writer(self.path, STORAGES[storage])
        self.counts: dict[str, int] = {}
        self.lost: dict[str, int] = {}          # topic -> messages DDS says never reached the recorder
        self._times = ReceiveTimes()
        self._connections: dict[int, tuple[object, str]] = {}   # id -> (bag connection, topic)
        try:
            if topics is not None:
                for name, (msg_type, qos) in topics.items():
                    self._record(name, msg_type, [qos])
            else:
                self._discover()
                # wall time: topics appear on the graph in wall time
                self._timer = self.create_timer(period, self._discover,
                                                clock=Clock(clock_type=ClockType.STEADY_TIME))
        except BaseException:                 # a SIGINT while it starts: the bag is closed, complete
            self.close()
            raise

    def _topic_name(self, topic: str) -> str:
        """The full name of one entry of ``topics``; ConfigError if it is not a valid topic name."""
        try:
            return self.resolve_topic_name(topic)
        except (RuntimeError, ValueError, NameValidationException) as e:     # rcl's refusal, or rclpy's
            reason = rcl_error_line(e).removeprefix("failed to resolve name: ")
            raise ConfigError("topics", f"{topic!r} is not a valid topic name ({reason})") from None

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
            try:
                msg_type = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self.get_logger().warning(f"{topic}: type {types[0]} not importable, not recorded")
                continue
            self._record(topic, msg_type, [p.qos_profile for p in publishers])

    def _record(self, topic: str, msg_type, offered: list[QoSProfile]) -> None:
        """Record ``topic`` from publishers offering ``offered`` (one profile each, kept in the bag), with
        the reliability all of them offer."""
        name = type_name(msg_type)
        if name not in TYPESTORE.types:
            self.get_logger().warning(f"{topic}: type {name} unknown to the rosbags typestore, not recorded")
            return
        connection = self.writer.add_connection(topic, name, typestore=TYPESTORE,
                                                offered_qos_profiles=[bag_qos(q) for q in offered])
        self.counts[topic] = 0
        clock = self.get_clock()
        reader = stamp_reader(name)

        def write(data: bytes) -> None:
            self._write(self._times.stamp(connection.id, clock.now().nanoseconds, data, reader))

        self._connections[connection.id] = (connection, topic)

        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)   # robot_description
        qos = QoSProfile(depth=max(DEPTH, *(q.depth for q in offered)), reliability=ReliabilityPolicy.RELIABLE
                         if reliable else ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.TRANSIENT_LOCAL
                         if latched else DurabilityPolicy.VOLATILE)
        events = SubscriptionEventCallbacks(message_lost=lambda info: self._on_lost(topic, info.total_count_change),
                                            use_default_callbacks=False)
        self.create_subscription(msg_type, topic, write, qos, raw=True, event_callbacks=events)
        self.get_logger().info(f"recording {topic} ({name})")

    def _on_lost(self, topic: str, count: int) -> None:
        """DDS lost ``count`` messages of ``topic`` before the recorder took them (its publisher's history
        dropped them unacknowledged, or the recorder's queue overflowed): a gap in the bag, said."""
        if count <= 0:
            return
        self.lost[topic] = self.lost.get(topic, 0) + count
        self.get_logger().warning(f"{topic}: {count} messages lost before the recorder took them "
                                  f"({self.lost[topic]} so far): the bag has a gap")

    def _write(self, entries) -> None:
        """Write (connection id, time, raw) entries of ReceiveTimes."""
        for c, t, raw in entries:
            connection, topic = self._connections[c]
            self.writer.write(connection, t, raw)
            self.counts[topic] += 1
            if self._tap is not None:
                self._tap(connection, raw, t)

    def close(self) -> None:
        """Finish the bag (index, summary, metadata.yaml), with what is still held (no time was ever
        known: at its own stamps); idempotent."""
        if self.writer is not None:
            self._write(self._times.release())
            close_bag(self.writer)
            self.writer = None
            if self.context.ok():             # after a shutdown (SIGINT) the log has nowhere to go
                total = sum(self.counts.values())
                lost = "; lost: " + ", ".join(f"{t} {n}" for t, n in sorted(self.lost.items())) if self.lost else ""
                self.get_logger().info(f"bag {self.path} closed: {total} messages on {len(self.counts)} topics{lost}")
        if getattr(self, "_live", None) is not None:
            self._live.close()
            self._live = None


def close_bag(writer: Writer) -> None:
    """Close a bag as rosbag2 of Jazzy does: its ``metadata.yaml`` says ``ros_distro: jazzy`` (rosbags
    writes its own name there)."""
    writer.close()
    doc = yaml.safe_load(writer.metapath.read_text())
    doc["rosbag2_bagfile_information"]["ros_distro"] = ROS_DISTRO
    tmp = writer.metapath.with_suffix(".yaml.tmp")          # a kill never leaves it half written
    tmp.write_text(yaml.safe_dump(doc, sort_keys=False))
    tmp.replace(writer.metapath)


def open_writer(path: Path, storage: StoragePlugin, field: str = "output", who: str = "the recorder") -> Writer:
    """An open bag writer on a new folder ``path``; ConfigError naming ``field`` if it exists or cannot be made."""
    if path.exists() or path.is_symlink():
        raise ConfigError(field, f"{path} exists already ({who} creates a new bag folder)")
    writer = Writer(path, version=BAG_VERSION, storage_plugin=storage)
    try:
        writer.open()
    except (OSError, ValueError, WriterError) as e:
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        raise ConfigError(field, f"cannot create the bag folder {path}: {getattr(e, 'strerror', None) or e}"
                          ) from None
    return writer


# ---------------------------------------------------------------- recovering a killed recording

MCAP_MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_DATA_END = 0x01, 0x02, 0x0F


def _refuse(path: Path, problem: str) -> ConfigError:
    return ConfigError("--recover", f"{path}: {problem}")


def _last_record_end(data: bytes) -> int:
    """The offset after the last complete record of an MCAP file (before any DataEnd)."""
    end = pos = len(MCAP_MAGIC)
    while pos + 9 <= len(data):
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        if op == OP_DATA_END or pos + 9 + length > len(data):
            break
        pos = end = pos + 9 + length
    return end


def recover(bag: Path) -> int:
    """Make the MCAP bag of a killed recorder complete again; returns the number of messages kept.

    The file is cut after its last complete record and closed with a DataEnd record and a Footer
    without summary (in a copy), then copied message by message into a fresh bag that replaces the
    folder. Nothing is changed when it fails: ConfigError naming the path and the problem (no such
    folder, no MCAP file in it, not an MCAP file, no complete chunk of messages, unreadable).
    """
    bag = Path(bag)
    if not bag.is_dir():
        raise _refuse(bag, "not a folder (give the bag folder)" if bag.exists() else "no such folder")
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise _refuse(bag, f"{len(files)} .mcap files in the folder, expected one" if files else
                      "no .mcap file in the folder (a sqlite3 recording cannot be recovered)")
    mcap = files[0]
    try:
        data = mcap.read_bytes()
    except OSError as e:
        raise _refuse(mcap, f"cannot read it ({e.strerror or e})") from None
    if not data.startswith(MCAP_MAGIC):
        raise _refuse(mcap, f"cut to {len(data)} bytes, inside the MCAP magic: nothing to recover"
                      if MCAP_MAGIC.startswith(data) else "not an MCAP file (no MCAP magic at its start)")
    end = _last_record_end(data)
    if end == len(MCAP_MAGIC) or data[len(MCAP_MAGIC)] != OP_HEADER:
        raise _refuse(mcap, f"cut to {len(data)} bytes, before the end of its header record: nothing to recover"
                      if end == len(MCAP_MAGIC) else "not an MCAP file (its first record is not a header)")
    work = bag.parent / f".{bag.name}.recovering"
    shutil.rmtree(work, ignore_errors=True)
    try:
        work.mkdir()
        repaired = work / mcap.name
        repaired.write_bytes(data[:end] + bytes([OP_DATA_END]) + struct.pack("<QI", 4, 0)
                             + bytes([OP_FOOTER]) + struct.pack("<QQQI", 20, 0, 0, 0) + MCAP_MAGIC)
        count = _copy_messages(repaired, work / bag.name)
    except (OSError, ReaderError, WriterError, KeyError, ValueError, struct.error) as e:
        shutil.rmtree(work, ignore_errors=True)
        raise _refuse(mcap, f"cannot be recovered ({one_line(getattr(e, 'strerror', None) or e)})") from None
    if count == 0:
        shutil.rmtree(work, ignore_errors=True)
        raise _refuse(mcap, f"{len(data)} bytes and no complete chunk of messages in them: nothing to recover")
    shutil.rmtree(bag)
    (work / bag.name).rename(bag)
    shutil.rmtree(work)
    return count


def _copy_messages(mcap: Path, bag: Path) -> int:
    """Every message of a bare MCAP file into a new MCAP bag; the number of messages."""
    writer = Writer(bag, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        count = _copy_into(mcap, writer)
    except BaseException:
        writer.abort()
        raise
    close_bag(writer)
    return count


def _copy_into(mcap: Path, writer: Writer) -> int:
    count = 0
    with Reader(mcap) as reader:
        # a bare MCAP file keeps the message definitions but not their hashes: the typestore has them
        out = {c.id: writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                           rihs01=c.digest or TYPESTORE.hash_rihs01(c.msgtype),
                                           offered_qos_profiles=c.ext.offered_qos_profiles)
               for c in reader.connections}
        times = ReceiveTimes()
        readers = {c.id: stamp_reader(c.msgtype) for c in reader.connections}

        def entries():                              # each message at its receive time, then what is held
            for connection, timestamp, raw in reader.messages():
                yield from times.stamp(connection.id, timestamp, raw, readers[connection.id])
            yield from times.release()

        for c, t, r in entries():
            writer.write(out[c], t, r)
            count += 1
    return count


def main(args=None) -> int:
    parser = ArgumentParser(prog="recorder", description="Record topics to a rosbag2 bag "
                                     "(ROS arguments after --ros-args), or repair a killed recording.")
    parser.add_argument("--recover", metavar="BAG", help="rebuild a bag left by a killed recorder, then exit")
    argv = sys.argv[1:] if args is None else args
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    options = parser.parse_args(own)
    if options.recover is not None:
        try:
            print(f"recorder: {options.recover}: {recover(Path(options.recover))} messages recovered")
        except ConfigError as e:
            print(f"recorder: {one_line(e)}", file=sys.stderr)
            return 2
        return 0
    return spin(Recorder, parser.prog, [parser.prog, *argv])


if __name__ == "__main__":
    sys.exit(main())
