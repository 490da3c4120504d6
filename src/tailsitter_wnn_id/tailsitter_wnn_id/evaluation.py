"""Identification quality: per-state RMS of y - y_hat after a warm-up, and the printed table.

``IdentificationLog`` collects (t, y, y_hat per identifier) online; ``rms_after_warmup`` is
the one definition of the metric that the module command and bringup's ``identification``
phase (``metrics.json`` key ``identification_rms``) both use.
"""
from __future__ import annotations

import copy

import numpy as np
from tailsitter_sim.frames import STATE_NAMES

from .identifier import ANGLES, IdentifierOutput, wrap_to_pi

PAPER_TABLE7 = {
    "identification": {"phi": 0.226, "theta": 0.103, "psi": 0.083},  # Figure 8 (rad)
    "takeoff": {"pn": 0.483, "pe": 0.505, "pd": 0.314},  # Figure 9, X Y Z (m)
    "cruise": {"phi": 0.050, "theta": 0.041, "psi": 0.043},  # Figure 15 (rad)
    "landing": {"pn": 0.633, "pe": 0.618, "pd": 0.622},  # Figure 16, X Y Z (m)
}
"""The paper's Table 7 RMS errors per phase, under our variable names (the one copy in the
repository: tailsitter_bringup.flight.metrics imports it; targets there are half of these)."""

# row "Figure 8": online identification of the attitude, taken as rad
PAPER_TABLE7_FIGURE8 = PAPER_TABLE7["identification"]


def rms_after_warmup(t, y, y_hat, warmup_s: float) -> dict[str, float]:
    """RMS over the samples with t >= warmup_s (s) of y - y_hat, per state of y12, angle
    errors wrapped to (-pi, pi].

    t: (K,) s; y, y_hat: (K, 12) in the paper's order and units. ValueError if no sample is
    left after the warm-up.
    """
    t, y, y_hat = np.asarray(t, float), np.asarray(y, float), np.asarray(y_hat, float)
    if y.shape != y_hat.shape or y.shape != (t.size, len(STATE_NAMES)):
        raise ValueError(f"t {t.shape}, y {y.shape}, y_hat {y_hat.shape}: need (K,), (K, 12), (K, 12)")
    keep = t >= warmup_s
    if not keep.any():
        raise ValueError(f"warmup_s = {warmup_s} s leaves no sample (last t = {t.max() if t.size else None} s)")
    error = (y[keep] - y_hat[keep]).T.copy()  # one contiguous row per state: numpy sums each row pairwise,
    error[ANGLES] = wrap_to_pi(error[ANGLES])  # as it would the column alone (the same numbers)
    return dict(zip(STATE_NAMES, np.sqrt(np.mean(np.square(error), axis=1)).tolist()))


def plant_one_step_jacobian(sim, command, eps: float = 1e-3) -> np.ndarray:
    """d y(k+1) / d u(k) (12, 4) of a tailsitter_sim Simulator from its current state: central
    differences of one ``step`` of copies with ``command`` +- eps on each input (units of
    d y_hat / d u_prev; ``sim`` itself is not advanced). Angle differences are wrapped."""
    jac = np.empty((len(STATE_NAMES), 4))
    for q in range(4):
        ends = []
        for sign in (1.0, -1.0):
            twin = copy.deepcopy(sim)
            shifted = np.array(command, dtype=float)
            shifted[q] += sign * eps
            twin.step(shifted)
            ends.append(twin.state12())
        step = ends[0] - ends[1]
        step[ANGLES] = wrap_to_pi(step[ANGLES])
        jac[:, q] = step / (2.0 * eps)
    return jac


def sensitivity_agreement(identified, plant, min_plant: float = 1e-6) -> dict[str, float]:
    """Agreement of an identifier's sensitivity entries with the plant's, over K samples.

    identified, plant: (K,) one entry d y_i / d u_q per sample. Samples where |plant| <
    min_plant (the input has no one-step effect, e.g. at a limit) are left out. Returns
    ``sign_match`` (fraction of samples with the plant's sign), ``ratio_median`` (median of
    |identified| / |plant|) and ``samples``.
    """
    identified, plant = np.asarray(identified, float), np.asarray(plant, float)
    keep = np.abs(plant) >= min_plant
    if not keep.any():
        return {"sign_match": float("nan"), "ratio_median": float("nan"), "samples": 0}
    s, j = identified[keep], plant[keep]
    return {"sign_match": float(np.mean(np.sign(s) == np.sign(j))),
            "ratio_median": float(np.median(np.abs(s) / np.abs(j))), "samples": int(keep.sum())}


class IdentificationLog:
    """Time, measured outputs and every identifier's estimate, appended once per step."""

    def __init__(self, names):
        self.names = list(names)
        self.t: list[float] = []
        self.y: list[np.ndarray] = []
        self.y_hat: dict[str, list[np.ndarray]] = {name: [] for name in self.names}

    def append(self, t: float, y: np.ndarray, outputs: dict[str, IdentifierOutput]) -> None:
        self.t.append(float(t))
        self.y.append(np.array(y, dtype=float))
        for name in self.names:
            self.y_hat[name].append(outputs[name].y_hat)

    def rms(self, warmup_s: float) -> dict[str, dict[str, float]]:
        """{identifier: {state: RMS}}, the ``identification_rms`` of metrics.json."""
        return {name: rms_after_warmup(self.t, self.y, self.y_hat[name], warmup_s) for name in self.names}

    def hold_rms(self, warmup_s: float) -> dict[str, float]:
        """RMS of y - y(0): what an estimate frozen at the first sample would score (context)."""
        y = np.asarray(self.y)
        return rms_after_warmup(self.t, y, np.broadcast_to(y[0], y.shape), warmup_s)


def _cell(value: float) -> str:
    return f"{value:9.4f}" if value >= 1e-3 or value == 0.0 else f"{value:9.1e}"


def format_table(rms: dict[str, dict[str, float]], context: dict[str, dict[str, float]] | None = None) -> str:
    """Fixed-width table: one row per identifier (then context rows), one column per state,
    and the paper's Table 7 "Figure 8" row under phi, theta, psi."""
    rows = dict(rms)
    rows.update(context or {})
    width = max(len(name) for name in [*rows, "paper Table 7 (Fig. 8)"]) + 2
    lines = ["".ljust(width) + "".join(f"{s:>9}" for s in STATE_NAMES)]
    for name, values in rows.items():
        lines.append(name.ljust(width) + "".join(_cell(values[s]) for s in STATE_NAMES))
    paper = "".join(f"{PAPER_TABLE7_FIGURE8[s]:9.3f}" if s in PAPER_TABLE7_FIGURE8 else f"{'':>9}" for s in STATE_NAMES)
    lines.append("paper Table 7 (Fig. 8)".ljust(width) + paper)
    return "\n".join(lines)
