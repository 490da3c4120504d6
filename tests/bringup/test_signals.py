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
