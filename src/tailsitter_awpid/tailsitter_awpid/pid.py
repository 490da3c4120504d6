"""Incremental (velocity-form) PID, paper eq 32, one per channel, with pluggable gain adaptation.

Eq 32 (the printed ``u = u + 1 + ...`` reads u(k) = u(k-1) + ...):

    u(k) = u(k-1) + kp (e(k) - e(k-1)) + ki e(k) + kd (e(k) - 2 e(k-1) + e(k-2))

The gains move between steps by the channel's adaptation law (adaptation.py: eqs 33-35 or
none), called before eq 32 with e(k), e(k-1), e(k-2), the sensitivity and whether the
previous output was off the actuator limits; the PID knows nothing of the law's arithmetic.

Anti-windup by back-calculation: eq 32 runs on a memory m (u(k-1) of the equation), the
output is u(k) = clip(m(k-1) + du), and the part of the increment the clip removed is kept
with the factor rho = exp(-dt / T_m) per sample:

    m(k) = u(k) + rho (m(k-1) + du - u(k))

rho = 0 (T_m = 0) is the purely clipped memory: no integrator state to wind up, but a noisy
error that touches a limit is rectified (the increments into the limit are lost, those out of
it are not: a bias). T_m > 0 remembers a short excursion past the limit for about T_m, so
the output comes back symmetrically; a long saturation still winds up only rho / (1 - rho)
~ T_m / dt increments' worth.

The per-sample arithmetic is numba kernels (no fastmath: IEEE-exact, the same numbers in the
in-process runner and in the awpid node): the laws with a kernel (adaptation.CompiledLaw) and
eq 32 are one compiled call a step, :func:`_adapt_and_increment`.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .adaptation import NO_KERNEL, CompiledLaw, adapt as adapt_laws


@njit(cache=True, fastmath=False, error_model="numpy")
def _increment(gains, u_min, u_max, u, m, rho, e, e1, e2, unsaturated):
    """Eq 32 with back-calculation for every channel, in place on ``u``, ``m``, ``e1``, ``e2``;
    ``unsaturated`` is set for the next step's adaptation."""
    for j in range(u.shape[0]):
        r0 = e[j] - e1[j]  # increments of kp, ki, kd in eq 32
        r1 = e[j]
        r2 = e[j] - 2.0 * e1[j] + e2[j]
        du = gains[j, 0] * r0 + gains[j, 1] * r1 + gains[j, 2] * r2  # eq 32
        unclipped = m[j] + du
        u[j] = min(max(unclipped, u_min[j]), u_max[j])
        m[j] = u[j] + rho[j] * (unclipped - u[j])  # back-calculation
        unsaturated[j] = u_min[j] < u[j] < u_max[j]
        e2[j] = e1[j]
        e1[j] = e[j]


@njit(cache=True, fastmath=False, error_model="numpy")
def _adapt_and_increment(kinds, starts, channels, parameters, state, gains, gain_min, gain_max, u_min, u_max, u, m,
                         rho, e1, e2, unsaturated, e, s, alpha_margin):
    """The compiled laws (adaptation.adapt), then eq 32 (``_increment``): one step of the bank in one call."""
    adapt_laws(kinds, starts, channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated,
               alpha_margin)
    _increment(gains, u_min, u_max, u, m, rho, e, e1, e2, unsaturated)


