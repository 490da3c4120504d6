"""Gain adaptation laws: what moves each channel's kp, ki, kd between two steps of eq 32.

A law is a class that adapts the gains of the channels it was built for. Its one per-step
call is

    law.update(gains, gain_min, gain_max, e, e1, e2, s, unsaturated, alpha_margin)

inputs, all (n,) over the bank's n channels (a law reads only its own): the channel errors
e(k), e(k-1), e(k-2); the sensitivity s(k) = sign * d(y_hat)/d(u) of each channel
(Controller.channel_sensitivity, unclipped: screening it is the law's business); and
``unsaturated``, True where the channel's previous output u(k-1) lies strictly inside its
actuator limits; and the scalar ``alpha_margin`` (rad), the level-flight guidance's distance
of the vane's alpha below the stall limiter (inf where there is none; an error-energy rule
with a stall guard reads it). Output: ``gains`` (n, 3) [kp ki kd] updated in place for its channels,
each kept in [gain_min, gain_max] (n, 3). The PID bank calls it before eq 32 (pid.py), so the
new gains act on u(k), and not at all while adaptation is off (after the landing's motor cut).
``reconfigure(configs, sensitivity_clip)`` takes new values of the law's parameters in flight.

A law whose step is a numba kernel is a :class:`CompiledLaw`, so that the PID bank can step
every such law and eq 32 in one compiled call (pid.py): its ``KIND`` (the kernel's branch in
:func:`adapt`), ``channels`` (int64), ``parameters`` and ``state`` (one row per law channel,
in arrays the bank shares, :meth:`CompiledLaw.adopt`), and its kernel has the common signature

    kernel(channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated, alpha_margin)

that :func:`adapt` calls by ``KIND`` and the law's own ``update`` calls directly. A law with
``KIND`` NO_KERNEL has nothing to step (:class:`FrozenGains`). Any other object with
``channels`` and ``update`` is a law too (Python only): the bank calls its ``update``.
(numba caches a kernel by its caller's file: after editing a kernel here, delete
``__pycache__/pid.*.nbi``, or pid.py's compiled call keeps the old one.)

:data:`LAWS` maps each ``law`` of the config's ``adaptation`` union to its class; a new law is
one config model in ``config.Adaptation`` plus one class here (with its own numba kernel if it
needs one, then also a ``KIND`` and its branch in :func:`adapt`), registered in the table.
The PID itself is not touched.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from .config import (Adaptation, CertaintyEquivalenceAdaptation, ErrorEnergy, FrozenAdaptation, GainTriple,
                     LyapunovAdaptation, MitAdaptation)

NO_KERNEL, MIT, LYAPUNOV, CERTAINTY_EQUIVALENCE = 0, 1, 2, 3
"""The laws' ``KIND``: their branch in :func:`adapt` (NO_KERNEL: nothing to step, left out)."""


class CompiledLaw:
    """A law stepped by a numba kernel: its ``parameters`` (n, PARAMETERS) and ``state`` (n,
    STATE) are its rows of two arrays, its own until a PID bank :meth:`adopt` s them into the
    bank's (so one compiled call steps every law of the bank; the views are taken on access,
    so a deep copy of the bank keeps the law's rows in the copy's arrays)."""

    KIND = NO_KERNEL
    KERNEL = None  # the law's kernel (the common signature), None with KIND NO_KERNEL
    PARAMETERS = STATE = 0  # columns

    def _own(self, channels: Sequence[int]) -> None:
        """Take ``channels`` and fresh arrays: parameters uninitialised, state nan."""
        self.channels = np.array(channels, dtype=np.int64)
        n = len(self.channels)
        self._arrays = (np.empty((n, self.PARAMETERS)), np.full((n, self.STATE), np.nan))
        self._rows = slice(0, n)

    @property
    def parameters(self) -> np.ndarray:
        return self._arrays[0][self._rows, :self.PARAMETERS]

    @property
    def state(self) -> np.ndarray:
        return self._arrays[1][self._rows, :self.STATE]

    def adopt(self, parameters: np.ndarray, state: np.ndarray, rows: slice) -> None:
        """Move this law's values into ``rows`` of a bank's ``parameters`` and ``state`` (at
        least PARAMETERS and STATE columns) and keep them there from now on."""
        parameters[rows, :self.PARAMETERS] = self.parameters
        state[rows, :self.STATE] = self.state
        self._arrays, self._rows = (parameters, state), rows

    def update(self, gains, gain_min, gain_max, e, e1, e2, s, unsaturated, alpha_margin=np.inf) -> None:
        """One step of this law alone (the bank steps it in its one compiled call instead)."""
        if self.KERNEL is not None:
            type(self).KERNEL(self.channels, self.parameters, self.state, gains, gain_min, gain_max, e, e1, e2, s,
                              unsaturated, float(alpha_margin))


