"""Replay a rosbag2 MCAP recording onto the ROS topics it was recorded from.

    python -m tailsitter_bringup.analysis.replay RUN_DIR [--rate X] [--loop] [--topics T ...]
        [--start S] [--duration S] [--delay S] [--wait-for-subscribers]

Like ``ros2 bag play --clock``: every recorded message is republished, as its recorded CDR
bytes (header stamps unchanged), on its recorded topic with its recorded QoS (the
``offered_qos_profiles`` of the bag's metadata), paced by the recorded log times divided by
``--rate``. A ``/clock`` (rosgraph_msgs/Clock) carrying the recorded log time is published
before each message whose time has advanced, unless the bag's own ``/clock`` is replayed.
Works on any rosbag2 bag whose message types are importable Python message packages.

Exit codes: 0 done (or stopped with Ctrl-C / SIGTERM), 2 bad input (missing or corrupt bag,
unknown topic, type not importable, a number that is not finite or out of range, a
``--start`` / ``--duration`` window that holds no message), with a message naming it.
"""
from __future__ import annotations

import argparse
import importlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Connection, Qos, QosTime

from tailsitter_bringup.analysis.bagread import NS_PER_S, BagError, iter_raw, open_bag
from tailsitter_bringup.graph.domain import transport_environment
from tailsitter_sim.ros.topics import CLOCK

#: KEEP_LAST depth used when the bag records depth 0 or an unknown history (rosbag2 does so).
DEFAULT_DEPTH = 10
#: rosbag2 writes an infinite QoS duration as this many seconds (INT32_MAX) or more.
_INFINITE_SEC = 2147483647
#: The longest --start, --duration or --delay: the longest wait threading accepts (about 292
#: years, also the range of a bag's int64 nanosecond times).
MAX_S = threading.TIMEOUT_MAX
#: How long to wait at the end for reliable subscribers to acknowledge the last messages.
ACK_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class ReplayOptions:
    """What to play: ``rate`` (x recorded speed), bag-time window [start_s, start_s + duration_s)
    relative to the bag start, ``delay_s`` of wall time after the publishers are created.
    A number that is not finite or out of range -> ValueError naming its option."""

    run_dir: Path
    rate: float = 1.0
    loop: bool = False
    topics: tuple[str, ...] = ()
    start_s: float = 0.0
    duration_s: float | None = None
    delay_s: float = 0.0
    wait_for_subscribers: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate) and self.rate > 0):
            raise ValueError(f"--rate must be a finite number > 0, got {self.rate}")
        for flag, value, zero_ok in (("--start", self.start_s, True),
                                     ("--duration", self.duration_s, False),
                                     ("--delay", self.delay_s, True)):
            if value is not None and not ((0 <= value if zero_ok else 0 < value) and value <= MAX_S):
                raise ValueError(f"{flag} must be a number of seconds {'>=' if zero_ok else '>'} 0 "
                                 f"and <= {MAX_S:.4g}, got {value}")


def message_class(msgtype: str) -> type:
    """The Python message class of a ROS 2 type name such as ``nav_msgs/msg/Odometry``."""
    package, _, name = msgtype.rpartition("/")
    try:
        return getattr(importlib.import_module(package.replace("/", ".")), name)
    except (ImportError, AttributeError, ValueError):
        raise BagError(
            f"message type {msgtype!r} is not importable (install its Python message package)"
        ) from None


def _duration(qos_time: QosTime):
    """rclpy Duration of a recorded QoS time; 0 and rosbag2's 'infinite' both mean unset."""
    from rclpy.duration import Duration

    if qos_time.sec >= _INFINITE_SEC or (qos_time.sec == 0 and qos_time.nsec == 0):
        return Duration()
    return Duration(seconds=qos_time.sec, nanoseconds=qos_time.nsec)


def _policy(enum_cls, recorded, default):
    """The rclpy policy with the recorded policy's name; unknown/system default -> ``default``."""
    name = recorded.name
    if name in ("UNKNOWN", "SYSTEM_DEFAULT") or name not in enum_cls.__members__:
        return default
    return enum_cls[name]


