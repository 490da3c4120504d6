"""The one signal table: checked when declared, and a signal added by one declaration plus its
producer reaches the in-process record, the topic table, a recording and bagread."""
from types import SimpleNamespace

import numpy as np
import pytest
from tailsitter_bringup.flight.config import load_phase
from tailsitter_bringup.flight.flight import Flight, Hook, Recorder, Step
from tailsitter_sim.frames import rotation_body_to_ned
from tailsitter_sim.ros import topics
from tailsitter_sim.signals import (
    BODY_FRAME, RECORDED, RECORDER, SIGNALS, SIM, Publication, Signal, recorded, table,
)

_VECTOR3, _ARRAY = "geometry_msgs/msg/Vector3Stamped", "std_msgs/msg/Float64MultiArray"


def test_the_topic_table_is_the_signals_publications():
    """Every published signal is one topic row (one per identifier), laid out by its axes."""
    published = [s for s in SIGNALS.values() if s.publication is not None]
    assert len(topics.TOPICS) == sum(len(topics.IDENTIFIER_NAMES) if s.per_identifier else 1
                                     for s in published)
    for row in topics.TOPICS:
        signal = SIGNALS[row.signal]
        assert row.axes == signal.axes and row.type == signal.publication.type
    assert topics.topic(topics.AIR_DATA).labels == ("Va", "alpha", "beta")
    assert RECORDED["Va"].record_labels == ("Va",) and RECORDED["Va"].record_shape == ()
    assert RECORDED["gains"].record_shape == (4, 3)


@pytest.mark.parametrize("bad, why", [
    ((Signal("x_true", "m", (), "again"),), "declared twice"),
    ((Signal("y", "m", (("y", ("a", "b")),), "a column", record="c"),), "record column"),
    ((Signal("y", "m", (("i", ("a",)), ("j", ("b",)), ("k", ("c",))), "three axes"),), "at most two"),
    ((Signal("y", "m", (), "t's record name", record="t"),), "record name"),
    ((Signal("y", "1", (), "no {}", Publication("/tailsitter/y", _ARRAY, (SIM,), ()),
             per_identifier=True),), "per-identifier"),
    ((Signal("y", "1", (("y", ("a",)),), "an array without a stamp",
             Publication("/tailsitter/y", _ARRAY, (SIM,), ())),), "stamped_with"),
    ((Signal("y", "1", (("y", ("a",)),), "another node's stamps",
             Publication("/tailsitter/y", _ARRAY, (SIM,), (), stamped_with=topics.REFERENCE)),),
     "stamped_with"),
    ((Signal("y", "1", (), "a taken topic", Publication(topics.STATE, _VECTOR3, (SIM,), ())),), "taken"),
])
def test_a_bad_declaration_is_named(bad, why):
    with pytest.raises(ValueError, match=why):
        table(*SIGNALS.values(), *bad)


def test_recorder_stores_a_signal_from_the_first_step_that_produces_it():
    """The Recorder resolves its keys at the first step; a signal that step did not produce
    (no reference yet) is stored from the step that does, and one never produced is absent."""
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


# ---- adding a signal: one declaration plus its producer ----------------------------------------

NEW_SIGNALS = {
    # a stamped type: logged at its own stamp
    "down_in_body": Signal("down_in_body", "1", (("down", ("x", "y", "z")),),
                           "the NED down direction in body axes at t_k (a test's signal)",
                           Publication("/tailsitter/test/down_in_body", _VECTOR3, (SIM,), (RECORDER,),
                                       frame_id=BODY_FRAME), record=True),
    # an unstamped array: read back with the stamps of the state the sim publishes with it
    "attitude_matrix": Signal("attitude_matrix", "1", (("ned", ("n", "e", "d")), ("body", ("x", "y", "z"))),
                              "R(e), body FRD -> NED, at t_k (a test's signal)",
                              Publication("/tailsitter/test/attitude_matrix", _ARRAY, (SIM,), (RECORDER,),
                                          stamped_with=topics.STATE), record=True),
}


class AttitudeProducer(Hook):
    """The producer of the test's signals: a hook that sets their values in each step."""

    def before_plant(self, flight, step):
        rotation = rotation_body_to_ned(step.x_true[6:10])
        step.put("down_in_body", rotation.T @ np.array([0.0, 0.0, 1.0]))
        step.put("attitude_matrix", rotation)


def _write_recording(path, record, signals, rate_hz):
    """The recording of an in-process flight: each step, every published signal the record
    holds whole, encoded as its topic row declares (``ros_io.encode``, the nodes' publishing)
    and logged at its stamp by the recorder's bag writer."""
    pytest.importorskip("rclpy")
    from tailsitter_bringup.graph.bag import BagWriter
    from tailsitter_sim.ros import io as ros_io

    rows = {row.name: row for row in topics.rows(signals)}
    keys = {(s.key(i), s.topic(i)) for s in recorded(signals).values() if s.record is True
            for i in (topics.IDENTIFIER_NAMES if s.per_identifier else (None,)) if s.publication}
    keys = [(key, topic) for key, topic in sorted(keys, key=lambda kt: list(rows).index(kt[1]))
            if key in record.signals]
    with BagWriter(path, list(rows.values())) as writer:
        for k in range(record.steps):
            t_ns = ros_io.stamp_of_step(k, rate_hz)
            for key, topic in keys:
                value = None if key == "t" else record.signals[key][k]
                writer.write(topic, ros_io.encode(rows[topic], value, t_ns), t_ns)
    return path


@pytest.mark.parametrize("name", NEW_SIGNALS)
def test_a_signal_added_by_one_declaration_reaches_the_record_and_the_recording(tmp_path, name):
    """One row more in the signal table (here a table extended by the test), its producer a
    hook: the in-process record has it, the topic table has its row, and bagread reads it back
    from a recording of the flight, exactly, with nothing else told about it."""
    from tailsitter_bringup.analysis.bagread import flight_record, read_run

    signals = table(*SIGNALS.values(), NEW_SIGNALS[name])
    cfg = load_phase("cruise", overrides={"duration_s": 0.5})
    recorder = Recorder(recorded(signals))
    flight = Flight(cfg, 0, (AttitudeProducer(), recorder))
    while not flight.done:
        flight.step()
    record = recorder.record(flight)
    values = getattr(record, name)
    rotations = np.array([rotation_body_to_ned(x[6:10]) for x in record.x_true])
    expected = rotations[:, 2, :] if name == "down_in_body" else rotations  # R^T e_d = row d of R
    assert values.shape == (flight.steps, *NEW_SIGNALS[name].record_shape)
    np.testing.assert_allclose(values, expected, rtol=0, atol=1e-15)
    assert NEW_SIGNALS[name].topic() in {row.name for row in topics.rows(signals)}
    assert NEW_SIGNALS[name].topic() not in topics.BY_NAME  # the shipped table is untouched

    bag = _write_recording(tmp_path / "run", record, signals, cfg.sim.rate_hz)
    run = read_run(bag, progress=False, signals=signals)
    series = run.series[NEW_SIGNALS[name].topic()]
    assert series.labels == NEW_SIGNALS[name].labels
    assert np.array_equal(series.t_ns, run.state.t_ns)
    back = flight_record(run)
    assert np.array_equal(getattr(back, name), values), "float64 end to end: exact"
    assert np.array_equal(back.commands, record.commands) and np.array_equal(back.x_true, record.x_true)
    assert np.array_equal(back.estimates["rls"], record.estimates["rls"])
    assert np.array_equal(back.gains, record.gains)
    assert name not in flight_record(read_run(bag, progress=False)).signals  # the shipped table's reader
