"""The nodes' transport: the project's profile keeps every socket on the loopback interface and
maps no shared memory; with a profile of the user's own (bringup runs it with LOCALHOST
discovery, which adds rmw_fastrtps's shared-memory transport) a SIGKILLed node's segments are
removed when its graph is stopped."""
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
    return set(re.findall(r"/dev/shm/(fastdds_[0-9a-z]{16})\b", maps))


USER_PROFILE = """<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns="http://www.eprosima.com"><profiles>
  <participant profile_name="mine" is_default_profile="true"><rtps/></participant>
</profiles></dds>
"""


def test_stop_all_removes_the_segments_of_a_sigkilled_node(tmp_path):
    profile = tmp_path / "my_profile.xml"
    profile.write_text(USER_PROFILE)
    env = graph_environment(DOMAIN_ID, {**os.environ, "FASTDDS_DEFAULT_PROFILES_FILE": str(profile)})
    # the bare ring's sim waiting for a wnn_id that never comes: alive, its segments mapped
    node = NodeProcess("sim", "tailsitter_bringup.graph.graph_bench",
                       ["-p", "graph_nodes:=[sim,wnn_id]", "-p", "use_sim_time:=true"],
                       env=env, log_dir=tmp_path, args=["--role", "sim"])
    assert node.shared_memory
    try:
        mine = wait_until(lambda: _mapped_by(node.pid) & _segments(), 30, "the node's shared-memory segment")
        os.kill(node.pid, signal.SIGKILL)
        assert node.wait(5)
        assert mine <= _segments()  # what a SIGKILL leaves behind
    finally:
        stop_all([node])
    assert not mine & _segments(), node.output_tail()
    assert not [name for name in mine if (SHM / f"{name}_el").exists()]



def _udp_addresses(pid: int) -> list[str]:
    """Local IPv4 addresses of the UDP sockets process ``pid`` holds (/proc/net/udp)."""
    inodes = {os.readlink(f"/proc/{pid}/fd/{fd}")[len("socket:["):-1]
              for fd in os.listdir(f"/proc/{pid}/fd")
              if os.readlink(f"/proc/{pid}/fd/{fd}").startswith("socket:[")}
    addresses = []
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        fields = line.split()
        if fields[9] in inodes:
            address = bytes.fromhex(fields[1].split(":")[0])[::-1]  # little-endian hex
            addresses.append(".".join(str(b) for b in address))
    return addresses


def test_the_project_profile_binds_loopback_only_and_maps_no_shared_memory(tmp_path, observer):
    node = NodeProcess("sim", "tailsitter_bringup.graph.graph_bench",
                       ["-p", "graph_nodes:=[sim,wnn_id]", "-p", "use_sim_time:=true"],
                       env=graph_environment(DOMAIN_ID), log_dir=tmp_path, args=["--role", "sim"])
    try:
        assert not node.shared_memory
        wait_until(lambda: "sim" in observer.get_node_names(), 30, "the node on the domain")
        addresses = _udp_addresses(node.pid)
        mapped = [line for line in Path(f"/proc/{node.pid}/maps").read_text().splitlines()
                  if "/dev/shm/fastdds" in line or "/dev/shm/sem.fastdds" in line]
    finally:
        stop_all([node])
    assert addresses and set(addresses) == {"127.0.0.1"}
    assert mapped == []