@njit(cache=True, fastmath=False, error_model="numpy")
def _mit_update(channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated, alpha_margin):
    """Eqs 33-35 on the rows ``channels`` of ``gains``; ``parameters[i]`` = [mu_kp, mu_ki,
    mu_kd, sensitivity_clip] (no state)."""
    for i in range(channels.shape[0]):
        j = channels[i]
        if unsaturated[j]:  # frozen while the actuator saturates
            mu, s_clip = parameters[i], parameters[i, 3]
            r0 = e[j] - e1[j]  # du/dkp, du/dki, du/dkd of eq 32
            r1 = e[j]
            r2 = e[j] - 2.0 * e1[j] + e2[j]
            s_j = min(max(s[j], -s_clip), s_clip) if np.isfinite(s[j]) else 0.0
            gamma = e[j] * s_j  # persistent signal
            gains[j, 0] = min(max(gains[j, 0] + mu[0] * gamma * r0, gain_min[j, 0]), gain_max[j, 0])
            gains[j, 1] = min(max(gains[j, 1] + mu[1] * gamma * r1, gain_min[j, 1]), gain_max[j, 1])
            gains[j, 2] = min(max(gains[j, 2] + mu[2] * gamma * r2, gain_min[j, 2]), gain_max[j, 2])


class MitRule(CompiledLaw):
    """Eqs 33-35 with the persistent signal Gamma(k) = e(k) s(k) (docs/control.md):

        kp += mu_kp Gamma (e - e1),  ki += mu_ki Gamma e,  kd += mu_kd Gamma (e - 2 e1 + e2)

    each gain then clipped to [gain_min, gain_max]. s is clipped to +-sensitivity_clip and a
    non-finite s counts as 0; a channel whose previous output sat on a limit does not adapt.
    ``learning_rates`` (len(channels), 3): mu_kp, mu_ki, mu_kd per channel (>= 0).
    """

    KIND, PARAMETERS = MIT, 4  # [mu_kp, mu_ki, mu_kd, sensitivity_clip] per law channel; no state
    KERNEL = _mit_update

    def __init__(self, channels: Sequence[int], learning_rates, sensitivity_clip: float = np.inf) -> None:
        self._own(channels)
        self._set(learning_rates, sensitivity_clip)

    def _set(self, learning_rates, sensitivity_clip: float) -> None:
        self.parameters[:, :3] = np.array(learning_rates, dtype=float).reshape(len(self.channels), 3)
        self.parameters[:, 3] = float(sensitivity_clip)

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[MitAdaptation],
                    sensitivity_clip: float) -> "MitRule":
        return cls(channels, [c.learning_rates.as_tuple() for c in configs], sensitivity_clip)

    def reconfigure(self, configs: Sequence[MitAdaptation], sensitivity_clip: float) -> None:
        self._set([c.learning_rates.as_tuple() for c in configs], sensitivity_clip)


@njit(cache=True, fastmath=False, error_model="numpy")
def _stall_held(parameters, state, alpha_margin):
    """The stall guard (config.StallGuard) of one channel: low-pass the alpha margin into
    ``state[0]`` (nan: none yet), count its samples in ``state[1]``, and return whether the
    error-energy step holds. ``parameters`` = [margin_rad, smoothing, warmup_samples] (margin
    -inf: no guard). A margin that is not finite (no stall limiter: hover) clears the filter."""
    if parameters[0] == -np.inf:
        return False
    if not np.isfinite(alpha_margin):
        state[0] = np.nan
        state[1] = 0.0
        return False
    if np.isnan(state[0]):
        state[0] = alpha_margin
        state[1] = 0.0
    else:
        state[0] += parameters[1] * (alpha_margin - state[0])
    state[1] += 1.0
    return state[1] <= parameters[2] or state[0] < parameters[0]


