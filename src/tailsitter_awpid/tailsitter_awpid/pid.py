"""Incremental (velocity-form) PID with self-tuning gains, paper eqs 32-35, one per channel.

Eq 32 (the printed ``u = u + 1 + ...`` reads u(k) = u(k-1) + ...):

    u(k) = u(k-1) + kp (e(k) - e(k-1)) + ki e(k) + kd (e(k) - 2 e(k-1) + e(k-2))

Eqs 33-35 with the persistent signal Gamma(k) = e(k) * s(k), s = d(y_hat)/d(u) from the
identifier (the factor the printed rules drop; derivation in docs/control.md):

    kp += mu_kp * Gamma * (e - e1),  ki += mu_ki * Gamma * e,  kd += mu_kd * Gamma * (e - 2 e1 + e2)

Gains are clipped to [gain_min, gain_max]; the sensitivity is clipped to +-sensitivity_clip
(a non-finite one counts as 0); a channel whose previous output sat on an actuator limit does
not adapt. Anti-windup by back-calculation: eq 32 runs on a memory m (u(k-1) of the
equation), the output is u(k) = clip(m(k-1) + du), and the part of the increment the clip
removed is kept with the factor rho = exp(-dt / T_m) per sample:

    m(k) = u(k) + rho (m(k-1) + du - u(k))

rho = 0 (T_m = 0) is the purely clipped memory: no integrator state to wind up, but a noisy
error that touches a limit is rectified (the increments into the limit are lost, those out of
it are not: a bias). T_m > 0 remembers a short excursion past the limit for about T_m, so
the output comes back symmetrically; a long saturation still winds up only rho / (1 - rho)
~ T_m / dt increments' worth.

The per-sample arithmetic is one numba kernel (no fastmath: IEEE-exact, the same numbers in
the in-process runner and in the awpid node).
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False, error_model="numpy")
def _step(gains, mu, gain_min, gain_max, u_min, u_max, u, m, rho, e, e1, e2, s, s_clip, adapt):
    """Eqs 33-35 then eq 32 for every channel, in place on ``gains``, ``u``, ``m``, ``e1``, ``e2``."""
    for j in range(u.shape[0]):
        r0 = e[j] - e1[j]  # increments of kp, ki, kd in eq 32
        r1 = e[j]
        r2 = e[j] - 2.0 * e1[j] + e2[j]
        if adapt and u_min[j] < u[j] < u_max[j]:  # frozen while the actuator saturates
            s_j = min(max(s[j], -s_clip), s_clip) if np.isfinite(s[j]) else 0.0
            gamma = e[j] * s_j  # persistent signal
            gains[j, 0] = min(max(gains[j, 0] + mu[j, 0] * gamma * r0, gain_min[j, 0]), gain_max[j, 0])
            gains[j, 1] = min(max(gains[j, 1] + mu[j, 1] * gamma * r1, gain_min[j, 1]), gain_max[j, 1])
            gains[j, 2] = min(max(gains[j, 2] + mu[j, 2] * gamma * r2, gain_min[j, 2]), gain_max[j, 2])
        du = gains[j, 0] * r0 + gains[j, 1] * r1 + gains[j, 2] * r2  # eq 32
        unclipped = m[j] + du
        u[j] = min(max(unclipped, u_min[j]), u_max[j])
        m[j] = u[j] + rho[j] * (unclipped - u[j])  # back-calculation
        e2[j] = e1[j]
        e1[j] = e[j]


class AdaptiveIncrementalPID:
    """A bank of n independent adaptive incremental PIDs (n = 4 actuators).

    Arrays are (n, 3) for gains (columns kp, ki, kd) and (n,) for the rest. Gains are per
    sample: ki = Ki_continuous * dt, kd = Kd_continuous / dt. ``memory_factor`` (n,) is rho
    = exp(-dt / T_m) of the back-calculation (default 0: the clipped memory).
    ``zero_history`` (n,) bool: the channel's e(-1) = e(-2) = 0 instead of e(0).
    """

    def __init__(self, gains, learning_rates, gain_min, gain_max, u_min, u_max, u_initial,
                 sensitivity_clip: float = np.inf, memory_factor=None, zero_history=None) -> None:
        self.sensitivity_clip = float(sensitivity_clip)
        self.gains = np.array(gains, dtype=float)
        self.learning_rates = np.array(learning_rates, dtype=float)
        self.gain_min = np.array(gain_min, dtype=float)
        self.gain_max = np.array(gain_max, dtype=float)
        self.u_min = np.array(u_min, dtype=float)
        self.u_max = np.array(u_max, dtype=float)
        self.u = np.clip(np.array(u_initial, dtype=float), self.u_min, self.u_max)
        self.m = self.u.copy()  # eq 32's u(k-1), kept past the limits with rho per sample
        self.rho = np.zeros_like(self.u) if memory_factor is None else np.array(memory_factor, dtype=float)
        # channels whose error history starts at 0 instead of e(0) (a proportional kick on step 0)
        self.zero_history = np.zeros(self.u.shape, dtype=bool) if zero_history is None else np.array(zero_history)
        self.e1: np.ndarray | None = None  # e(k-1); None until the first step
        self.e2: np.ndarray | None = None  # e(k-2)

    def hold_at_lower_limit(self, channel: int) -> None:
        """Force a channel's output to its lower limit; its next increment starts from there."""
        self.u[channel] = self.m[channel] = self.u_min[channel]

    def step(self, e, s, adapt: bool = True) -> np.ndarray:
        """Advance one sample with errors ``e`` (n,) and sensitivities ``s`` (n,); return u(k).

        The error history starts at e(0) (no kick on the first step), or at 0 on the
        ``zero_history`` channels (the first step acts on e(0) like a loop that had been holding 0). Gains are
        adapted first (eqs 33-35, using e(k)) and u(k) is computed with the adapted gains.
        ``adapt=False`` freezes every gain for this step.
        """
        e = np.asarray(e, dtype=float)
        if self.e1 is None:
            self.e1 = np.where(self.zero_history, 0.0, e)
            self.e2 = self.e1.copy()
        _step(self.gains, self.learning_rates, self.gain_min, self.gain_max, self.u_min, self.u_max,
              self.u, self.m, self.rho, e, self.e1, self.e2, np.asarray(s, dtype=float), self.sensitivity_clip, adapt)
        return self.u.copy()
