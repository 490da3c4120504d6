"""The one declaration of what a flight produces at each step: name, shape, unit, producer, topic.

A :class:`Flight` step returns its values by these names; the in-process recorder
(:class:`~tailsitter_bringup.flight.flight.Recorder`) stores every declared signal a step
produced into a (N, *shape) array of the :class:`~tailsitter_bringup.flight.metrics.FlightRecord`,
and a recording is read back into the same names (``analysis.bagread.flight_record``, by the
``topic`` of each signal). Adding a signal is one :class:`Signal` here plus its producer.

Sample k of every signal belongs to state k (time t_k) and to the command answering it.
Frames and units: x13 is ``pn pe pd`` (m, NED), ``u v w`` (m/s, body FRD), ``e0..e3`` (unit
quaternion body FRD -> NED), ``p q r`` (rad/s, body FRD); commands are surfaces in rad and the
throttle 0..1.
"""
from __future__ import annotations

from dataclasses import dataclass

from tailsitter_sim.frames import GAIN_NAMES, INPUT_NAMES, STATE_NAMES, X13_NAMES
from tailsitter_sim.ros import topics


@dataclass(frozen=True)
class Signal:
    """One per-step quantity of a flight.

    ``shape`` is that of one sample (``()`` a scalar); ``labels`` name the flattened columns.
    ``per_identifier``: one signal per identifier run, stored as ``"<name>.<identifier>"``.
    ``topic``: where the ROS graph publishes it (``None``: not published), a ``{}`` template
    filled with the identifier's name for a per-identifier signal; a recording is read back
    by taking the ``labels`` columns of that topic at each step.
    """

    name: str
    shape: tuple[int, ...]
    labels: tuple[str, ...]
    unit: str
    producer: str  # plant | identifier | controller
    topic: str | None
    description: str
    per_identifier: bool = False

    def topic_of(self, identifier: str | None = None) -> str | None:
        """The topic of this signal (of ``identifier``'s, for a per-identifier one)."""
        return self.topic.format(identifier) if self.per_identifier and self.topic else self.topic

    def key(self, identifier: str | None = None) -> str:
        """The record key: the name, or ``name.identifier`` for a per-identifier signal."""
        return f"{self.name}.{identifier}" if self.per_identifier else self.name


_GAIN_LABELS = tuple(f"{c}.{g}" for c in INPUT_NAMES for g in GAIN_NAMES)

SIGNALS: dict[str, Signal] = {s.name: s for s in (
    Signal("t", (), ("t",), "s", "plant", topics.CLOCK, "sim time t_k of state k"),
    Signal("x_true", (13,), X13_NAMES, "x13", "plant", topics.STATE, "true state x13 at t_k"),
    Signal("x_meas", (13,), X13_NAMES, "x13", "plant", topics.STATE_MEASURED,
           "measured state x13 the loop sees (sensor noise; the true state without it)"),
    Signal("Va", (), ("Va",), "m/s", "plant", topics.AIR_DATA,  # x of air_data
           "true airspeed relative to the wind and gusts (the metrics' airspeed)"),
    Signal("commands", (4,), INPUT_NAMES, "rad, throttle 0..1", "controller", topics.ACTUATORS,
           "u(k): delta_a delta_e delta_t delta_r answering state k"),
    Signal("reference", (13,), X13_NAMES, "x13", "controller", topics.REFERENCE,
           "what the controller tracks at t_k (velocity in the measured body axes, rates 0)"),
    Signal("gains", (4, 3), _GAIN_LABELS, "per-sample gains of eq 32", "controller", topics.AWPID_GAINS,
           "kp ki kd of each channel used for u(k)"),
    Signal("wind_estimate", (3,), ("x", "y", "z"), "m/s, NED", "controller", topics.WIND_ESTIMATE,
           "the controller's wind estimate at t_k (where the air moves to; tailsitter_awpid.wind)"),
    Signal("estimates", (12,), STATE_NAMES, "y12", "identifier", topics.IDENTIFIER_ESTIMATE,
           "each identifier's a-priori estimate y_hat(k)", per_identifier=True),
)}
