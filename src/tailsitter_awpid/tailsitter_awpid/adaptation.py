"""Gain adaptation laws: what moves each channel's kp, ki, kd between two steps of eq 32.

A law is a class that adapts the gains of the channels it was built for. Its one per-step
call is

    law.update(gains, gain_min, gain_max, e, e1, e2, s, unsaturated)

inputs, all (n,) over the bank's n channels (a law reads only its own): the channel errors
e(k), e(k-1), e(k-2); the sensitivity s(k) = sign * d(y_hat)/d(u) of each channel
(Controller.channel_sensitivity, unclipped: screening it is the law's business); and
``unsaturated``, True where the channel's previous output u(k-1) lies strictly inside its
actuator limits. Output: ``gains`` (n, 3) [kp ki kd] updated in place for its channels,
each kept in [gain_min, gain_max] (n, 3). The PID bank calls it before eq 32 (pid.py), so the
new gains act on u(k), and not at all while adaptation is off (after the landing's motor cut).
``reconfigure(configs, sensitivity_clip)`` takes new values of the law's parameters in flight.

:data:`LAWS` maps each ``law`` of the config's ``adaptation`` union to its class; a new law is
one config model in ``config.Adaptation`` plus one class here (with its own numba kernel if it
needs one), registered in the table. The PID itself is not touched.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from .config import Adaptation, FrozenAdaptation, MitAdaptation


@njit(cache=True, fastmath=False, error_model="numpy")
def _mit_update(channels, mu, gains, gain_min, gain_max, e, e1, e2, s, s_clip, unsaturated):
    """Eqs 33-35 on the rows ``channels`` of ``gains``; ``mu`` (len(channels), 3)."""
    for i in range(channels.shape[0]):
        j = channels[i]
        if unsaturated[j]:  # frozen while the actuator saturates
            r0 = e[j] - e1[j]  # du/dkp, du/dki, du/dkd of eq 32
            r1 = e[j]
            r2 = e[j] - 2.0 * e1[j] + e2[j]
            s_j = min(max(s[j], -s_clip), s_clip) if np.isfinite(s[j]) else 0.0
            gamma = e[j] * s_j  # persistent signal
            gains[j, 0] = min(max(gains[j, 0] + mu[i, 0] * gamma * r0, gain_min[j, 0]), gain_max[j, 0])
            gains[j, 1] = min(max(gains[j, 1] + mu[i, 1] * gamma * r1, gain_min[j, 1]), gain_max[j, 1])
            gains[j, 2] = min(max(gains[j, 2] + mu[i, 2] * gamma * r2, gain_min[j, 2]), gain_max[j, 2])


class MitRule:
    """Eqs 33-35 with the persistent signal Gamma(k) = e(k) s(k) (docs/control.md):

        kp += mu_kp Gamma (e - e1),  ki += mu_ki Gamma e,  kd += mu_kd Gamma (e - 2 e1 + e2)

    each gain then clipped to [gain_min, gain_max]. s is clipped to +-sensitivity_clip and a
    non-finite s counts as 0; a channel whose previous output sat on a limit does not adapt.
    ``learning_rates`` (len(channels), 3): mu_kp, mu_ki, mu_kd per channel (>= 0).
    """

    def __init__(self, channels: Sequence[int], learning_rates, sensitivity_clip: float = np.inf) -> None:
        self.channels = np.array(channels, dtype=np.int64)
        self.learning_rates = np.array(learning_rates, dtype=float).reshape(len(self.channels), 3)
        self.sensitivity_clip = float(sensitivity_clip)

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[MitAdaptation],
                    sensitivity_clip: float) -> "MitRule":
        return cls(channels, [c.learning_rates.as_tuple() for c in configs], sensitivity_clip)

    def reconfigure(self, configs: Sequence[MitAdaptation], sensitivity_clip: float) -> None:
        self.learning_rates[:] = [c.learning_rates.as_tuple() for c in configs]
        self.sensitivity_clip = float(sensitivity_clip)

    def update(self, gains, gain_min, gain_max, e, e1, e2, s, unsaturated) -> None:
        _mit_update(self.channels, self.learning_rates, gains, gain_min, gain_max, e, e1, e2, s,
                    self.sensitivity_clip, unsaturated)


class FrozenGains:
    """No adaptation: the gains stay where they were set (the numbers of MitRule with every
    learning rate 0)."""

    def __init__(self, channels: Sequence[int]) -> None:
        self.channels = np.array(channels, dtype=np.int64)

    @classmethod
    def from_config(cls, channels: Sequence[int], configs: Sequence[FrozenAdaptation],
                    sensitivity_clip: float) -> "FrozenGains":
        return cls(channels)

    def reconfigure(self, configs: Sequence[FrozenAdaptation], sensitivity_clip: float) -> None:
        pass

    def update(self, gains, gain_min, gain_max, e, e1, e2, s, unsaturated) -> None:
        pass


LAWS: dict[str, type[MitRule] | type[FrozenGains]] = {"mit": MitRule, "none": FrozenGains}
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