class AdaptiveIncrementalPID:
    """A bank of n independent incremental PIDs (n = 4 actuators) and their adaptation laws.

    Arrays are (n, 3) for gains (columns kp, ki, kd) and (n,) for the rest. Gains are per
    sample: ki = Ki_continuous * dt, kd = Kd_continuous / dt. ``laws``: adaptation law objects
    (adaptation.py), each adapting its own ``channels``; a channel no law names keeps its gains.
    ``memory_factor`` (n,) is rho = exp(-dt / T_m) of the back-calculation (default 0: the
    clipped memory). ``zero_history`` (n,) bool: the channel's e(-1) = e(-2) = 0 instead of e(0).
    """

    def __init__(self, gains, gain_min, gain_max, u_min, u_max, u_initial, laws=(),
                 memory_factor=None, zero_history=None) -> None:
        self.gains = np.array(gains, dtype=float)
        self.gain_min = np.array(gain_min, dtype=float)
        self.gain_max = np.array(gain_max, dtype=float)
        self.u_min = np.array(u_min, dtype=float)
        self.u_max = np.array(u_max, dtype=float)
        self.u = np.clip(np.array(u_initial, dtype=float), self.u_min, self.u_max)
        self.m = self.u.copy()  # eq 32's u(k-1), kept past the limits with rho per sample
        self.unsaturated = (self.u_min < self.u) & (self.u < self.u_max)  # u(k-1) off the limits
        self.rho = np.zeros_like(self.u) if memory_factor is None else np.array(memory_factor, dtype=float)
        # channels whose error history starts at 0 instead of e(0) (a proportional kick on step 0)
        self.zero_history = np.zeros(self.u.shape, dtype=bool) if zero_history is None else np.array(
            zero_history, dtype=bool)
        self.laws = list(laws)
        named = [int(j) for law in self.laws for j in law.channels]
        if len(named) != len(set(named)) or not all(0 <= j < len(self.u) for j in named):
            raise ValueError(f"laws: each channel 0..{len(self.u) - 1} may have one law, got channels {named}")
        # a CompiledLaw is stepped in the one compiled call (KIND NO_KERNEL: nothing to step,
        # FrozenGains), any other law through its update
        self._python_laws = [law for law in self.laws if not isinstance(law, CompiledLaw)]
        self.e1 = np.zeros_like(self.u)  # e(k-1)
        self.e2 = np.zeros_like(self.u)  # e(k-2)
        laws = self._adopt([law for law in self.laws if isinstance(law, CompiledLaw) and law.KIND != NO_KERNEL])
        # the arguments of the one compiled call a step but e, s and alpha_margin (the arrays
        # are never replaced, only written into)
        self._arguments = None if laws is None else (
            *laws, self.gains, self.gain_min, self.gain_max, self.u_min, self.u_max, self.u, self.m, self.rho,
            self.e1, self.e2, self.unsaturated)
        # channels whose history restarts from the next error (all but zero_history at the start)
        self._restart = ~self.zero_history
        self._restart_pending = bool(self._restart.any())

    @staticmethod
    def _adopt(laws: list) -> tuple | None:
        """The compiled ``laws``' rows in shared arrays, for one compiled call a step: (kinds,
        starts, channels, parameters, state) as adaptation.adapt takes them (None: no law)."""
        if not laws:
            return None
        starts = np.cumsum([0] + [len(law.channels) for law in laws])
        parameters = np.zeros((starts[-1], max(law.PARAMETERS for law in laws)))
        state = np.zeros((starts[-1], max(law.STATE for law in laws)))
        for law, start, stop in zip(laws, starts[:-1], starts[1:]):
            law.adopt(parameters, state, slice(int(start), int(stop)))
        return (np.array([law.KIND for law in laws], dtype=np.int64), starts.astype(np.int64),
                np.concatenate([law.channels for law in laws]), parameters, state)

    def hold_at_lower_limit(self, channel: int) -> None:
        """Force a channel's output to its lower limit; its next increment starts from there."""
        self.u[channel] = self.m[channel] = self.u_min[channel]
        self.unsaturated[channel] = False

    def retune(self, gain_min, gain_max, memory_factor, gains=None) -> None:
        """New gain bounds (n, 3) and memory factors (n,) between two steps; ``gains`` maps
        (channel, column) -> a value that replaces the current (adapted) gain. Every gain is
        then clipped into the bounds. Memory, history and outputs are kept."""
        self.gain_min[:] = gain_min
        self.gain_max[:] = gain_max
        self.rho[:] = memory_factor
        for (j, column), value in (gains or {}).items():
            self.gains[j, column] = value
        np.clip(self.gains, self.gain_min, self.gain_max, out=self.gains)

    def reseed(self, channels=None, u=None) -> None:
        """Restart the error history of ``channels`` (indices, None = all) from the next error:
        at the next step e(k-1) = e(k-2) = e(k), so that step has no proportional or derivative
        kick (a mode change, a new error composition). ``u`` (a value, or one per channel named):
        also set the output and its memory m there, clipped to the limits, so the next output is
        u + ki e(k): a bumpless transfer from the command that flew until now. Gains are kept.
        """
        index = np.arange(len(self.u)) if channels is None else np.atleast_1d(np.asarray(channels))
        if index.dtype.kind not in "iu" or np.any((index < 0) | (index >= len(self.u))):
            raise ValueError(f"channels: indices in 0..{len(self.u) - 1} or None, got {channels!r}")
        if u is not None:
            value = np.broadcast_to(np.asarray(u, dtype=float), index.shape)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"u: finite values, one per channel in {index.tolist()}, got {u!r}")
            self.u[index] = np.clip(value, self.u_min[index], self.u_max[index])
            self.m[index] = self.u[index]
            self.unsaturated[index] = (self.u_min[index] < self.u[index]) & (self.u[index] < self.u_max[index])
        self._restart[index] = True
        self._restart_pending = True

    def step(self, e, s, adapt: bool = True, alpha_margin: float = np.inf) -> np.ndarray:
        """Advance one sample with errors ``e`` (n,) and sensitivities ``s`` (n,); return u(k).
        ``alpha_margin`` (rad): the guidance's alpha margin to its stall limiter, for the laws
        (inf: no limiter).

        The error history starts at e(0) (no kick on the first step), or at 0 on the
        ``zero_history`` channels (the first step acts on e(0) like a loop that had been holding 0),
        and again at e(k) on the channels :meth:`reseed` named. Gains are adapted first (each
        channel's law, using e(k)) and u(k) is computed with the adapted gains. ``adapt=False``
        freezes every gain for this step.
        """
        e = np.asarray(e, dtype=float)
        if self._restart_pending:
            np.copyto(self.e1, e, where=self._restart)
            np.copyto(self.e2, e, where=self._restart)
            self._restart[:] = False
            self._restart_pending = False
        if adapt:
            s = np.asarray(s, dtype=float)
            for law in self._python_laws:
                law.update(self.gains, self.gain_min, self.gain_max, e, self.e1, self.e2, s, self.unsaturated,
                           alpha_margin)
        if adapt and self._arguments is not None:
            _adapt_and_increment(*self._arguments, e, s, float(alpha_margin))
        else:
            _increment(self.gains, self.u_min, self.u_max, self.u, self.m, self.rho, e, self.e1, self.e2,
                       self.unsaturated)
        return self.u.copy()
