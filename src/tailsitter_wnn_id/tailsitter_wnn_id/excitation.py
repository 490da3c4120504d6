"""Seeded open-loop excitation of all four actuators around a trim command.

``excitation_command(t, trim_command, config, seed)`` is a pure function of time, so the ROS
graph and the in-process runner compute the same commands. Three kinds (docs/wnn.md):

- ``multisine`` (default): on input q, sum_k sqrt(2/n) sin(2 pi k f0 t + phi_qk) over the
  harmonics k of f0 = 1/period_s in [f_min_hz, f_max_hz] with k = q (mod 4), so the four
  inputs have disjoint spectra and are uncorrelated over a period; random phases phi from the
  seed. ``amplitude`` is the RMS of each input's deviation.
- ``3211``: the 3-2-1-1 sequence (+1 for 3 units, -1 for 2, +1, -1), one input after the
  other in a seeded order with seeded signs, repeated; ``amplitude`` is the peak deviation.
- ``doublet``: +1 for one unit, -1 for one unit, otherwise like ``3211``.

Before ``start_s`` the command is the trim command. Units: delta_a delta_e delta_r in rad,
delta_t in throttle units; the simulator clips to the vehicle's limits.
"""
from __future__ import annotations

from functools import lru_cache
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from .config import N_INPUTS, _Strict

_PATTERNS = {"3211": (1, 1, 1, -1, -1, 1, -1), "doublet": (1, -1)}


class ExcitationConfig(_Strict):
    """The ``excitation:`` section of the identification phase."""

    kind: Literal["multisine", "3211", "doublet"] = "multisine"
    amplitude: tuple[float, ...] = Field(
        default=(0.02, 0.02, 0.03, 0.02), description="delta_a delta_e delta_t delta_r: rad, rad, throttle, rad"
    )
    start_s: float = Field(0.5, ge=0.0, description="s, trim command before this time")
    period_s: float = Field(10.0, gt=0.0, description="multisine: s, base period (f0 = 1/period_s)")
    f_min_hz: float = Field(0.2, gt=0.0, description="multisine: lowest frequency, Hz")
    f_max_hz: float = Field(3.0, gt=0.0, description="multisine: highest frequency, Hz")
    unit_s: float = Field(0.3, gt=0.0, description="3211/doublet: s, duration of one unit")
    gap_s: float = Field(0.5, ge=0.0, description="3211/doublet: s, pause after each input's sequence")

    @model_validator(mode="after")
    def _check(self) -> "ExcitationConfig":
        if len(self.amplitude) != N_INPUTS or min(self.amplitude) < 0.0:
            raise ValueError(f"amplitude: need {N_INPUTS} values >= 0, got {self.amplitude}")
        if self.kind == "multisine":
            harmonics = np.arange(1, int(self.f_max_hz * self.period_s) + 1)
            harmonics = harmonics[harmonics / self.period_s >= self.f_min_hz]
            for q in range(N_INPUTS):
                if not np.any(harmonics % N_INPUTS == q):
                    raise ValueError(
                        f"f_min_hz..f_max_hz ({self.f_min_hz}..{self.f_max_hz}) with period_s {self.period_s} "
                        f"leaves input {q} without a harmonic"
                    )
        return self


@lru_cache(maxsize=16)
def _multisine_design(config: ExcitationConfig, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per input: (frequencies Hz, phases rad)."""
    rng = np.random.default_rng(seed)
    k = np.arange(1, int(config.f_max_hz * config.period_s) + 1)
    k = k[k / config.period_s >= config.f_min_hz]
    design = []
    for q in range(N_INPUTS):
        k_q = k[k % N_INPUTS == q]
        design.append((k_q / config.period_s, rng.uniform(0.0, 2.0 * np.pi, k_q.size)))
    return design


@lru_cache(maxsize=16)
def _sequence_design(config: ExcitationConfig, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded order of the inputs and sign of each input's sequence."""
    rng = np.random.default_rng(seed)
    return rng.permutation(N_INPUTS), rng.choice([-1.0, 1.0], N_INPUTS)


def excitation_signal(t: float, config: ExcitationConfig, seed: int) -> np.ndarray:
    """Normalised deviation (4,) at time t (s): multiply by ``amplitude`` for the command."""
    tau = t - config.start_s
    out = np.zeros(N_INPUTS)
    if tau < 0.0:
        return out
    if config.kind == "multisine":
        for q, (freq, phase) in enumerate(_multisine_design(config, seed)):
            out[q] = np.sqrt(2.0 / freq.size) * np.sin(2.0 * np.pi * freq * tau + phase).sum()
        return out
    pattern = _PATTERNS[config.kind]
    block = len(pattern) * config.unit_s + config.gap_s  # one input's sequence and its pause
    order, signs = _sequence_design(config, seed)
    slot = int(tau // block)
    unit = int((tau - slot * block) // config.unit_s)
    if unit < len(pattern):
        q = order[slot % N_INPUTS]
        out[q] = signs[q] * pattern[unit]
    return out


def excitation_command(t: float, trim_command, config: ExcitationConfig, seed: int) -> np.ndarray:
    """Actuator command [delta_a delta_e delta_t delta_r] at time t (s): trim plus excitation."""
    return np.asarray(trim_command, dtype=float) + np.asarray(config.amplitude) * excitation_signal(t, config, seed)
