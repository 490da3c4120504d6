"""A probe participant: how long a newcomer on the graph's domain takes to see the whole graph.

``python -m tailsitter_bringup.graph.probe --domain-id N [--tries K] [--period S] [--timeout S] [--subscribe S]``

Each try (one every ``--period`` seconds, or each right after the last) joins the domain as a
fresh participant (its own rclpy context: what
``ros2 node list --no-daemon`` or a user's own node is), then polls rclpy's graph API (what
``ros2 node list`` and ``ros2 topic info`` read) until it sees the four nodes once each and
every topic of the topic table with its type, its publisher nodes and its subscriber nodes
(:func:`expected_graph`; endpoints of other nodes, such as other probes, are left out). With
``--subscribe S`` it then takes the state for S wall seconds, as ``ros2 topic hz`` would, and
leaves. Each try prints one JSON line:

``{"seen_s": ..., "nodes_s": ..., "init_s": ..., "missing": [...], "states": n}``

``seen_s``: wall s from creating the participant until the whole graph was visible (None
when it was not within ``--timeout``; ``missing`` then names what was not); ``nodes_s``:
until the four nodes were; ``init_s``: creating the participant and its node; ``states``:
state messages taken. Exit 0 when every try saw the whole graph, 1 when one did not, 2 on
bad arguments. The discovery settings are the caller's environment
(ROS_AUTOMATIC_DISCOVERY_RANGE, FASTDDS_DEFAULT_PROFILES_FILE); only the domain is set here.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

from tailsitter_sim.ros import topics

POLL_S = 0.01


def expected_graph() -> dict[str, tuple[list[str], list[str], list[str]]]:
    """``{topic: ([type], sorted publisher nodes, sorted subscriber nodes)}`` of the table, as
    rclpy's graph API reports a running graph (the recorder subscribes ``/clock`` twice: for
    the recording and as its sim-time source)."""
    return {row.name: ([row.type], sorted(row.publishers), sorted(
        row.subscribers + ((topics.RECORDER,) if row.name == topics.CLOCK else ())))
        for row in topics.TOPICS}


def observed_graph(node) -> dict[str, tuple[list[str] | None, list[str], list[str]]]:
    """The same view of what an rclpy ``node`` sees now, for every table topic, counting only
    the graph's own nodes' endpoints (observers, probes and ros2 CLI nodes are left out)."""
    ours = set(topics.GRAPH_NODES)
    types = dict(node.get_topic_names_and_types())

    def of_graph(infos) -> list[str]:
        return sorted(i.node_name for i in infos if i.node_name in ours)

    return {row.name: (types.get(row.name),
                       of_graph(node.get_publishers_info_by_topic(row.name)),
                       of_graph(node.get_subscriptions_info_by_topic(row.name)))
            for row in topics.TOPICS}


def missing_nodes(node) -> list[str]:
    """``["nodes [...]"]`` naming the graph nodes the rclpy ``node`` sees, unless it sees each
    of the four exactly once; else ``[]``."""
    names = sorted(name for name, _ in node.get_node_names_and_namespaces()
                   if name in topics.GRAPH_NODES)
    return [] if names == sorted(topics.GRAPH_NODES) else [f"nodes {names}"]


def graph_differences(node) -> list[str]:
    """What the rclpy ``node`` does not (yet) see of the graph: the four nodes, and every
    table topic with its type and the graph's publishers and subscribers."""
    seen, expected = observed_graph(node), expected_graph()
    return missing_nodes(node) + [f"{name} {seen[name]}" for name in expected
                                  if seen[name] != expected[name]]


def _take_states(context, node, seconds: float) -> int:
    """Subscribe to the state with the table's QoS, spin ``seconds`` of wall time, count."""
    from rclpy.executors import SingleThreadedExecutor

    from tailsitter_sim.ros.io import message_type, qos_profile
    count = [0]
    node.create_subscription(message_type(topics.STATE), topics.STATE,
                             lambda _msg: count.__setitem__(0, count[0] + 1),
                             qos_profile(topics.topic(topics.STATE).qos))
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=max(0.0, end - time.monotonic()))
    executor.shutdown()
    return count[0]


def probe(domain_id: int, timeout_s: float = 5.0, subscribe_s: float = 0.0) -> dict:
    """One try: join ``domain_id``, time the discovery of the whole graph, optionally take
    the state for ``subscribe_s``, leave. The result as described in the module docstring."""
    import rclpy

    start = time.monotonic()
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    result = {"seen_s": None, "nodes_s": None, "missing": [], "states": 0}
    try:
        node = rclpy.create_node(f"graph_probe_{os.getpid()}", context=context)
        result["init_s"] = time.monotonic() - start
        while True:
            now = time.monotonic()
            if result["nodes_s"] is None and not missing_nodes(node):
                result["nodes_s"] = now - start
            missing = graph_differences(node)
            if not missing:
                result["seen_s"] = now - start
                break
            if now - start > timeout_s:
                result["missing"] = missing
                break
            time.sleep(POLL_S)
        if subscribe_s > 0:
            result["states"] = _take_states(context, node, subscribe_s)
        node.destroy_node()
    finally:
        context.shutdown()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain-id", type=int, required=True, metavar="N")
    parser.add_argument("--tries", type=int, default=1, metavar="K",
                        help="K fresh participants, one after the other (default 1)")
    parser.add_argument("--period", type=float, default=0.0, metavar="S",
                        help="start a try every S wall seconds (default 0: each after the last)")
    parser.add_argument("--timeout", type=float, default=5.0, metavar="S",
                        help="a try gives up after S wall seconds (default 5)")
    parser.add_argument("--subscribe", type=float, default=0.0, metavar="S",
                        help="then take the state topic for S wall seconds (default 0: leave)")
    args = parser.parse_args(argv)
    if not 0 <= args.domain_id <= 232:
        parser.error(f"--domain-id {args.domain_id}: must be in 0..232")
    if args.tries < 1:
        parser.error(f"--tries {args.tries}: must be at least 1")
    all_seen = True
    start = time.monotonic()
    for k in range(args.tries):
        time.sleep(max(0.0, start + k * args.period - time.monotonic()))
        result = probe(args.domain_id, args.timeout, args.subscribe)
        print(json.dumps(result), flush=True)
        all_seen &= result["seen_s"] is not None
    return 0 if all_seen else 1


if __name__ == "__main__":
    sys.exit(main())