@njit(cache=True, fastmath=False, error_model="numpy")
def _error_energy_step(rates, scale2, dead_zone, leakage, held, anchor, g, gain_min, gain_max, e):
    """One error-energy step (ErrorEnergy) of the gains g (3,), in place: rates (3,), anchor g_0
    (3,), the channel's bounds (3,) and error e; ``held``: no error energy (the stall guard),
    only the leakage."""
    excess = 0.0 if held else max(abs(e) - dead_zone, 0.0)
    psi = excess * excess / (scale2 + excess * excess)  # normalised error energy, [0, 1)
    direction = 1.0 if anchor[0] > 0.0 else (-1.0 if anchor[0] < 0.0 else 0.0)
    for c in range(3):
        step = g[c] + direction * rates[c] * psi - leakage * (g[c] - anchor[c])
        g[c] = min(max(step, gain_min[c]), gain_max[c])


ERROR_ENERGY_COLUMNS = 9
"""[rate kp, rate ki, rate kd, error_scale^2, dead_zone, leakage, the stall guard's margin_rad,
smoothing and warmup_samples]."""


def _set_error_energy_columns(out: np.ndarray, rates, error_scale, dead_zone, leakage, stall_guard) -> None:
    """Fill ``out`` (n, ERROR_ENERGY_COLUMNS), one row per law channel, with the columns
    _error_energy_step and _stall_held read; a channel without a stall guard gets margin -inf."""
    n = out.shape[0]
    out[:, :3] = np.array(rates, dtype=float).reshape(n, 3)
    out[:, 3] = np.square(np.array(error_scale, dtype=float).reshape(n))
    out[:, 4] = np.array(dead_zone, dtype=float).reshape(n)
    out[:, 5] = np.array(leakage, dtype=float).reshape(n)
    out[:, 6:] = [(-np.inf, 1.0, 0.0) if g is None else (g.margin_rad, g.smoothing, g.warmup_samples)
                  for g in stall_guard]


_NO_ERROR_ENERGY = ErrorEnergy(rates=GainTriple(kp=0.0, ki=0.0, kd=0.0), error_scale=1.0, leakage=0.0)
"""The error-energy rule that leaves its gains where they are (a certainty-equivalence channel without one)."""


def _error_energy_parameters(configs: Sequence[ErrorEnergy | None]):
    """(rates, error_scale, dead_zone, leakage, stall_guard) lists of ``configs``; None: the rule
    with rates 0 (the gains it steps stay where they are)."""
    configs = [c if c is not None else _NO_ERROR_ENERGY for c in configs]
    return ([c.rates.as_tuple() for c in configs], [c.error_scale for c in configs],
            [c.dead_zone for c in configs], [c.leakage for c in configs], [c.stall_guard for c in configs])


@njit(cache=True, fastmath=False, error_model="numpy")
def _lyapunov_update(channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated,
                     alpha_margin):
    """LyapunovLaw on the rows ``channels`` of ``gains``. Per law channel i: ``parameters[i]`` =
    the ERROR_ENERGY_COLUMNS, ``state[i]`` = [anchor (3), last (3), stall guard (2)] (the gains
    g_0, those this law left at its last step, the guard's filtered alpha margin and count)."""
    for i in range(channels.shape[0]):
        j = channels[i]
        for c in range(3):
            if gains[j, c] != state[i, 3 + c]:  # set from outside since the last step: the new anchor
                state[i, c] = gains[j, c]
        held = _stall_held(parameters[i, 6:9], state[i, 6:8], alpha_margin)
        if unsaturated[j] and np.isfinite(e[j]):
            _error_energy_step(parameters[i, :3], parameters[i, 3], parameters[i, 4], parameters[i, 5], held,
                               state[i, :3], gains[j], gain_min[j], gain_max[j], e[j])
        for c in range(3):
            state[i, 3 + c] = gains[j, c]


