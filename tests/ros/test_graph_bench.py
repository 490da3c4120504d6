"""The graph benchmark's CPU accounting, and that the bare ring completes (its rates are benchmarks, not tests)."""
import pytest

from tailsitter_bringup.graph.graph_bench import _cpu_per_step, _split


def test_cpu_per_step_is_each_process_between_first_and_last_sample():
    samples = [(100, {"sim": 1.0, "recorder": 2.0}), (150, {"sim": 1.2, "recorder": 2.1}),
               (300, {"sim": 1.6, "recorder": 2.5})]
    per_step = _cpu_per_step(samples)
    assert per_step == pytest.approx({"sim": 0.003, "recorder": 0.0025})
    assert _split(per_step) == "5500 us (sim 3000, recorder 2500)"


@pytest.mark.parametrize("samples", [[], [(100, {"sim": 1.0})],
                                     [(100, {"sim": 1.0}), (100, {"sim": 1.5})]])
def test_cpu_per_step_needs_two_samples_apart(samples):
    with pytest.raises(RuntimeError, match="two progress lines"):
        _cpu_per_step(samples)


def test_the_bare_ring_flies_its_steps(tmp_path):
    """The ring's null cores give the nodes every output they publish (the ring once stopped
    at its first step when awpid came to publish a wind estimate the null output lacked, and
    the bench printed 0 steps/s). Not a timing: only that the ring completes."""
    from tailsitter_bringup.graph.graph_bench import bare_ring

    assert bare_ring(20, timeout_s=60.0, log_dir=tmp_path) > 0.0
