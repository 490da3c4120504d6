"""Incremental (velocity-form) PID with self-tuning gains, paper eqs 32-35, one row per channel.

Eq 32 (the printed ``u = u + 1 + ...`` reads u(k) = u(k-1) + ...):

    u(k) = u(k-1) + kp (e(k) - e(k-1)) + ki e(k) + kd (e(k) - 2 e(k-1) + e(k-2))

Eqs 33-35 with the persistent signal Gamma(k) = e(k) * s(k), s = d(y_hat)/d(u) from the
identifier (the factor the printed rules drop; derivation in docs/control.md):

    kp += mu_kp * Gamma * (e - e1),  ki += mu_ki * Gamma * e,  kd += mu_kd * Gamma * (e - 2 e1 + e2)

Gains are clipped to [gain_min, gain_max]; a channel whose previous output sat on an actuator
limit does not adapt. Anti-windup is structural: u(k-1) is the *clipped* previous output, so
there is no integrator state to wind up while the actuator saturates.
"""
from __future__ import annotations

import numpy as np


class AdaptiveIncrementalPID:
    """A bank of n independent adaptive incremental PIDs (n = 4 actuators).

    Arrays are (n, 3) for gains with columns kp, ki, kd and (n,) for everything else. Gains
    are per sample: ki = Ki_continuous * dt, kd = Kd_continuous / dt.
    """

    def __init__(
        self,
        gains: np.ndarray,
        learning_rates: np.ndarray,
        gain_min: np.ndarray,
        gain_max: np.ndarray,
        u_min: np.ndarray,
        u_max: np.ndarray,
        u_initial: np.ndarray,
    ) -> None:
        self.gains = np.array(gains, dtype=float)
        self.learning_rates = np.array(learning_rates, dtype=float)
        self.gain_min = np.array(gain_min, dtype=float)
        self.gain_max = np.array(gain_max, dtype=float)
        self.u_min = np.array(u_min, dtype=float)
        self.u_max = np.array(u_max, dtype=float)
        self.u = np.clip(np.array(u_initial, dtype=float), self.u_min, self.u_max)
        self.e1: np.ndarray | None = None  # e(k-1); None until the first step
        self.e2: np.ndarray | None = None  # e(k-2)
        self._regressors = np.empty_like(self.gains)

    @property
    def saturated(self) -> np.ndarray:
        """(n,) bool: the last output sits on an actuator limit."""
        return (self.u <= self.u_min) | (self.u >= self.u_max)

    def step(self, e: np.ndarray, s: np.ndarray, adapt: bool = True) -> np.ndarray:
        """Advance one sample with errors ``e`` (n,) and sensitivities ``s`` (n,); return u(k).

        The error history starts at e(0) (no derivative kick on the first step). Gains are
        adapted first (eqs 33-35, using e(k)) and u(k) is computed with the adapted gains.
        ``adapt=False`` freezes every gain for this step.
        """
        if self.e1 is None:
            self.e1 = e.copy()
            self.e2 = e.copy()
        regressors = self._regressors  # columns: increments of kp, ki, kd in eq 32
        regressors[:, 0] = e - self.e1
        regressors[:, 1] = e
        regressors[:, 2] = regressors[:, 0] - (self.e1 - self.e2)
        if adapt:
            gamma = e * s * ~self.saturated  # persistent signal, zero on a saturated channel
            gains = self.gains + self.learning_rates * (gamma[:, None] * regressors)
            self.gains = np.minimum(np.maximum(gains, self.gain_min), self.gain_max)
        u = self.u + (self.gains * regressors).sum(axis=1)  # eq 32
        self.u = np.minimum(np.maximum(u, self.u_min), self.u_max)
        self.e2 = self.e1
        self.e1 = e
        return self.u
