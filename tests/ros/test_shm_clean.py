"""A SIGKILLed node's Fast DDS shared memory is removed when its graph is stopped."""
import os
import re
import signal
from pathlib import Path

import pytest
from ros_harness import DOMAIN_ID, wait_until

from tailsitter_bringup.graph.domain import graph_environment
from tailsitter_bringup.graph.processes import NodeProcess, stop_all

SHM = Path("/dev/shm")
SEGMENT = re.compile(r"^fastdds_[0-9a-z]{16}$")  # a participant's segment; "<name>_el" its lock

pytestmark = [pytest.mark.ros, pytest.mark.skipif(not SHM.is_dir(), reason="no /dev/shm")]


def _segments() -> set[str]:
    return {p.name for p in SHM.iterdir() if SEGMENT.match(p.name)}


def _mapped_by(pid: int) -> set[str]:
    """The participant segments process ``pid`` maps (not another process's that appeared
    meanwhile: other graphs may run on the machine)."""
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return set()
    return {name for name in re.findall(r"/dev/shm/(fastdds_[0-9a-z]{16})\b", maps)}


def test_stop_all_removes_the_segments_of_a_sigkilled_node(tmp_path):
    # the bare ring's sim waiting for a wnn_id that never comes: alive, its segments mapped
    node = NodeProcess("sim", "tailsitter_bringup.graph.graph_bench",
                       ["-p", "graph_nodes:=[sim,wnn_id]", "-p", "use_sim_time:=true"],
                       env=graph_environment(DOMAIN_ID), log_dir=tmp_path, args=["--role", "sim"])
    try:
        mine = wait_until(lambda: _mapped_by(node.pid) & _segments(), 30, "the node's shared-memory segment")
        os.kill(node.pid, signal.SIGKILL)
        assert node.wait(5)
        assert mine <= _segments()  # what a SIGKILL leaves behind
    finally:
        stop_all([node])
    assert not mine & _segments(), node.output_tail()
    assert not [name for name in mine if (SHM / f"{name}_el").exists()]
