"""Recover a bag whose recorder was killed: ``python -m tailsitter_bringup.recover RUN_DIR``.

A recorder killed with SIGKILL leaves an MCAP file without summary or footer and no
``metadata.yaml``. Every chunk it flushed is complete and CRC-checked, so this tool streams the
file up to the first incomplete or corrupt record, rewrites those messages (schemas and
channel metadata unchanged) into a fresh MCAP and writes ``metadata.yaml``. The damaged file
is kept beside it as ``<name>.mcap.truncated``. Exit 0 on success, 2 when RUN_DIR holds no
MCAP file or nothing recoverable.
"""
from __future__ import annotations

import argparse
import struct
import sys
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from tailsitter_bringup.bag import DEFAULT_CHUNK_SIZE, METADATA_FILE, BagWriter


def _readable_records(path: Path):
    """Schemas, channels and messages of ``path`` up to the first damaged record."""
    with open(path, "rb") as stream:
        reader = StreamReader(stream, validate_crcs=True)
        try:
            yield from reader.records
        except (McapError, EOFError, ValueError, OSError, IndexError, struct.error):
            return  # truncated or torn record: everything before it was yielded


def recover(run_dir: str | Path) -> dict[str, int]:
    """Rebuild ``run_dir`` into a valid bag; return the recovered message count per topic."""
    run_dir = Path(run_dir)
    mcaps = sorted(run_dir.glob("*.mcap"))
    if len(mcaps) != 1:
        raise FileNotFoundError(f"{run_dir}: expected one .mcap file, found {len(mcaps)}")
    damaged = mcaps[0].with_suffix(".mcap.truncated")
    mcaps[0].replace(damaged)
    (run_dir / METADATA_FILE).unlink(missing_ok=True)

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    writer = BagWriter(run_dir, (), chunk_size=DEFAULT_CHUNK_SIZE)
    try:
        for record in _readable_records(damaged):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel) and record.id not in channels:
                channels[record.id] = record
                schema = schemas[record.schema_id]
                writer.add_channel(record.topic, schema.name,
                                   yaml.safe_load(record.metadata.get("offered_qos_profiles", "[]")),
                                   record.metadata.get("topic_type_hash", ""))
            elif isinstance(record, Message) and record.channel_id in channels:
                writer.write(channels[record.channel_id].topic, record.data, record.log_time)
    finally:
        writer.close()
    return {t.name: t.message_count for t in writer.summary.topics}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tailsitter_bringup.recover",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", help="bag folder whose .mcap was left unfinished")
    args = parser.parse_args(argv)
    try:
        counts = recover(args.run_dir)
    except (FileNotFoundError, KeyError) as exc:
        print(f"recover: {exc}", file=sys.stderr)
        return 2
    total = sum(counts.values())
    print(f"recovered {total} messages on {len(counts)} topics into {args.run_dir}")
    for name, count in counts.items():
        print(f"  {name}: {count}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