class LyapunovLaw(CompiledLaw):
    """Error-energy adaptation with dead zone, normalisation and leakage (config.LyapunovAdaptation):

        psi = x^2 / (error_scale^2 + x^2),  x = max(|e| - dead_zone, 0)
        g  += sign(kp_0) rate_g psi - leakage (g - g_0)      for g in kp, ki, kd

    each gain then clipped to [gain_min, gain_max]. The channel's error is the sliding
    variable of its loop (an angle error plus tau times its rate error, docs/control.md), whose
    derivative the actuator moves directly with the sign of the tuned kp, so the rule is the
    textbook high-gain adaptive law dk/dt = gamma e^2 (the derivative of V = e^2 / 2 + (k -
    k*)^2 / (2 gamma) is negative for any unknown loop gain of that sign once k passes k*),
    guarded as the paper's section 6 asks: the dead zone keeps sensor noise from pumping the
    gains, the normalisation (psi < 1) bounds the rate in an aggressive manoeuvre, the leakage
    (sigma-modification) returns each gain to its anchor g_0 when the errors are small and the
    bounds cap it. g_0 is the gain last set from outside (the phase file, a parameter change,
    a new bound that clipped it): the law re-anchors a gain it finds changed since its own last
    step. A channel whose previous output sat on a limit, or whose error is not finite, does
    not adapt (it still re-anchors). The sensitivity is not used: the direction is the sign of
    the channel's kp, which the tuned gains already carry. ``rates`` (len(channels), 3).
    """

    KIND, PARAMETERS, STATE = LYAPUNOV, ERROR_ENERGY_COLUMNS, 8
    KERNEL = _lyapunov_update

    def __init__(self, channels: Sequence[int], rates, error_scale, dead_zone, leakage, stall_guard=None) -> None:
        # parameters: the ERROR_ENERGY_COLUMNS; state: [anchor g_0 (3), the gains this law left
        # at its last step (3), the stall guard's filtered alpha margin and sample count], nan
        # until the first step sets the anchor from the gains
        self._own(channels)
        _set_error_energy_columns(self.parameters, rates, error_scale, dead_zone, leakage,
                                  [None] * len(self.channels) if stall_guard is None else stall_guard)

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[LyapunovAdaptation],
                    sensitivity_clip: float) -> "LyapunovLaw":
        return cls(channels, *_error_energy_parameters(configs))

    def reconfigure(self, configs: Sequence[LyapunovAdaptation], sensitivity_clip: float) -> None:
        _set_error_energy_columns(self.parameters, *_error_energy_parameters(configs))


@njit(cache=True, fastmath=False, error_model="numpy")
def _certainty_equivalence_update(channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated,
                                  alpha_margin):
    """CertaintyEquivalenceLaw on the rows ``channels`` of ``gains``. Per law channel i:
    ``parameters[i]`` = CertaintyEquivalenceLaw.FIELDS' values, then the design gains' error
    energy, the ERROR_ENERGY_COLUMNS (rates 0: fixed); ``state[i]`` = [b_hat, ratio, anchor
    (3), last (3), design (3), stall guard (2), steps] (the gains g_0 set from outside, those
    this law left at its last step, g_0 after its error-energy step, the guard's filtered alpha
    margin and count, the steps since the start)."""
    for i in range(channels.shape[0]):
        j = channels[i]
        b0, smoothing, dead_zone, warmup = parameters[i, 0], parameters[i, 1], parameters[i, 2], parameters[i, 3]
        ratio_min, ratio_max, rate = parameters[i, 4], parameters[i, 5], parameters[i, 6]
        for c in range(3):
            if gains[j, c] != state[i, 5 + c]:  # set from outside since the last step: the new tuned gain
                state[i, 2 + c] = gains[j, c]
                state[i, 8 + c] = gains[j, c]
        held = _stall_held(parameters[i, 13:16], state[i, 11:13], alpha_margin)
        if unsaturated[j] and np.isfinite(e[j]):  # the design gains' error-energy rule (rates 0: fixed)
            _error_energy_step(parameters[i, 7:10], parameters[i, 10], parameters[i, 11], parameters[i, 12], held,
                               state[i, 2:5], state[i, 8:11], gain_min[j], gain_max[j], e[j])
        sign = 1.0 if b0 > 0.0 else -1.0
        if (state[i, 13] >= warmup and unsaturated[j] and np.isfinite(s[j]) and np.isfinite(e[j])
                and abs(e[j]) > dead_zone):
            state[i, 0] += smoothing * (s[j] - state[i, 0])  # low-pass of the identified b
        magnitude = min(max(sign * state[i, 0], abs(b0) / ratio_max), abs(b0) / ratio_min)
        state[i, 0] = sign * magnitude  # projection onto the plant's sign and the ratio bounds
        state[i, 1] += min(max(abs(b0) / magnitude - state[i, 1], -rate), rate)
        for c in range(3):
            gains[j, c] = min(max(state[i, 1] * state[i, 8 + c], gain_min[j, c]), gain_max[j, c])
            state[i, 5 + c] = gains[j, c]
        state[i, 13] += 1.0