def qos_profile(offered: Sequence[Qos]):
    """rclpy QoSProfile for republishing a topic recorded with the ``offered`` profiles.

    One profile (or all equal): that profile. Several different ones (several publishers):
    the one every recorded subscriber could still match, best effort if any was best effort and
    volatile if any was volatile, as rosbag2's player adapts them. None: rclpy's default
    (reliable, volatile, keep last 10).
    """
    from rclpy.qos import (
        DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy,
    )

    if not offered:
        return QoSProfile(depth=DEFAULT_DEPTH)
    first = offered[0]
    history = _policy(HistoryPolicy, first.history, HistoryPolicy.KEEP_LAST)
    depth = first.depth if first.depth > 0 else DEFAULT_DEPTH
    if history == HistoryPolicy.KEEP_ALL:
        depth = max(depth, DEFAULT_DEPTH)
    reliability = _policy(ReliabilityPolicy, first.reliability, ReliabilityPolicy.RELIABLE)
    durability = _policy(DurabilityPolicy, first.durability, DurabilityPolicy.VOLATILE)
    if any(q.reliability.name == "BEST_EFFORT" for q in offered):
        reliability = ReliabilityPolicy.BEST_EFFORT
    if any(q.durability.name == "VOLATILE" for q in offered):
        durability = DurabilityPolicy.VOLATILE
    return QoSProfile(
        history=history,
        depth=depth,
        reliability=reliability,
        durability=durability,
        deadline=_duration(first.deadline),
        lifespan=_duration(first.lifespan),
        liveliness=_policy(LivelinessPolicy, first.liveliness, LivelinessPolicy.SYSTEM_DEFAULT),
        liveliness_lease_duration=_duration(first.liveliness_lease_duration),
        avoid_ros_namespace_conventions=first.avoid_ros_namespace_conventions,
    )


def select_connections(connections: Sequence[Connection], topics: Sequence[str],
                       source: Path) -> list[Connection]:
    """The bag's connections on ``topics`` (all if empty); an unknown topic -> BagError."""
    recorded = {c.topic for c in connections}
    unknown = [t for t in topics if t not in recorded]
    if unknown:
        raise BagError(
            f"{source}: topic(s) {', '.join(unknown)} not in the bag "
            f"(recorded: {', '.join(sorted(recorded))})"
        )
    return [c for c in connections if not topics or c.topic in topics]


class _Player:
    """Publishers for the selected connections, and the paced publishing loop."""

    def __init__(self, node, connections: Sequence[Connection], stop: threading.Event) -> None:
        self._node = node
        self._stop = stop
        self.publishers = {}
        for c in connections:
            if c.topic not in self.publishers:
                self.publishers[c.topic] = node.create_publisher(
                    message_class(c.msgtype), c.topic, qos_profile(c.ext.offered_qos_profiles)
                )
        self._clock_pub = None
        if CLOCK not in self.publishers:
            from rclpy.qos import QoSProfile

            from tailsitter_sim.ros import io as ros_io

            self._clock_pub = node.create_publisher(
                ros_io.message_type(CLOCK), CLOCK, QoSProfile(depth=1))

    def wait_for_subscribers(self) -> None:
        """Block until every replayed topic has a matched subscription (or stop); the generated
        /clock is not waited for."""
        pubs = list(self.publishers.values())
        while not self._stop.is_set() and any(p.get_subscription_count() == 0 for p in pubs):
            self._stop.wait(0.05)

    def play_once(self, messages, rate: float) -> int:
        """Publish ``messages`` (connection, log ns, bytes) paced at ``rate``; return the count."""
        from tailsitter_sim.ros.io import clock_cdr

        count = 0
        first_ns = None
        last_clock_ns = None
        wall0 = time.monotonic()
        for connection, t_ns, raw in messages:
            if first_ns is None:
                first_ns = t_ns
            delay = wall0 + (t_ns - first_ns) * 1e-9 / rate - time.monotonic()
            if delay > 0 and self._stop.wait(min(delay, MAX_S)):
                break
            if self._stop.is_set():
                break
            if self._clock_pub is not None and t_ns != last_clock_ns:
                self._clock_pub.publish(clock_cdr(t_ns))
                last_clock_ns = t_ns
            self.publishers[connection.topic].publish(bytes(raw))
            count += 1
        return count

    def wait_acked(self) -> None:
        from rclpy.duration import Duration

        for pub in self.publishers.values():
            pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))


