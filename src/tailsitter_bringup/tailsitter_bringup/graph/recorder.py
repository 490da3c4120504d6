"""The recorder node: every table topic, serialized bytes as they arrive, into a rosbag2 bag.

``ros2 run tailsitter_bringup recorder --ros-args -p output_dir:=runs/x -p use_sim_time:=true``

Raw subscriptions (no deserialization) with the table's QoS, whose keep-last 5000 holds the
backlog while the recorder, outside the lockstep chain, catches up on a loaded machine
(``topics.DATA_QOS``). Bag timestamps are sim time:
a stamped message (header first, and ``/clock``) is logged at its own stamp, read straight
from the CDR bytes; an unstamped one (arrays, events) at the latest sim time seen. So the
recording is the same whichever order the topics reach the recorder. The chunk in progress
is flushed every ``flush_period_s`` of wall time (and whenever it exceeds ``chunk_size``),
which bounds what a SIGKILL loses; SIGINT/SIGTERM drain the queues and close the bag.
"""
from __future__ import annotations

import sys
import time

from tailsitter_sim.ros import topics
from tailsitter_sim.ros.io import GraphNode, cdr_stamp_ns, run, steady_clock

from .bag import DEFAULT_CHUNK_SIZE, BagWriter

DRAIN_IDLE_S = 0.3


class Recorder(GraphNode):
    def __init__(self) -> None:
        super().__init__(topics.RECORDER)
        output_dir = self.param("output_dir", "")
        if not output_dir:
            raise ValueError("parameter output_dir (the bag folder) is required")
        chunk_size = self.param("chunk_size", DEFAULT_CHUNK_SIZE)
        flush_period_s = self.param("flush_period_s", 0.5)
        rows = topics.TOPICS
        try:
            self.writer = BagWriter(output_dir, rows, chunk_size=chunk_size)
        except FileExistsError as exc:
            raise ValueError(f"parameter output_dir: {exc}") from None
        self.latest_ns = 0
        self.received = 0
        for row in rows:
            self.subscription(row.name, self._callback(row), raw=True)
        self.create_timer(flush_period_s, self.writer.flush, clock=steady_clock())
        self.declare_read_only()
        self.start_ready_check()

    def _callback(self, row: topics.Topic):
        name = row.name
        if row.stamped:
            def on_stamped(cdr: bytes) -> None:
                t_ns = cdr_stamp_ns(cdr)
                if t_ns > self.latest_ns:
                    self.latest_ns = t_ns
                self.writer.write(name, cdr, t_ns)
                self.received += 1
            return on_stamped

        def on_unstamped(cdr: bytes) -> None:
            self.writer.write(name, cdr, self.latest_ns)
            self.received += 1
        return on_unstamped

    def finish(self, executor) -> None:
        """Take what is still queued (until DRAIN_IDLE_S without a message, or SIGTERM),
        close the bag."""
        try:
            last, idle_since = -1, time.monotonic()
            while time.monotonic() - idle_since < DRAIN_IDLE_S and not self.hurry:
                executor.spin_once(timeout_sec=0.05)
                if self.received != last:
                    last, idle_since = self.received, time.monotonic()
        finally:
            self.writer.close()
            print(f"recorder: {self.received} messages in {self.writer.bag_dir}", flush=True)


def main(args: list[str] | None = None) -> int:
    return run(Recorder, args)


if __name__ == "__main__":
    sys.exit(main())