class CertaintyEquivalenceLaw(CompiledLaw):
    """Indirect adaptation: the tuned loop gain restored from the identified control effectiveness
    (config.CertaintyEquivalenceAdaptation):

        b_hat += smoothing (s - b_hat)        while |e| > dead_zone and after warmup_samples steps
        b_hat  projected onto sign(b_0) [|b_0| / ratio_max, |b_0| / ratio_min]
        r     += clip(|b_0| / |b_hat| - r, -rate, rate)
        g      = clip(r g_0, gain_min, gain_max)        for g in kp, ki, kd

    and, with ``error_energy``, the design gains g_0 first take the error-energy step of
    LyapunovLaw (leaking back to the gains set from outside), so that a design that leaves
    larger errors than its dead zone is raised as well (config.CertaintyEquivalenceAdaptation).

    Each channel's loop gain is the product of its PID gains and the plant's control
    effectiveness b, the one-step response of the channel's sensitivity_output to its actuator;
    the gains g_0 were tuned for b_0 (``nominal_sensitivity``), so on a vehicle whose b differs
    (a weaker elevator, a heavier airframe, a thrust loss) the certainty-equivalence choice
    g = g_0 b_0 / b_hat gives back the tuned loop gain, with b_hat the drive identifier's
    estimate (``s``, which must carry magnitude as well as sign: ``drive: rls``). Guards: the
    estimate is a low-pass of the identifier's (its noise does not reach the gains), updated
    only while the channel's error leaves the dead zone (no excitation, no information: in calm
    air it holds instead of drifting) and not during the identifier's start-up transient; the
    projection keeps b_hat on the plant's sign and r within [ratio_min, ratio_max] (a wrong-sign
    or vanishing estimate cannot run the gains away); the rate limit bounds how fast the loop
    gain changes; the gain bounds cap the result. g_0 is the gain last set from outside (the
    phase file, a parameter change): the law re-anchors a gain it finds changed since its own
    last step. A channel whose previous output sat on a limit holds its estimate (saturation
    breaks the linear model the identifier fits).
    """

    FIELDS = ("nominal_sensitivity", "smoothing", "dead_zone", "warmup_samples", "ratio_min", "ratio_max", "rate")
    """The config fields, in the constructor's order and as the first columns of ``parameters``."""
    KIND, PARAMETERS, STATE = CERTAINTY_EQUIVALENCE, len(FIELDS) + ERROR_ENERGY_COLUMNS, 14
    KERNEL = _certainty_equivalence_update

    def __init__(self, channels: Sequence[int], nominal_sensitivity, smoothing, dead_zone, warmup_samples,
                 ratio_min, ratio_max, rate) -> None:
        # parameters: FIELDS, then the error energy; state: [b_hat, ratio r = b_0 / b_hat, anchor
        # g_0 (3), last gains (3), design gains (3), the stall guard's filtered alpha margin and
        # sample count, the steps since the start]
        self._own(channels)
        self._set((nominal_sensitivity, smoothing, dead_zone, warmup_samples, ratio_min, ratio_max, rate))
        self._set_error_energy([None] * len(self.channels))
        self.state[:, 0] = self.parameters[:, 0]  # the estimate starts at the nominal vehicle's
        self.state[:, 1] = 1.0  # the gains' scale; the anchor is set from the gains at the first step
        self.state[:, 13] = 0.0  # steps, exact as a float

    def _set(self, values) -> None:
        for column, value in enumerate(values):  # warmup_samples too: integers are exact as floats
            self.parameters[:, column] = np.array(value, dtype=float).reshape(len(self.channels))

    def _set_error_energy(self, configs: Sequence[ErrorEnergy | None]) -> None:
        _set_error_energy_columns(self.parameters[:, len(self.FIELDS):], *_error_energy_parameters(configs))

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[CertaintyEquivalenceAdaptation],
                    sensitivity_clip: float) -> "CertaintyEquivalenceLaw":
        law = cls(channels, *cls._parameters(configs))
        law._set_error_energy([c.error_energy for c in configs])
        return law

    @staticmethod
    def _parameters(configs: Sequence[CertaintyEquivalenceAdaptation]):
        return tuple([getattr(c, name) for c in configs] for name in CertaintyEquivalenceLaw.FIELDS)

    def reconfigure(self, configs: Sequence[CertaintyEquivalenceAdaptation], sensitivity_clip: float) -> None:
        self._set(self._parameters(configs))
        self._set_error_energy([c.error_energy for c in configs])


