"""Read rosbag2 MCAP recordings (a run folder) without ROS, through the ``rosbags`` package.

Two layers:

- ``open_bag`` / ``BagError``: open any rosbag2 bag directory with a clear error naming it.
  Shared by ``replay`` (raw CDR bytes) and ``report`` (arrays).
- ``read_run``: the project's recorded topics (DESIGN.md section 4 plus
  ``/tailsitter/state/measured``) as numpy arrays on the sim clock. This module is the one place
  that turns *rosbags* message objects into arrays; the live nodes use
  ``tailsitter_sim.ros_io`` for rclpy message objects.

Times are seconds of sim time. Stamped messages use their ``header.stamp``; unstamped ones
(``events``, the gains and the WNN arrays) use the recorded log time mapped through the recorded
``/clock`` (the last clock value received at or before the log time), so that a recorder that
logs with wall time still lines up with the stamps.
"""
from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator
from pathlib import Path

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

#: Errors the rosbags readers raise on a missing, unreadable or corrupt bag.
_READ_ERRORS = (AnyReaderError, ReaderError, SerdeError, OSError, ValueError, KeyError, EOFError)


class BagError(Exception):
    """A run folder or bag that cannot be read; the message names the path and the reason."""


@contextlib.contextmanager
def open_bag(run_dir: str | Path) -> Iterator[AnyReader]:
    """Open the rosbag2 bag in ``run_dir`` (the folder with ``metadata.yaml``) for reading.

    Message definitions are taken from the bag itself, falling back to the ROS 2 Kilted
    standard types. Raises ``BagError`` naming ``run_dir`` if it is missing or not a bag.
    """
    path = Path(run_dir)
    if not path.is_dir():
        raise BagError(f"{path}: no such run folder (expected a rosbag2 bag directory)")
    if not (path / "metadata.yaml").is_file():
        raise BagError(f"{path}: not a rosbag2 bag (no metadata.yaml)")
    reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_KILTED))
    try:
        reader.open()
    except _READ_ERRORS as exc:
        raise BagError(f"{path}: cannot open bag: {exc}") from None
    try:
        yield reader
    finally:
        reader.close()


def iter_raw(
    reader: AnyReader, connections: Iterable[Connection], start_ns: int | None = None,
    stop_ns: int | None = None, source: str | Path = "bag",
) -> Iterator[tuple[Connection, int, bytes]]:
    """Yield (connection, log time in ns, CDR bytes) in log-time order; corrupt data -> BagError."""
    messages = reader.messages(connections=list(connections), start=start_ns, stop=stop_ns)
    while True:
        try:
            item = next(messages)
        except StopIteration:
            return
        except _READ_ERRORS as exc:
            raise BagError(f"{source}: corrupt bag data: {exc}") from None
        yield item
