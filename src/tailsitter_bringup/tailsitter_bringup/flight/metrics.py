"""Success criteria, RMS tables and metrics.json, computed from per-step arrays only.

:func:`compute_metrics` is a pure function of a :class:`FlightRecord` (what a run produced at
each step: time, true and measured x13, the controller's reference, commands, the
identifiers' estimates, the true airspeed and the events) and the phase's criteria, so the
in-process runner and the ROS graph (from its recording) compute the same numbers.

Conventions: h = -pd (m); tilt = angle of body x from the upward vertical (deg); the ground is
pd = 0 (the vehicle stands on its tail), so contact is h <= ``CONTACT_ALTITUDE_M``; attitude
tracking errors are the body-axis components of the quaternion error between the true and
the reference attitude, reported under the paper's names phi, theta, psi.
"""
from __future__ import annotations

import json
import math
from functools import cached_property
from pathlib import Path
from typing import Callable

import numpy as np
from tailsitter_awpid.attitude import attitude_errors as quaternion_errors
from tailsitter_awpid.mission import ABORT_EVENT, MODE_EVENT, SEGMENT_EVENT  # a mission's event prefixes
from tailsitter_sim.frames import STATE_NAMES, rotation_body_to_ned, states12_from_x13
from tailsitter_sim.signals import RECORDED
from tailsitter_wnn_id.evaluation import PAPER_TABLE7, rms_after_warmup  # the one copy of Table 7

from .config import CriteriaConfig, MinimumCriterion


CONTACT_ALTITUDE_M = 1e-3
"""h at or below this counts as standing on the ground (pd = 0 is the ground plane)."""

CLEARANCE_M = 0.5
"""h a flight must have reached before a ground contact counts as its touchdown: the hops of
a take-off's first steps in a gust (a mission's) are not the landing."""


class FlightRecord:
    """Per-step arrays of one run, by record key (tailsitter_sim.signals.RECORDED): sample k =
    state k and the command answering it; ``events`` (t, name); ``identifier_counters`` per
    identifier.

    A recorded signal is an attribute (``rec.x_true``, (N, 13)); a declared one the run did not
    produce (``reference`` and ``gains`` without a controller) is None. ``estimates`` maps each
    identifier to its (N, 12) y_hat. Built from keyword arrays (``FlightRecord(t=..., x_true=...,
    estimates={"wnn": ...})``) or from a signals mapping (:meth:`from_signals`).
    """

    def __init__(self, events=None, identifier_counters=None, estimates=None, **arrays) -> None:
        self.signals: dict[str, np.ndarray] = {}
        for name, values in arrays.items():
            if name not in RECORDED or RECORDED[name].per_identifier:
                raise TypeError(f"FlightRecord: {name!r} is not a recorded signal ({', '.join(RECORDED)})")
            if values is not None:
                self.signals[name] = values
        for identifier, values in (estimates or {}).items():
            self.signals[RECORDED["estimates"].key(identifier)] = values
        self.events: list[tuple[float, str]] = list(events or [])
        self.identifier_counters: dict[str, dict[str, int]] = dict(identifier_counters or {})

    @classmethod
    def from_signals(cls, signals: dict[str, np.ndarray], events, identifier_counters) -> "FlightRecord":
        rec = cls(events, identifier_counters)
        rec.signals = dict(signals)
        return rec

    def __getattr__(self, name: str):
        signals = self.__dict__["signals"]
        if name in signals:  # also a signal of a table other than the shipped one
            return signals[name]
        if name in RECORDED and not RECORDED[name].per_identifier:
            return None
        raise AttributeError(name)

    @property
    def estimates(self) -> dict[str, np.ndarray]:
        prefix = RECORDED["estimates"].key("")
        return {key[len(prefix):]: v for key, v in self.signals.items() if key.startswith(prefix)}

    @property
    def steps(self) -> int:
        return len(self.signals["t"])

    @cached_property
    def tracking_errors(self) -> dict[str, np.ndarray]:
        """:func:`tracking_errors` of this record, computed once: the RMS criteria and
        tracking_rms all read it, and its attitude errors are a Python loop over the steps
        (a record is not changed once built)."""
        return tracking_errors(self)


def rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else float("nan")


def tilt_from_vertical_deg(x13: np.ndarray) -> np.ndarray:
    """(N,) angle between body x and the upward vertical, deg (0 = standing on the tail)."""
    e0, e1, e2, e3 = x13[:, 6], x13[:, 7], x13[:, 8], x13[:, 9]
    norm2 = e0**2 + e1**2 + e2**2 + e3**2
    bx_down = 2.0 * (e1 * e3 - e0 * e2) / norm2  # R[2, 0], NED down component of body x
    return np.degrees(np.arccos(np.clip(-bx_down, -1.0, 1.0)))


def attitude_errors(x_true: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """(N, 3) body-axis quaternion errors (rad) of the true attitude against the reference."""
    return quaternion_errors(x_true[:, 6:10], reference[:, 6:10])


TRACKED = (*STATE_NAMES, "Va", "h")
"""The variables of metrics.json's tracking_rms (tracking_errors' keys) for a phase with a controller."""


def tracking_errors(rec: FlightRecord) -> dict[str, np.ndarray]:
    """Reference minus true value per step for pn..r, phi theta psi (body-axis), Va and h."""
    ref, x = rec.reference, rec.x_true
    errors = {name: ref[:, i] - x[:, i] for i, name in enumerate(STATE_NAMES[:6])}
    for i, name in enumerate(("p", "q", "r")):
        errors[name] = ref[:, 10 + i] - x[:, 10 + i]
    att = attitude_errors(x, ref)
    for i, name in enumerate(("phi", "theta", "psi")):
        errors[name] = att[:, i]
    errors["Va"] = np.linalg.norm(ref[:, 3:6], axis=1) - rec.Va
    errors["h"] = x[:, 2] - ref[:, 2]  # h_ref - h = -pd_ref + pd
    return errors


def first_contact_index(rec: FlightRecord, after: int = 0) -> int | None:
    """First step at or after ``after`` standing on the ground (h <= CONTACT_ALTITUDE_M)."""
    on_ground = np.flatnonzero(-rec.x_true[after:, 2] <= CONTACT_ALTITUDE_M)
    return int(on_ground[0]) + after if len(on_ground) else None


def liftoff_index(rec: FlightRecord) -> int | None:
    airborne = np.flatnonzero(-rec.x_true[:, 2] > CONTACT_ALTITUDE_M)
    return int(airborne[0]) if len(airborne) else None


def touchdown_index(rec: FlightRecord) -> int | None:
    """First ground contact after having been CLEARANCE_M above the ground."""
    clear = np.flatnonzero(-rec.x_true[:, 2] > CLEARANCE_M)
    return None if not len(clear) else first_contact_index(rec, int(clear[0]))


def vertical_speed(rec: FlightRecord, k: int) -> float:
    """Downward NED speed (m/s) of the true state at step k (positive = descending)."""
    x = rec.x_true[k]
    return float((rotation_body_to_ned(x[6:10]) @ x[3:6])[2])


def touchdown_sample(rec: FlightRecord) -> int | None:
    """The last airborne sample before touchdown: its velocity is the impact velocity."""
    k = touchdown_index(rec)
    return None if k is None else max(k - 1, 0)


def horizontal_drift_m(rec: FlightRecord) -> float:
    d = rec.x_true[:, 0:2] - rec.x_true[0, 0:2]
    return float(np.max(np.hypot(d[:, 0], d[:, 1])))


# ----- the criteria: name -> (unit, function of (record, criterion config)) -----------------


def _altitude_hold(rec: FlightRecord, c) -> float:
    window = rec.t >= rec.t[-1] - c.window_s
    return float(np.max(np.abs(-rec.x_true[window, 2] - c.target_m)))


def wind_tilt_allowance_deg(rec: FlightRecord, threshold: float, wind) -> np.ndarray:
    """(N,) tilt (deg) allowed at each step by the recorded wind estimate (config.WindTiltAllowance):
    min(cap, max(threshold, atan(k |w_h|^2 / g) + margin))."""
    w = rec.wind_estimate
    if w is None:
        raise ValueError("tilt_after_liftoff.wind needs the wind_estimate signal, which this record lacks")
    lean = np.degrees(np.arctan(wind.lean_coefficient_per_m * (w[:, 0] ** 2 + w[:, 1] ** 2) / wind.gravity_mps2))
    return np.minimum(wind.cap_deg, np.maximum(threshold, lean + wind.margin_deg))


def _tilt_after_liftoff(rec: FlightRecord, c) -> float:
    k = liftoff_index(rec)
    if k is None:
        return float("inf")
    tilt = tilt_from_vertical_deg(rec.x_true[k:])
    if c.wind is not None:  # the tilt beyond what the wind allows, referred to the threshold
        tilt = tilt - wind_tilt_allowance_deg(rec, c.threshold, c.wind)[k:] + c.threshold
    return float(np.max(tilt))


def _touchdown_speed(rec: FlightRecord, c) -> float:
    k = touchdown_sample(rec)
    return float("inf") if k is None else vertical_speed(rec, k)


def _touchdown_tilt(rec: FlightRecord, c) -> float:
    k = touchdown_index(rec)
    return float("inf") if k is None else float(tilt_from_vertical_deg(rec.x_true[k : k + 1])[0])


def _bounce(rec: FlightRecord, c) -> float:
    k = touchdown_index(rec)
    return float("inf") if k is None else float(np.max(-rec.x_true[k:, 2])) + 0.0  # no "-0.0"


def intervals(rec: FlightRecord, prefix: str) -> list[tuple[str, int, int]]:
    """(name, first step, end step) of each interval that a ``prefix<name>`` event starts
    (a mission's modes or route segments); the last runs to the end of the record."""
    half_step = 0.5 * (rec.t[1] - rec.t[0]) if rec.steps > 1 else 0.0  # the step whose t_k is nearest
    starts = [(name[len(prefix):], int(np.searchsorted(rec.t, t - half_step)))
              for t, name in rec.events if name.startswith(prefix)]
    return [(name, k, starts[i + 1][1] if i + 1 < len(starts) else rec.steps) for i, (name, k) in enumerate(starts)]


def mode_steps(rec: FlightRecord, mode: str) -> list[tuple[int, int]]:
    """(first, end) steps of each time the mission flew ``mode``."""
    return [(k0, k1) for name, k0, k1 in intervals(rec, MODE_EVENT) if name == mode and k1 > k0]


def _altitude_loss(mode: str) -> Callable[[FlightRecord, object], float]:
    def value(rec: FlightRecord, c) -> float:
        spans = mode_steps(rec, mode)
        if not spans:
            return float("inf")  # never flown
        h = -rec.x_true[:, 2]
        return max(float(h[k0] - np.min(h[k0:k1])) for k0, k1 in spans)

    return value


def _transition_min_height(rec: FlightRecord, c) -> float:
    h = -rec.x_true[:, 2]
    spans = mode_steps(rec, "front_transition") + mode_steps(rec, "back_transition")
    return min((float(np.min(h[k0:k1])) for k0, k1 in spans), default=float("-inf"))


def _duration(mode: str) -> Callable[[FlightRecord, object], float]:
    def value(rec: FlightRecord, c) -> float:
        spans = mode_steps(rec, mode)
        ends_in_mode = spans and spans[-1][1] == rec.steps  # never left it: not done
        if not spans or ends_in_mode:
            return float("inf")
        return max((k1 - k0) * (rec.t[1] - rec.t[0]) for k0, k1 in spans)

    return value


def _leg_cross_track(rec: FlightRecord, c) -> float:
    """RMS horizontal distance to the route (the reference is the nearest path point) on the
    fixed-wing mode's straight legs, from settle_s after each leg's start."""
    keep = np.zeros(rec.steps, dtype=bool)
    flying = np.zeros(rec.steps, dtype=bool)
    for k0, k1 in mode_steps(rec, "fixed_wing"):
        flying[k0:k1] = True
    for name, k0, k1 in intervals(rec, SEGMENT_EVENT):
        if name.startswith("line"):
            keep[k0:k1] = rec.t[k0:k1] >= rec.t[k0] + c.settle_s
    keep &= flying
    if not np.any(keep):
        return float("inf")
    d = rec.x_true[keep, 0:2] - rec.reference[keep, 0:2]
    return rms(np.hypot(d[:, 0], d[:, 1]))


def _landing_distance(rec: FlightRecord, c) -> float:
    """Horizontal distance (m) at touchdown from the landing's hold point (the pad)."""
    k = touchdown_index(rec)
    if k is None or rec.reference is None:
        return float("inf")
    return float(np.hypot(*(rec.x_true[k, 0:2] - rec.reference[max(k - 1, 0), 0:2])))


def _rms_of(name: str) -> Callable[[FlightRecord, object], float]:
    def value(rec: FlightRecord, c) -> float:
        return rms(rec.tracking_errors[name][rec.t >= rec.t[0] + c.settle_s])

    return value


CRITERIA: dict[str, tuple[str, Callable[[FlightRecord, object], float]]] = {
    "altitude_hold_error": ("m", _altitude_hold),
    "horizontal_drift": ("m", lambda rec, c: horizontal_drift_m(rec)),
    "tilt_after_liftoff": ("deg", _tilt_after_liftoff),
    "rms_airspeed_error": ("m/s", _rms_of("Va")),
    "rms_altitude_error": ("m", _rms_of("h")),
    "rms_roll_error": ("rad", _rms_of("phi")),
    "rms_pitch_error": ("rad", _rms_of("theta")),
    "rms_yaw_error": ("rad", _rms_of("psi")),
    "touchdown_vertical_speed": ("m/s", _touchdown_speed),
    "touchdown_tilt": ("deg", _touchdown_tilt),
    "bounce_height": ("m", _bounce),
    "front_transition_altitude_loss": ("m", _altitude_loss("front_transition")),
    "back_transition_altitude_loss": ("m", _altitude_loss("back_transition")),
    "transition_min_height": ("m", _transition_min_height),
    "front_transition_duration": ("s", _duration("front_transition")),
    "back_transition_duration": ("s", _duration("back_transition")),
    "leg_cross_track_rms": ("m", _leg_cross_track),
    "landing_distance_from_pad": ("m", _landing_distance),
    "no_abort": ("count", lambda rec, c: float(sum(name.startswith(ABORT_EVENT) for _, name in rec.events))),
}
"""Every criterion a phase file can name; each is passed when value < threshold (a
config.MinimumCriterion: when value > minimum)."""

NO_CRASH = "no_crash"
"""The criterion every phase has besides its own: crash events plus a non-finite state, passed at 0."""

FAILURE_EVENTS = ("crash",)
"""Events that fail a flight whatever the criteria say (a non-finite state fails it too)."""


def tracking_window(rec: FlightRecord) -> np.ndarray:
    """Samples over which tracking RMS is taken: the whole run, up to touchdown for a landing
    or a mission (after touchdown the vehicle stands on the ground and the profile is over)."""
    keep = np.ones(rec.steps, dtype=bool)
    k = touchdown_index(rec)
    if k is not None:
        keep[k:] = False
    return keep


def identification_rms(rec: FlightRecord, warmup_s: float) -> dict[str, dict[str, float]]:
    """Per identifier, RMS of y - y_hat per state after ``warmup_s`` (paper state names; angle
    errors wrapped), tailsitter_wnn_id.evaluation's; NaN where no sample is left after it."""
    y = states12_from_x13(rec.x_meas)
    t = rec.t - rec.t[0]
    if not np.any(t >= warmup_s):
        return {name: dict.fromkeys(STATE_NAMES, float("nan")) for name in rec.estimates}
    return {name: rms_after_warmup(t, y, y_hat, warmup_s) for name, y_hat in rec.estimates.items()}


def compute_metrics(
    rec: FlightRecord, criteria: CriteriaConfig, phase: str, backend: str, seed: int,
    wall_time_s: float,
) -> dict:
    """The metrics.json content (docs/phases.md, "metrics.json and the run folder") of one run."""
    results = []
    finite = bool(np.all(np.isfinite(rec.x_true)))
    for name, spec in criteria.items():
        unit, fn = CRITERIA[name]
        value = fn(rec, spec) if finite else float("nan")
        if isinstance(spec, MinimumCriterion):  # a lower bound: says so in "bound"
            results.append({"name": name, "value": value, "threshold": spec.minimum, "unit": unit,
                            "passed": bool(math.isfinite(value) and value > spec.minimum), "bound": "lower"})
            continue
        passed = bool(math.isfinite(value) and value < spec.threshold)
        results.append({"name": name, "value": value, "threshold": spec.threshold, "unit": unit, "passed": passed})
    failures = [name for _, name in rec.events if name in FAILURE_EVENTS]
    results.append({"name": NO_CRASH, "value": float(len(failures) + (not finite)),
                    "threshold": 1.0, "unit": "count", "passed": not failures and finite})
    metrics = {
        "phase": phase,
        "backend": backend,
        "seed": seed,
        "verdict": "success" if all(r["passed"] for r in results) else "failed",
        "criteria": results,
        "tracking_rms": {},
        "identification_rms": identification_rms(rec, criteria.identification_warmup_s),
        "steps": rec.steps,
        "sim_time_s": float(rec.t[-1] - rec.t[0] + (rec.t[1] - rec.t[0])) if rec.steps > 1 else 0.0,
        "wall_time_s": wall_time_s,
        "events": [{"t": t, "name": name} for t, name in rec.events],
        "identifier_counters": rec.identifier_counters,
    }
    if rec.reference is not None:
        keep = tracking_window(rec)
        metrics["tracking_rms"] = {k: rms(v[keep]) for k, v in rec.tracking_errors.items()}
        segments = segment_tracking_rms(rec)
        if segments:  # a mission: per mode, beside the paper's phase (PAPER_SEGMENTS)
            metrics["segment_tracking_rms"] = segments
    return metrics


PAPER_SEGMENTS = {"takeoff": "takeoff", "fixed_wing": "cruise", "landing": "landing"}
"""A mission's modes that have a paper counterpart (the phase whose Table 7 row they sit beside)."""


def segment_tracking_rms(rec: FlightRecord) -> dict[str, dict[str, float]]:
    """Tracking RMS (as ``tracking_rms``) over each mission mode with a paper counterpart
    (PAPER_SEGMENTS; a landing's window ends at touchdown); {} without modes."""
    errors = rec.tracking_errors
    out = {}
    for mode in PAPER_SEGMENTS:
        keep = np.zeros(rec.steps, dtype=bool)
        for k0, k1 in mode_steps(rec, mode):
            keep[k0:k1] = True
        if mode == "landing" and (k := touchdown_index(rec)) is not None:
            keep[k:] = False
        if np.any(keep):
            out[mode] = {name: rms(v[keep]) for name, v in errors.items()}
    return out


METRICS_FILE = "metrics.json"


def write_metrics(metrics: dict, out_dir: Path) -> Path:
    """Write ``out_dir/metrics.json`` (NaN and inf written as null); return its path."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    path = Path(out_dir) / METRICS_FILE
    path.write_text(json.dumps(clean(metrics), indent=2) + "\n")
    return path