def play_window(bag_start_ns: int, options: ReplayOptions) -> tuple[int, int | None]:
    """[start, stop) in log time (ns) of ``--start`` / ``--duration`` (stop None: to the end)."""
    start_ns = bag_start_ns + round(options.start_s * 1e9)
    return start_ns, None if options.duration_s is None else start_ns + round(options.duration_s * 1e9)


def replay(options: ReplayOptions, stop: threading.Event | None = None) -> int:
    """Replay ``options.run_dir``; return the number of messages published (all loops).
    A window that holds no message of the replayed topics -> BagError naming the options and
    the recording's time span."""
    stop = stop or threading.Event()
    with open_bag(options.run_dir) as reader:
        connections = select_connections(reader.connections, options.topics, options.run_dir)
        for c in connections:
            message_class(c.msgtype)
        start_ns, stop_ns = play_window(reader.start_time, options)
        if next(iter_raw(reader, connections, start_ns, stop_ns, options.run_dir), None) is None:
            window = f"--start {options.start_s:g}" + (
                "" if options.duration_s is None else f" --duration {options.duration_s:g}")
            span = ("holds no message" if reader.message_count == 0 else
                    f"spans 0 to {(reader.end_time - reader.start_time) / NS_PER_S:g} s")
            raise BagError(f"{options.run_dir}: {window} selects no message of the replayed "
                           f"topics; the recording {span}")

        import rclpy
        from rclpy.signals import SignalHandlerOptions

        context = rclpy.Context()
        rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
        try:
            node = rclpy.create_node("tailsitter_replay", context=context)
            player = _Player(node, connections, stop)
            if options.wait_for_subscribers:
                player.wait_for_subscribers()
            if options.delay_s > 0:
                stop.wait(options.delay_s)
            total = 0
            while not stop.is_set():
                total += player.play_once(
                    iter_raw(reader, connections, start_ns, stop_ns, options.run_dir), options.rate
                )
                if not options.loop:
                    break
            player.wait_acked()
            node.destroy_node()
        finally:
            context.try_shutdown()
    return total


def parse_args(argv: Sequence[str] | None = None) -> ReplayOptions:
    parser = argparse.ArgumentParser(
        prog="python -m tailsitter_bringup.analysis.replay",
        description="Republish a rosbag2 recording on its topics with a /clock (like ros2 bag play --clock).",
    )
    parser.add_argument("run_dir", type=Path, metavar="RUN_DIR", help="bag folder (with metadata.yaml)")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", help="play again from --start until stopped")
    parser.add_argument("--topics", nargs="+", default=(), metavar="TOPIC", help="only these topics")
    parser.add_argument("--start", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds of the recording")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="play only S seconds of the recording")
    parser.add_argument("--delay", type=float, default=0.0, metavar="S",
                        help="wall seconds to wait after creating the publishers")
    parser.add_argument("--wait-for-subscribers", action="store_true",
                        help="start only when every replayed topic has a matched subscriber")
    args = parser.parse_args(argv)
    try:
        return ReplayOptions(
            run_dir=args.run_dir, rate=args.rate, loop=args.loop, topics=tuple(args.topics),
            start_s=args.start, duration_s=args.duration, delay_s=args.delay,
            wait_for_subscribers=args.wait_for_subscribers,
        )
    except ValueError as exc:
        parser.error(str(exc))


def main(argv: Sequence[str] | None = None) -> int:
    options = parse_args(argv)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    start = time.monotonic()
    try:
        count = replay(options, stop)
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    print(f"replay: published {count} messages from {options.run_dir} in "
          f"{time.monotonic() - start:.2f} s")
    return 0


if __name__ == "__main__":
    # a participant like bringup's nodes (localhost only, the project's Fast DDS profile), so a
    # newcomer such as `ros2 topic echo` finds it on its first try (docs/report.md)
    os.environ.pop("ROS_STATIC_PEERS", None)
    os.environ.update(transport_environment())
    sys.exit(main())