class FrozenGains(CompiledLaw):
    """No adaptation: the gains stay where they were set (the numbers of MitRule with every
    learning rate 0). KIND NO_KERNEL: the bank does not step it at all."""

    def __init__(self, channels: Sequence[int]) -> None:
        self._own(channels)

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[FrozenAdaptation],
                    sensitivity_clip: float) -> "FrozenGains":
        return cls(channels)

    def reconfigure(self, configs: Sequence[FrozenAdaptation], sensitivity_clip: float) -> None:
        pass


@njit(cache=True, fastmath=False, error_model="numpy")
def adapt(kinds, starts, channels, parameters, state, gains, gain_min, gain_max, e, e1, e2, s, unsaturated,
          alpha_margin):
    """Every compiled law of a bank in one call: law i (``KIND`` ``kinds[i]``) owns the rows
    ``starts[i]:starts[i + 1]`` of ``channels``, ``parameters`` and ``state`` (CompiledLaw.adopt)
    and steps on them with the bank's arrays, as its own ``update`` would."""
    for i in range(kinds.shape[0]):
        kind, rows = kinds[i], slice(starts[i], starts[i + 1])
        if kind == MIT:
            _mit_update(channels[rows], parameters[rows], state[rows], gains, gain_min, gain_max, e, e1, e2, s,
                        unsaturated, alpha_margin)
        elif kind == LYAPUNOV:
            _lyapunov_update(channels[rows], parameters[rows], state[rows], gains, gain_min, gain_max, e, e1, e2, s,
                             unsaturated, alpha_margin)
        elif kind == CERTAINTY_EQUIVALENCE:
            _certainty_equivalence_update(channels[rows], parameters[rows], state[rows], gains, gain_min, gain_max, e,
                                          e1, e2, s, unsaturated, alpha_margin)


LAWS: dict[str, type[MitRule] | type[LyapunovLaw] | type[CertaintyEquivalenceLaw] | type[FrozenGains]] = {
    "mit": MitRule, "lyapunov": LyapunovLaw, "certainty_equivalence": CertaintyEquivalenceLaw, "none": FrozenGains}
"""Law class of each ``law`` of the config's ``adaptation`` union (config.Adaptation)."""


def channels_by_law(configs: Sequence[Adaptation]) -> dict[str, list[int]]:
    """``{law: [channel index, ...]}`` of a bank's per-channel adaptation configs, in first-seen order."""
    groups: dict[str, list[int]] = {}
    for j, cfg in enumerate(configs):
        groups.setdefault(cfg.law, []).append(j)
    return groups


def make_laws(configs: Sequence[Adaptation], sensitivity_clip: float) -> list:
    """One law object per distinct ``law`` among the channels' ``configs`` (channel j = configs[j])."""
    return [LAWS[law].from_config(channels, [configs[j] for j in channels], sensitivity_clip)
            for law, channels in channels_by_law(configs).items()]
