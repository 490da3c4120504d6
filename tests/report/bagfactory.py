"""Small rosbag2 MCAP bags written with ``rosbags`` for the replay and report tests.

The bags use only standard types, CDR through rosbags' Kilted typestore and the MCAP storage
plugin, i.e. the same layout as the project's recorder and ``ros2 bag record -s mcap``.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_KILTED)
INFINITE = QosTime(2147483647, 4294967295)


def qos(reliability: str = "RELIABLE", durability: str = "VOLATILE", depth: int = 10) -> Qos:
    """A recorded QoS profile as rosbag2 writes it (infinite deadline/lifespan/lease)."""
    return Qos(
        QosHistory.KEEP_LAST, depth, QosReliability[reliability], QosDurability[durability],
        INFINITE, INFINITE, QosLiveliness.AUTOMATIC, INFINITE, False,
    )


@dataclass(frozen=True)
class Recorded:
    """One message to write: topic, log time (ns) and a rosbags message object."""

    topic: str
    t_ns: int
    msg: object


def msg(typename: str, **fields):
    """A rosbags message object of a standard type."""
    return TYPESTORE.types[typename](**fields)


def header(t_ns: int, frame_id: str = "map_ned"):
    sec, nanosec = divmod(t_ns, 1_000_000_000)
    return msg("std_msgs/msg/Header", stamp=msg("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec),
               frame_id=frame_id)


def write_bag(path: Path, topics: dict[str, tuple[str, Qos]], messages: Sequence[Recorded]) -> Path:
    """Write a rosbag2 MCAP bag at ``path``: ``topics`` maps name -> (type, recorded QoS)."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {
            name: writer.add_connection(name, typ, typestore=TYPESTORE, offered_qos_profiles=[q])
            for name, (typ, q) in topics.items()
        }
        for m in sorted(messages, key=lambda m: m.t_ns):
            writer.write(conns[m.topic], m.t_ns, TYPESTORE.serialize_cdr(m.msg, topics[m.topic][0]))
    return path


