"""Configuration models of the identifiers and the excitation (pydantic v2).

These models are the ``identifiers:`` and ``excitation:`` sections of a phase YAML and the ROS
parameters of the wnn_id node. Every field has a default and a unit; unknown keys are errors,
so a misspelt key is reported by name instead of being silently ignored.
"""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator
from tailsitter_sim.frames import STATE_NAMES

N_OUTPUTS = 12
N_INPUTS = 4


class _Strict(BaseModel):
    """Unknown keys, NaN and infinities are errors (a NaN rate would reach every estimate)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ScalingConfig(_Strict):
    """Normalisation of inputs and outputs around the operating point.

    The operating point is the first finite (u, y) pair an identifier sees after ``reset()``;
    the networks work on ``(y - y0) / output_scale`` and ``(u - u0) / input_scale``.
    """

    output_scale: tuple[float, ...] = Field(
        default=(100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2),
        description="per state of y12: m (pn pe pd), m/s (u v w), rad/s (p q r), rad (phi theta psi)",
    )
    input_scale: tuple[float, ...] = Field(
        default=(0.05, 0.05, 0.05, 0.05),
        description="delta_a delta_e delta_r in rad, delta_t in throttle units (0..1)",
    )

    @model_validator(mode="after")
    def _check(self) -> "ScalingConfig":
        if len(self.output_scale) != N_OUTPUTS or min(self.output_scale) <= 0.0:
            raise ValueError(f"output_scale: need {N_OUTPUTS} positive values, got {self.output_scale}")
        if len(self.input_scale) != N_INPUTS or min(self.input_scale) <= 0.0:
            raise ValueError(f"input_scale: need {N_INPUTS} positive values, got {self.input_scale}")
        return self


class GuardConfig(_Strict):
    """Divergence guard (always on): restore the last good parameters when tripped."""

    max_param: float = Field(1e4, gt=0.0, description="bound on |each adaptive parameter| (normalised units)")
    max_output: float = Field(100.0, gt=0.0, description="bound on |each estimate| in normalised units")
    max_error: float = Field(
        10.0, gt=0.0, description="bound on |each a-priori error y_n - y_hat_n| beyond the measurement's own step |y_n(k) - y_n(k-1)|, normalised units (a runaway estimate)"
    )
    snapshot_interval: int = Field(10, ge=1, description="updates between snapshots of good parameters")


class RemediesConfig(_Strict):
    """The paper's remedies for its transients (sections 5 and 6) and the LMS stability bound.

    The paper's remedies (error filter, rate ramp, step bound, decay, normalised LMS) are off
    by default; ``stability_limit`` is on by default (1.0; 0 turns it off), docs/wnn.md.
    """

    error_filter_alpha: float = Field(
        0.0, ge=0.0, lt=1.0, description="first-order low-pass on the error used for learning: e_f = alpha e_f + (1 - alpha) e (0 = off)"
    )
    rate_ramp_s: float = Field(0.0, ge=0.0, description="s; learning rates ramp linearly from rate_ramp_start to 1x over this time (0 = off)")
    rate_ramp_start: float = Field(0.1, gt=0.0, le=1.0, description="learning-rate factor at reset when rate_ramp_s > 0")
    max_step: float = Field(0.0, ge=0.0, description="bound on |change| of each parameter per update (0 = off)")
    decay: float = Field(0.0, ge=0.0, lt=1.0, description="per-update decay of the parameters towards their initial values (0 = off)")
    normalized: bool = Field(False, description="normalised LMS: output i's step is divided by epsilon + |d y_hat_i / d theta|^2")
    epsilon: float = Field(0.01, gt=0.0, description="regulariser of the normalised LMS (normalised units squared)")
    stability_limit: float = Field(
        1.0, ge=0.0, lt=2.0,
        description="bound on output i's LMS stability number sum_r mu_r g_ir^2 (plain LMS diverges above 2): "
        "a larger step is scaled down to it; inactive while plain LMS is stable (0 = off)",
    )


class WNNConfig(_Strict):
    """Morlet-wavelet network with IIR output (paper eqs 19-31).

    ``wavelet_argument`` and ``feedback`` select the paper-faithful network (``time``,
    ``estimate``) or the improved variant (``regressor``, ``measured``); see docs/wnn.md.
    """

    n_wavelets: int = Field(3, ge=1, description="L, daughter wavelets per output (paper: 3)")
    forward_taps: int = Field(2, ge=1, description="M, taps c on z(k-1)..z(k-M) (eq 20)")
    feedback_taps: int = Field(2, ge=1, description="N, taps d on past outputs (eq 20)")
    morlet_omega: float = Field(5.0, gt=0.0, description="Morlet carrier frequency: h(t) = cos(omega t) exp(-t^2/2)")
    dt_s: float = Field(0.01, gt=0.0, description="s, update period (the time argument of the wavelets)")
    wavelet_argument: Literal["time", "regressor"] = "time"
    feedback: Literal["estimate", "measured"] = "estimate"
    persistent_signal: float = Field(1.0, description="v(k) of eq 20 (constant)")
    mu_w: float = Field(0.02, ge=0.0, description="learning rate of w (eq 27)")
    mu_a: float = Field(0.002, ge=0.0, description="learning rate of a (eq 28)")
    mu_b: float = Field(0.002, ge=0.0, description="learning rate of b (eq 29)")
    mu_c: float = Field(0.02, ge=0.0, description="learning rate of c (eq 30)")
    mu_d: float = Field(0.02, ge=0.0, description="learning rate of d (eq 31)")
    a_min: float = Field(0.05, gt=0.0, description="floor that keeps the dilation a > 0 (s for time, normalised for regressor)")
    a_init: tuple[float, float] = Field((1.0, 5.0), description="uniform range of the initial dilation a")
    b_init: tuple[float, float] = Field((0.0, 10.0), description="uniform range of the initial translation b")
    param_init_scale: float = Field(0.1, gt=0.0, description="w and c start uniform in +-this; d starts at [1, 0, ...] plus +-this/10")
    increment_outputs: tuple[str, ...] = Field(
        ("pn", "pe", "pd"), description="outputs identified through their per-step change y(k) - y(k-1) (docs/wnn.md)"
    )
    increment_scale: float = Field(0.1, gt=0.0, description="normalisation of the increments, output unit per update (m)")
    scaling: ScalingConfig = ScalingConfig()
    remedies: RemediesConfig = RemediesConfig()
    guard: GuardConfig = GuardConfig()

    @model_validator(mode="after")
    def _check(self) -> "WNNConfig":
        if not 0.0 < self.a_init[0] <= self.a_init[1]:
            raise ValueError(f"a_init: need 0 < low <= high, got {self.a_init}")
        if self.a_init[0] < self.a_min:
            raise ValueError(f"a_init: low {self.a_init[0]} is below a_min {self.a_min}")
        if self.b_init[0] > self.b_init[1]:
            raise ValueError(f"b_init: need low <= high, got {self.b_init}")
        unknown = set(self.increment_outputs) - set(STATE_NAMES)
        if unknown:
            raise ValueError(f"increment_outputs: unknown state(s) {sorted(unknown)}, expected names of {STATE_NAMES}")
        return self


# defaults of the variant that differ from the paper network's (normalised units)
_VARIANT_DEFAULTS = {
    "wavelet_argument": "regressor", "feedback": "measured", "a_init": (0.5, 2.0), "b_init": (-1.0, 1.0),
    "mu_w": 1.0, "mu_a": 0.01, "mu_b": 0.01, "mu_c": 1.0, "mu_d": 1.0,
}


class WNNSPConfig(WNNConfig):
    """The improved variant ``wnn_sp`` (docs/wnn.md): the same network and keys, with wavelets
    of the normalised measured output, series-parallel feedback and normalised LMS (the
    paper's "bounded updates" remedy) by default, and the rates and ranges that suit them."""

    @model_validator(mode="before")
    @classmethod
    def _variant_defaults(cls, data):
        if not isinstance(data, dict):
            return data
        remedies = data.get("remedies", {})
        if isinstance(remedies, dict):
            remedies = {"normalized": True, **remedies}
        return {**_VARIANT_DEFAULTS, **data, "remedies": remedies}


class RLSConfig(_Strict):
    """Recursive least squares on an ARX model (the baseline)."""

    output_lags: int = Field(2, ge=1, description="na: y(k-1)..y(k-na) of all 12 states in the regressor")
    input_lags: int = Field(2, ge=1, description="nb: u(k-1)..u(k-nb) of all 4 inputs in the regressor")
    forgetting: float = Field(0.995, gt=0.0, le=1.0, description="lambda, exponential forgetting per update")
    p0: float = Field(100.0, gt=0.0, description="initial covariance P = p0 I")
    max_trace: float = Field(5e3, gt=0.0, description="covariance trace bound (anti wind-up): P is scaled down above it")
    scaling: ScalingConfig = ScalingConfig()
    guard: GuardConfig = GuardConfig()

    @model_validator(mode="after")
    def _check(self) -> "RLSConfig":
        # P is part of the guarded parameters; for a symmetric positive P, |P_ij| <= trace(P)
        if self.max_trace > self.guard.max_param:
            raise ValueError(f"max_trace {self.max_trace} exceeds guard.max_param {self.guard.max_param}")
        if self.p0 * (N_OUTPUTS * self.output_lags + N_INPUTS * self.input_lags + 1) > self.max_trace:
            raise ValueError(f"p0 {self.p0}: initial trace exceeds max_trace {self.max_trace}")
        return self
