"""The flight's signal table agrees with the topic table the nodes publish by."""
from tailsitter_bringup.flight.signals import SIGNALS
from tailsitter_sim.ros import topics


def test_every_published_signal_is_columns_of_its_topic():
    """A signal with a topic is read back from that topic's declared columns, so its labels
    must be columns of the row and count one per value of a sample."""
    for signal in SIGNALS.values():
        if signal.topic is None:
            continue
        for name in (topics.IDENTIFIER_NAMES if signal.per_identifier else (None,)):
            row = topics.topic(signal.topic_of(name))
            size = 1
            for n in signal.shape:
                size *= n
            assert len(signal.labels) == size, signal.name
            if row.name != topics.CLOCK:  # t is the stamp itself
                assert set(signal.labels) <= set(row.labels), (signal.name, row.labels)


def test_recorder_stores_a_signal_from_the_first_step_that_produces_it():
    """The Recorder resolves its keys at the first step; a signal that step did not produce
    (no reference yet) is stored from the step that does, and one never produced is absent."""
    from types import SimpleNamespace

    import numpy as np
    from tailsitter_bringup.flight.flight import Recorder, Step

    flight = SimpleNamespace(steps=3, identifiers=SimpleNamespace(counters=lambda: {}))
    recorder = Recorder()
    for k in range(3):
        output = SimpleNamespace(command=np.full(4, k), reference=None if k == 0 else np.full(13, k),
                                 gains=None, events=())
        step = Step(k, 0.1 * k, np.zeros(13), np.ones(13), np.zeros(3), 7.0 + k,
                    {"wnn": SimpleNamespace(y_hat=np.full(12, k))}, output, [(0.1 * k, f"e{k}")])
        recorder.after_step(flight, step)
    record = recorder.record(flight)
    assert record.commands[:, 0].tolist() == [0, 1, 2] and record.Va.tolist() == [7.0, 8.0, 9.0]
    assert record.reference[1:, 0].tolist() == [1, 2]  # row 0: never written
    assert record.gains is None and record.wind_estimate is None
    assert record.estimates["wnn"][:, 0].tolist() == [0, 1, 2]
    assert record.events == [(0.0, "e0"), (0.1, "e1"), (0.2, "e2")]
