"""Domain reservation (a held domain is never handed out again until it is released) and the
nodes' environment (localhost-only traffic with the project's profile or the user's own)."""
import pytest

from tailsitter_bringup.graph.domain import (FASTDDS_PROFILE, graph_environment, reserve_domain,
                                              runs_project_profile)

RANGE = dict(first=225, last=226)  # outside bringup's 1..100 and the test runs' 120..219


def test_reserved_domains_are_distinct_until_released():
    a = reserve_domain(**RANGE)
    b = reserve_domain(**RANGE)
    try:
        assert {a.domain_id, b.domain_id} == {225, 226}
        with pytest.raises(ValueError, match="no free ROS domain in 225..226"):
            reserve_domain(**RANGE)
        a.release()
        again = reserve_domain(**RANGE)
        assert again.domain_id == a.domain_id
        again.release()
    finally:
        a.release()
        b.release()


def test_a_requested_domain_outside_the_dds_range_is_named():
    with pytest.raises(ValueError, match="--domain-id 300"):
        reserve_domain(300)


def test_graph_environment_runs_the_project_profile_as_it_is():
    env = graph_environment(7, {"ROS_STATIC_PEERS": "192.0.2.9", "PATH": "/bin"})
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == FASTDDS_PROFILE
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"  # the profile is localhost only
    assert env["ROS_DOMAIN_ID"] == "7" and "ROS_STATIC_PEERS" not in env
    assert runs_project_profile(env)


def test_graph_environment_keeps_a_users_profile_on_localhost(tmp_path):
    mine = str(tmp_path / "mine.xml")
    env = graph_environment(7, {"FASTDDS_DEFAULT_PROFILES_FILE": mine,
                                "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == mine
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert not runs_project_profile(env)
