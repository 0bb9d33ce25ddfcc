"""``player`` node: plays a rosbag2 bag (MCAP or sqlite3, read with ``rosbags``) into the graph.

    ros2 run glider_sim player BAG [--rate R] [--start S] [--delay D] [--topics T ...] [--clock] [--ros-args ...]

Each message goes out as recorded (its serialized bytes) on its topic, with the reliability and durability
the bag's publishers offered (keep-last 100, as the simulator's publishers), at its bag time: the first
message played (the first at or after ``--start`` S seconds into the bag) ``--delay`` D s of wall time after
the node starts (time for discovery to match its publishers to the subscribers: what is published before is
lost, as with ``ros2 bag play``), each later one when ``(t - t_first) / R`` of wall time has passed. The
bag's topic names are absolute: remap them (``--ros-args -r /imu:=/glider/imu``) for a namespaced graph.
``--clock`` publishes ``/clock`` at each message's bag time first (run the other nodes with
``use_sim_time``). The node ends (exit 0) once the last message is out, so the estimator runs on a recorded
or ``glider-sim log2bag`` flight as ``ros2 bag play`` would have it. Bad options (a missing bag, a rate not
above 0, a topic the bag lacks) are one line and exit 2.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader, AnyReaderError
from rosgraph_msgs.msg import Clock as ClockMsg

from glider_sim.checks import ArgumentParser
from glider_sim.errors import ConfigError
from glider_sim.ros import convert as rc
from glider_sim.ros.clock import CLOCK_QOS
from glider_sim.ros.declare import declare
from glider_sim.ros.glider_node import GliderNode
from glider_sim.ros.recorder import TYPESTORE, message_class
from glider_sim.ros.spin import PUBLISHED, one_line, spin

TICK = 0.005            # s of wall time between two looks for the messages due


def played_qos(offered) -> QoSProfile:
    """The QoS a topic is played with: reliable (transient-local) if every recorded publisher offered it."""
    reliable = bool(offered) and all(q.reliability.value == ReliabilityPolicy.RELIABLE.value for q in offered)
    latched = bool(offered) and all(q.durability.value == DurabilityPolicy.TRANSIENT_LOCAL.value for q in offered)
    return QoSProfile(depth=PUBLISHED.depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Player(GliderNode):
    """Publishes a bag's messages at their times scaled by ``rate`` (module docstring); ``finished`` once done."""

    def __init__(self, bag: Path, rate: float, start: float, delay: float, topics: list[str] | None, clock: bool,
                 **kwargs):
        super().__init__("player", **kwargs)
        declare(self, {}, str)                   # no parameters of its own (every node's report_handled)
        self.finished = False
        self.reader = AnyReader([bag], default_typestore=TYPESTORE)
        self.reader.open()
        connections = [c for c in self.reader.connections if topics is None or c.topic in topics]
        self._pub = {c.id: self.create_publisher(message_class(c.msgtype), c.topic,
                                                 played_qos(getattr(c.ext, "offered_qos_profiles", [])))
                     for c in connections}
        self._clock = self.create_publisher(ClockMsg, "/clock", CLOCK_QOS) if clock else None
        self._start = self.reader.start_time + int(start * 1e9)
        self._messages = self.reader.messages(connections=connections, start=self._start)
        self._rate = rate
        self._next = next(self._messages, None)
        self._t0 = None                          # (bag ns, wall s) of the first message played
        self._begin = time.monotonic() + delay
        self.played = 0
        self.create_timer(TICK, self._play, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _play(self) -> None:
        """Publish every message due by now; finish after the last."""
        now = time.monotonic()
        if now < self._begin:
            return
        while self._next is not None:
            connection, t, raw = self._next
            if self._t0 is None:
                self._t0 = (t, now)
            if (t - self._t0[0]) * 1e-9 / self._rate > now - self._t0[1]:
                return
            if self._clock is not None:
                self._clock.publish(rc.clock_msg(t * 1e-9))
            self._pub[connection.id].publish(bytes(raw))
            self.played += 1
            self._next = next(self._messages, None)
        self.finished = True

    def close(self) -> None:
        self.reader.close()
        self.get_logger().info(f"played {self.played} messages")


def main(args=None) -> int:
    parser = ArgumentParser(prog="player", description="Play a rosbag2 bag into the graph (ROS arguments after "
                                                       "--ros-args).")
    parser.add_argument("bag", help="the bag folder (MCAP or sqlite3)")
    parser.add_argument("--rate", type=float, default=1.0, help="times the recorded speed (default 1)")
    parser.add_argument("--start", type=float, default=0.0, help="s into the bag to start at (default 0)")
    parser.add_argument("--delay", type=float, default=0.0, help="s of wall time before the first message "
                        "(default 0)")
    parser.add_argument("--topics", nargs="+", help="the topics to play (default all)")
    parser.add_argument("--clock", action="store_true", help="publish /clock at the bag's times")
    argv = sys.argv[1:] if args is None else args
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    options = parser.parse_args(own)
    try:
        if not options.rate > 0:
            raise ConfigError("--rate", "must be > 0", options.rate)
        for name in ("start", "delay"):
            if not getattr(options, name) >= 0:
                raise ConfigError(f"--{name}", "must be >= 0 s", getattr(options, name))
        if not Path(options.bag).is_dir():
            raise ConfigError("bag", f"{options.bag} is not a bag folder")
        with AnyReader([Path(options.bag)], default_typestore=TYPESTORE) as reader:
            known = {c.topic for c in reader.connections}
        missing = sorted(set(options.topics or ()) - known)
        if missing:
            raise ConfigError("--topics", f"{', '.join(missing)} not in {options.bag} (it holds "
                                          f"{', '.join(sorted(known))})")
    except ConfigError as e:
        print(f"player: {one_line(e)}", file=sys.stderr)
        return 2
    except (AnyReaderError, OSError) as e:        # rosbags: a folder without metadata is a FileNotFoundError
        print(f"player: bag: {options.bag}: not a readable bag ({one_line(e)})", file=sys.stderr)
        return 2
    return spin(lambda: Player(Path(options.bag), options.rate, options.start, options.delay, options.topics,
                               options.clock),
                parser.prog, [parser.prog, *argv[len(own):]])


if __name__ == "__main__":
    sys.exit(main())
