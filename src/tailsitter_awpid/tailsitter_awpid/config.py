"""Configuration of the AWPID controller (pydantic v2; every tunable number lives here).

Units: gains are the per-sample gains of the velocity-form PID of eq 32 (actuator unit per
error unit); angles in rad, positions in m, speeds in m/s, times in s. Unknown keys are
rejected and every error names the bad key. No ROS import: the awpid node rebuilds this model
from its ROS parameters.

What may change in flight (Controller.reconfigure): each model lists its ``live_fields``; a
path is live when every model along it lists the next key. Live: gains, learning rates, gain
bounds, windup memory, sensitivity clip, airspeed filter, and every guidance setpoint, gain and
limit. Fixed at construction (a change is refused): dt_s, gravity, a channel's error
composition, actuator limits, sensitivity output and sign, zero_error_history, the adaptation
law, the guidance kind, the wind observer and the air-data estimator. A field not listed is fixed, so a new one is refused in flight
until its consumer handles a change.
"""
from __future__ import annotations

import math
from typing import Annotated, ClassVar, Literal, Union

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .route import build_path, route_problems

CHANNELS = ("delta_a", "delta_e", "delta_t", "delta_r")
"""Actuator channels u1..u4 in the paper's order."""

Y12_NAMES = ("pn", "pe", "pd", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi")
"""The paper's output vector; the identifier's sensitivity rows are in this order."""

ERROR_NAMES = Y12_NAMES + ("Va", "h", "E", "hdot")
"""Signals a channel's error can be built from (reference minus measurement).

pn pe pd: NED position (m); u v w: body FRD velocity (m/s); p q r: body rates (rad/s);
phi theta psi: body-axis components (about body x, y, z) of the quaternion attitude error
(rad), equal to the Euler-angle errors for small errors in level flight and free of the
Euler singularity at theta = 90 deg; Va: airspeed (m/s, the measured air data through
airspeed.ComplementaryAirspeed, or air_data.AirDataEKF with ``air_data``); h: altitude (m); E: specific total energy as a height (m),
(h_ref - h) + (Va_ref^2 - Va^2) / (2 g), what TECS's throttle tracks; hdot: climb rate (m/s,
up positive, NED -vd), the vertical speed whatever the attitude (body u is the climb rate
only in hover).
"""

ErrorName = Literal[ERROR_NAMES]  # the schema's names, generated from the one declaration
OutputName = Literal[Y12_NAMES]


class StrictModel(BaseModel):
    """Base of every config model: unknown keys, NaN and infinities are errors (a NaN rate
    makes every gain and command NaN), values are validated on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)
    live_fields: ClassVar[frozenset[str]] = frozenset()  # may change in flight (module docstring)


class GainTriple(StrictModel):
    """kp, ki, kd of one channel (eq 32), or a per-gain learning rate / bound (eqs 33-35)."""

    kp: float
    ki: float
    kd: float
    live_fields: ClassVar[frozenset[str]] = frozenset({"kp", "ki", "kd"})

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.kp, self.ki, self.kd)


def _check_nonnegative(rates: GainTriple, field: str) -> None:
    """A law's per-gain rates must be >= 0 (the error names ``field.kp`` etc.)."""
    for name in ("kp", "ki", "kd"):
        if getattr(rates, name) < 0:
            raise ValueError(f"{field}.{name} must be >= 0")


class MitAdaptation(StrictModel):
    """Eqs 33-35, the MIT-rule gradient step of each gain (adaptation.MitRule), one learning
    rate per gain (kp, ki, kd; >= 0, 0 = that gain frozen)."""

    law: Literal["mit"]
    learning_rates: GainTriple
    live_fields: ClassVar[frozenset[str]] = frozenset({"learning_rates"})

    @model_validator(mode="after")
    def _check_rates(self) -> "MitAdaptation":
        _check_nonnegative(self.learning_rates, "learning_rates")
        return self


class StallGuard(StrictModel):
    """Hold of an error-energy step near the level-flight stall limiter
    (ErrorEnergy.stall_guard). The guidance's alpha margin m = max_alpha_rad - alpha (rad, the
    vane's alpha; guidance.Reference.alpha_margin_rad) is low-passed,

        m_f += smoothing (m - m_f)        (m_f = m at the first finite margin)

    and while m_f < ``margin_rad``, or for the first ``warmup_samples`` finite margins (the
    filter settles: a cruise that starts off trim, at alpha 0, reads a large margin at first),
    the step adds no error energy (psi = 0; the leakage still runs). Where the stall limiter sets the pitch reference (theta + max_alpha - alpha) the
    pitch error is max_alpha - alpha, the vane's noisy alpha, not a tracking error: a wing
    trimmed within ``margin_rad`` of the limiter spends much of its flight there
    (docs/control.md). ``smoothing`` per sample (dt / T of the low-pass, in (0, 1]).
    """

    margin_rad: float = Field(gt=0, description="rad: no error energy while the low-passed alpha margin is below")
    smoothing: float = Field(gt=0, le=1, description="per sample, dt / T of the alpha margin's low-pass")
    warmup_samples: int = Field(0, ge=0, description="samples after the first finite margin with no error energy")
    live_fields: ClassVar[frozenset[str]] = frozenset({"margin_rad", "smoothing", "warmup_samples"})


class ErrorEnergy(StrictModel):
    """The error-energy rule (adaptation.LyapunovLaw; also the design-gain adaptation of
    certainty equivalence): each gain's magnitude grows, along the sign of the channel's kp,
    with the channel's normalised squared error and leaks back to the gains last set from
    outside (the phase file, a parameter change):

        psi = max(|e| - dead_zone, 0)^2 / (error_scale^2 + max(|e| - dead_zone, 0)^2)   in [0, 1)
        g  += sign(kp_0) rate_g psi - leakage (g - g_0)

    then clipped to [gain_min, gain_max]. ``rates`` (gain units per sample at psi -> 1, >= 0);
    ``error_scale`` (> 0) and ``dead_zone`` (>= 0) in the channel error's unit; ``leakage``
    per sample (dt / T for a return time constant T; 0.002 = 5 s at 100 Hz); ``stall_guard``
    (StallGuard, optional): no error energy while the wing flies near the stall limiter.
    """

    rates: GainTriple
    error_scale: float = Field(gt=0, description="channel-error unit: psi = 1/2 at this error beyond the dead zone")
    dead_zone: float = Field(0.0, ge=0, description="channel-error unit: no adaptation below this |e|")
    leakage: float = Field(ge=0, lt=1, description="per sample, dt / T of the return to the anchor gains")
    stall_guard: StallGuard | None = None
    live_fields: ClassVar[frozenset[str]] = frozenset({"rates", "error_scale", "dead_zone", "leakage", "stall_guard"})

    @model_validator(mode="after")
    def _check_rates(self) -> "ErrorEnergy":
        _check_nonnegative(self.rates, "rates")
        return self


class LyapunovAdaptation(ErrorEnergy):
    """The error-energy law with leakage (ErrorEnergy, adaptation.LyapunovLaw) on the gains."""

    law: Literal["lyapunov"]


class CertaintyEquivalenceAdaptation(StrictModel):
    """Indirect (certainty-equivalence) adaptation (adaptation.CertaintyEquivalenceLaw): the
    channel's gains are its tuned gains g_0 scaled by b_0 / b_hat, the ratio of the control
    effectiveness the gains were tuned for to the one the drive identifier reports now:

        b_hat += smoothing (s - b_hat)                 only while |e| > dead_zone, after warmup
        b_hat  = sign(b_0) clip(sign(b_0) b_hat, |b_0| / ratio_max, |b_0| / ratio_min)   (projection)
        r     += clip(|b_0| / |b_hat| - r, -rate, rate)                                  (rate limit)
        g      = clip(r g_0, gain_min, gain_max)       for g in kp, ki, kd

    With ``error_energy`` (ErrorEnergy), the design gains g_0 themselves adapt by the
    error-energy rule before the scaling (g_0 leaks back to the gains set from outside and is
    kept in [gain_min, gain_max]): b_0 / b_hat gives back the loop gain the design gains
    meant on a vehicle whose effectiveness changed, the error energy raises a design that
    leaves larger errors than its dead zone (gains that were wrong on the nominal vehicle).

    ``nominal_sensitivity`` b_0: the channel sensitivity s (sensitivity_sign times the
    identifier's d y(k+1)/d u(k), the sensitivity_output's unit per actuator unit) on the
    vehicle the gains were tuned on, non-zero; ``smoothing`` per sample (dt / T of the
    estimate's low-pass, in (0, 1]); ``dead_zone`` in the channel error's unit (below it the
    estimate holds: no excitation, no update); ``warmup_samples``: the estimate holds for this
    many steps after the start (the identifier's own transient); ``ratio_min`` <= 1 <=
    ``ratio_max``: the projection's bounds on r; ``rate``: the most r moves per sample.
    """

    law: Literal["certainty_equivalence"]
    nominal_sensitivity: float = Field(description="sensitivity_output unit per actuator unit, one step")
    smoothing: float = Field(gt=0, le=1, description="per sample, dt / T of the estimate's low-pass")
    dead_zone: float = Field(0.0, ge=0, description="channel-error unit: the estimate holds below this |e|")
    warmup_samples: int = Field(0, ge=0, description="samples after the start during which the estimate holds")
    ratio_min: float = Field(gt=0, le=1, description="lowest gain ratio b_0 / b_hat")
    ratio_max: float = Field(ge=1, description="highest gain ratio b_0 / b_hat")
    rate: float = Field(gt=0, description="largest change of the gain ratio per sample")
    error_energy: ErrorEnergy | None = Field(None, description="the design gains' own adaptation (none: fixed)")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"nominal_sensitivity", "smoothing", "dead_zone", "warmup_samples", "ratio_min", "ratio_max", "rate",
         "error_energy"})

    @model_validator(mode="after")
    def _check_nominal(self) -> "CertaintyEquivalenceAdaptation":
        if self.nominal_sensitivity == 0.0:
            raise ValueError("nominal_sensitivity must be non-zero (its sign is the plant's)")
        return self


class FrozenAdaptation(StrictModel):
    """No adaptation (adaptation.FrozenGains): the gains stay where they were set."""

    law: Literal["none"]


Adaptation = Annotated[Union[MitAdaptation, LyapunovAdaptation, CertaintyEquivalenceAdaptation, FrozenAdaptation],
                       Field(discriminator="law")]
"""A channel's gain adaptation law, chosen by ``law`` (adaptation.LAWS maps it to its class)."""


class ChannelConfig(StrictModel):
    """One actuator's adaptive incremental PID.

    ``error`` maps signal names (ERROR_NAMES) to weights: the channel's scalar error is
    ``sum(weight * (reference - measurement))``. ``sensitivity_output`` names the row of the
    identifier's (12, 4) sensitivity d(y_hat)/d(u) that drives this channel's gain adaptation;
    ``sensitivity_sign`` is the sign with which that output enters the channel error (+1 when
    the error is reference minus that output, -1 when it enters negated). ``windup_memory_s``
    is how long the PID remembers the part of an increment an actuator limit clipped.
    ``zero_error_history`` starts eq 32's e(k-1), e(k-2) at 0 instead of e(0), so an initial
    error gets the proportional (and derivative) response at once instead of only the integral.
    ``adaptation`` is the law that tunes ``gains`` in flight, within [gain_min, gain_max].
    """

    error: dict[ErrorName, float] = Field(min_length=1)
    gains: GainTriple
    adaptation: Adaptation
    gain_min: GainTriple
    gain_max: GainTriple
    limits: tuple[float, float] = Field(description="actuator bounds: rad, or throttle 0..1")
    sensitivity_output: OutputName
    sensitivity_sign: Literal[-1, 1] = 1
    zero_error_history: bool = Field(
        False, description="e(-1) = e(-2) = 0: the first step acts on an initial error at once (P kick)")
    windup_memory_s: float = Field(
        0.0, ge=0, description="s, T_m of the back-calculation anti-windup (pid.py); 0 = clipped memory")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"gains", "adaptation", "gain_min", "gain_max", "windup_memory_s"})

    @model_validator(mode="after")
    def _check_bounds(self) -> "ChannelConfig":
        lo, hi = self.limits
        if not lo < hi:
            raise ValueError(f"limits: lower bound {lo} must be below upper bound {hi}")
        for name in ("kp", "ki", "kd"):
            g, gmin, gmax = (getattr(m, name) for m in (self.gains, self.gain_min, self.gain_max))
            if not gmin <= g <= gmax:
                raise ValueError(
                    f"gains.{name} = {g} lies outside [gain_min.{name}, gain_max.{name}]"
                    f" = [{gmin}, {gmax}]"
                )
        return self


class Channels(StrictModel):
    """The four channels u1..u4 (delta_a, delta_e, delta_t, delta_r)."""

    delta_a: ChannelConfig
    delta_e: ChannelConfig
    delta_t: ChannelConfig
    delta_r: ChannelConfig
    live_fields: ClassVar[frozenset[str]] = frozenset(CHANNELS)

    def ordered(self) -> list[ChannelConfig]:
        return [getattr(self, name) for name in CHANNELS]


class WindEstimator(StrictModel):
    """``controller.wind``: how the wind is estimated (wind.py). ``air_data``: the wind
    triangle of the pitot-static airspeed and vanes against the inertial velocity (cruise);
    ``hover_force``: the aerodynamic acceleration seen in the lean it takes to hold position,
    turned into a wind through the hover drag |a| = k |w|^2 (take-off, landing)."""

    source: Literal["air_data", "hover_force"] = "air_data"
    filter_s: float = Field(1.0, gt=0, description="s, time constant of the estimate (hover: of the observer's double pole)")
    hover_drag_per_mass_per_m: float = Field(
        0.3, gt=0, description="1/m, k of |a_w| = k |w|^2 in hover (vbat broadside: 0.45 N/(m/s)^2 / 1.5 kg)")


class AirDataEstimator(StrictModel):
    """``controller.air_data``: the airspeed from the pitot and vanes fused with the IMU's
    specific force through the vehicle's force model (air_data.py, an extended Kalman filter).
    Absent: the complementary pitot / ground-speed filter of ``airspeed_filter_s`` (airspeed.py).

    The noises are the sensors'; the gust rates are the process noise of the air-relative
    velocity (body x, y, z), what the wind's rate of change adds per square root of a second
    (a Dryden gust of intensity sigma and scale L at airspeed V: sigma sqrt(2 V / L))."""

    vehicle: str = Field(min_length=1, description="the vehicle file whose force model (eq 13, B&M 4.9-4.11) it uses")
    pitot_noise_mps: float = Field(gt=0, description="m/s, standard deviation of the pitot's airspeed per sample")
    vane_noise_rad: float = Field(gt=0, description="rad, standard deviation of the vanes' alpha and beta per sample")
    accel_noise_mps2: float = Field(gt=0, description="m/s^2, standard deviation of the specific force per axis and sample")
    gust_rate_mps_per_sqrt_s: tuple[float, float, float] = Field(
        description="m/s per sqrt(s): random-walk intensity of the air-relative velocity, body x, y, z")
    scale_drift_per_sqrt_s: float = Field(
        ge=0, description="1 per sqrt(s): random-walk intensity of the model's mass and thrust scales")
    initial_scale_sigma: float = Field(ge=0, description="1, standard deviation of the scales at the start (1)")
    fault_window_s: float = Field(gt=0, description="s, time constant of the low-pass of the pitot's innovation")
    fault_threshold_sigma: float = Field(
        gt=0, description="the low-passed innovation beyond this many of its standard deviations: the model is off")
    fault_scale_rate_per_sqrt_s: float = Field(
        ge=0, description="1 per sqrt(s): the scales' random-walk intensity while the model is off")

    @model_validator(mode="after")
    def _positive_gust_rates(self) -> "AirDataEstimator":
        if min(self.gust_rate_mps_per_sqrt_s) <= 0:
            raise ValueError(f"gust_rate_mps_per_sqrt_s: each must be > 0, got {self.gust_rate_mps_per_sqrt_s}")
        return self


class HoverWind(StrictModel):
    """``outer.wind``: hover guidance in wind (guidance.py).

    The estimated aerodynamic acceleration a_w is cancelled by lean (``feedforward``, share
    0..1); the lean limit follows the wind: min(max_lean_rad, max(outer.max_tilt_rad,
    atan(|a_w| / g) + lean_margin_rad)), so the position feedback keeps lean_margin_rad of
    authority beyond what the wind takes. The position gains trade drift against that lean
    explicitly (LQR of the double integrator p'' = g theta with Bryson's weights: a drift of
    drift_scale_m costs as much as a feedback lean of lean_margin_rad): kp_pos = g
    lean_margin_rad / drift_scale_m, kd_pos = sqrt(2 kp_pos). ``weathervane`` turns the heading reference (at most
    weathervane_rate_rps, while |a_w| > weathervane_min_accel_mps2) so that the belly
    (``belly``: the lean goes through the elevator) or the span (``span``: through the rudder)
    faces the wind; ``off`` keeps outer.heading_rad. ``elevator_trim_rad_per_mps2`` feeds the
    elevator the trim of the wind's pitching moment on the belly, c (a_w . z_b) (z_b the belly
    in NED), so that the PID's integral need not find it while the gust rises.
    """

    feedforward: float = Field(1.0, ge=0, le=1, description="share of the estimated wind acceleration cancelled by lean")
    lean_margin_rad: float = Field(gt=0, description="rad of lean beyond the wind's lean left to the position feedback")
    drift_scale_m: float = Field(gt=0, description="m of drift that weighs as much as lean_margin_rad of lean (LQR)")
    max_lean_rad: float = Field(gt=0, lt=1.2, description="rad, cap of the wind-following lean limit")
    weathervane: Literal["off", "belly", "span"] = "off"
    weathervane_rate_rps: float = Field(0.5, gt=0, description="rad/s, fastest turn of the heading reference")
    weathervane_min_accel_mps2: float = Field(
        0.3, ge=0, description="m/s^2: below this estimated wind acceleration the heading holds")
    elevator_trim_rad_per_mps2: float = Field(
        0.0, ge=0, description="rad of elevator per m/s^2 of the estimated wind acceleration along the belly: "
                               "the trim of the wind's pitching moment, fed forward (0: none)")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"feedforward", "lean_margin_rad", "drift_scale_m", "max_lean_rad", "weathervane", "weathervane_rate_rps",
         "weathervane_min_accel_mps2", "elevator_trim_rad_per_mps2"})


class HoverOuterLoop(StrictModel):
    """Hover (body x vertical): horizontal position error -> tilt of the thrust axis.

    a_des = kp_pos * (p_ref - p) + kd_pos * (v_ref - v) in the NED horizontal plane (m/s^2),
    limited to tan(max_tilt_rad) * g; the reference body x axis is along (a_des - g).
    With heading_rate_rps > 0 the heading reference turns (at most that fast, the short way
    modulo 180 deg) so that the belly faces along a_des while |a_des| exceeds
    heading_steer_accel_mps2: the lean then goes through the elevator (71.5 rad/s^2 per rad
    in hover) instead of the rudder (14).
    """

    kp_pos: float | None = Field(None, ge=0, description="1/s^2 (without ``wind``; with it, from the LQR)")
    kd_pos: float | None = Field(None, ge=0, description="1/s (without ``wind``; with it, from the LQR)")
    max_tilt_rad: float = Field(gt=0, lt=1.2)
    heading_rad: float = Field(0.0, description="direction the belly (body z) faces in hover")
    heading_rate_rps: float = Field(
        0.0, ge=0, description="rad/s; > 0 turns the belly toward the demanded acceleration's line (0 = fixed)")
    heading_steer_accel_mps2: float = Field(
        0.5, gt=0, description="m/s^2: below this horizontal demand the heading reference holds")
    wind: HoverWind | None = Field(None, description="wind feed-forward, wind-following lean limit, weathervane")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"kp_pos", "kd_pos", "max_tilt_rad", "heading_rad", "heading_rate_rps", "heading_steer_accel_mps2", "wind"})

    @model_validator(mode="after")
    def _position_gains(self) -> "HoverOuterLoop":
        given = self.kp_pos is not None, self.kd_pos is not None
        if self.wind is None and not all(given):
            raise ValueError("kp_pos and kd_pos are required without wind (with wind they follow from its LQR)")
        if self.wind is not None and any(given):
            raise ValueError("kp_pos, kd_pos: with wind the position gains follow from wind.drift_scale_m and "
                             "wind.lean_margin_rad (LQR); give one or the other")
        if self.wind is not None and self.wind.weathervane != "off" and self.heading_rate_rps > 0:
            raise ValueError("heading_rate_rps > 0 steers the heading along the demand; "
                             "wind.weathervane steers it along the wind: choose one")
        return self

    def position_gains(self, gravity: float) -> tuple[float, float]:
        """(kp_pos 1/s^2, kd_pos 1/s): as given, or with ``wind`` the LQR's (class docstring of HoverWind)."""
        if self.wind is None:
            return self.kp_pos, self.kd_pos
        kp = gravity * self.wind.lean_margin_rad / self.wind.drift_scale_m
        return kp, math.sqrt(2.0 * kp)


class TakeoffGuidance(StrictModel):
    """Vertical climb from the ground to ``target_altitude_m``, holding the start position."""

    kind: Literal["takeoff"]
    target_altitude_m: float = Field(gt=0)
    climb_rate_mps: float = Field(gt=0)
    climb_accel_mps2: float = Field(gt=0, description="ramp of the climb-rate reference")
    outer: HoverOuterLoop
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"target_altitude_m", "climb_rate_mps", "climb_accel_mps2", "outer"})


class TouchdownHold(StrictModel):
    """``touchdown_hold``: the landing's last metres wait until the vehicle is steady over the pad.

    Below ``altitude_m`` (reference altitude) the descent goes on only while the vehicle has
    been steady for ``steady_s``: the lean the estimated wind takes, atan(|a_w| / g), at most
    ``max_wind_lean_rad``, and the horizontal distance from the hold point at most
    ``max_offset_m``. Otherwise the climb-rate reference goes to 0 and the vehicle hovers
    where it is (a go-around in place) until it is steady again. After ``max_wait_s`` of such
    waiting a wind that does not ease holds it less: the gate widens to
    ``max_wind_lean_after_wait_rad`` (None: the offset alone). Once the stand-up for the touchdown has begun
    (``upright_altitude_m``, ``upright_rate_rps``) the landing is committed.
    """

    altitude_m: float = Field(gt=0, description="m: below this reference altitude the descent waits while not steady")
    max_wind_lean_rad: float = Field(gt=0, lt=1.2, description="rad: steady while the estimated wind's lean is below this")
    max_offset_m: float = Field(gt=0, description="m: steady while the horizontal distance from the hold point is below this")
    steady_s: float = Field(ge=0, description="s the vehicle must have been steady before the descent goes on")
    max_wait_s: float | None = Field(
        None, gt=0, description="s of waiting below altitude_m after which the wind gate widens to "
                                "max_wind_lean_after_wait_rad (None: wait for max_wind_lean_rad as long as it takes)")
    max_wind_lean_after_wait_rad: float | None = Field(
        None, gt=0, lt=1.2, description="rad: the wind gate after max_wait_s (None: no wind gate then, the offset alone)")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"altitude_m", "max_wind_lean_rad", "max_offset_m", "steady_s", "max_wait_s", "max_wind_lean_after_wait_rad"})


class LandingGuidance(StrictModel):
    """Vertical descent holding the start position, slowing near the ground, motor cut on contact.

    The climb-rate reference is -descent_rate_mps above flare_altitude_m and
    -touchdown_rate_mps below it (blended linearly in between, no step); once the measured
    h has been <= motor_cut_altitude_m for motor_cut_confirm_steps consecutive steps (so
    that sensor noise near the ground does not cut it early) the throttle is cut to its
    lower limit and adaptation stops. Below upright_altitude_m (measured) the lean is limited
    to upright_max_tilt_rad: the vehicle stands up for the touchdown (tilt criterion) and
    drifts for that short time. With upright_rate_rps the stand-up starts higher in wind:
    below max(upright_altitude_m, touchdown_rate_mps (lean_w - upright_max_tilt_rad) /
    upright_rate_rps), lean_w = atan(|a_w| / g) the lean the estimated wind takes. With
    ``touchdown_hold`` the last metres wait until the vehicle is steady over the pad.
    """

    kind: Literal["landing"]
    descent_rate_mps: float = Field(gt=0)
    flare_altitude_m: float = Field(gt=0)
    touchdown_rate_mps: float = Field(gt=0)
    climb_accel_mps2: float = Field(gt=0, description="ramp of the climb-rate reference")
    motor_cut_altitude_m: float = Field(ge=0)
    motor_cut_confirm_steps: int = Field(ge=1)
    upright_altitude_m: float = Field(
        0.0, ge=0, description="m: below this measured altitude the lean is limited to upright_max_tilt_rad (0 = never)")
    upright_max_tilt_rad: float = Field(0.1, ge=0, description="rad, lean limit for the touchdown")
    hold_position: tuple[float, float] | None = Field(
        None, description="NED north, east (m) held over the descent (the pad); None: the start position")
    upright_rate_rps: float | None = Field(
        None, gt=0, description="rad/s the vehicle stands up at against the wind: the stand-up starts high enough "
                                "to take the wind's lean off at this rate (None: at upright_altitude_m only)")
    touchdown_hold: TouchdownHold | None = Field(
        None, description="wait below its altitude until steady over the pad (None: descend without waiting)")
    outer: HoverOuterLoop
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"descent_rate_mps", "flare_altitude_m", "touchdown_rate_mps", "climb_accel_mps2",
         "motor_cut_altitude_m", "motor_cut_confirm_steps", "upright_altitude_m", "upright_max_tilt_rad",
         "upright_rate_rps", "touchdown_hold", "outer"})


class PitchLoop(StrictModel):
    """What every level flight's longitudinal loop shares (guidance.CruiseHoldGuidance.pitch_reference).

    The pitch reference is theta_trim + an offset of the kind's outer loop (limited to
    max_pitch_offset_rad, then low-passed with time constant pitch_filter_s), and never more
    than theta + (max_alpha_rad - alpha) with alpha the measured angle of attack (a stall
    limiter).
    """

    airspeed_mps: float = Field(gt=0)
    theta_trim_rad: float
    max_pitch_offset_rad: float = Field(gt=0)
    pitch_filter_s: float = Field(
        0.0, ge=0, description="s, first-order low-pass of the pitch offset (0 = none): a smoother reference")
    max_alpha_rad: float = Field(gt=0, description="stall limiter on the pitch reference")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"airspeed_mps", "theta_trim_rad", "max_pitch_offset_rad", "pitch_filter_s", "max_alpha_rad"})


class LevelFlight(PitchLoop):
    """What every straight-and-level cruise shares: airspeed, start altitude and heading held;
    the pitch loop of :class:`PitchLoop`, phi_ref = kp_psi * wrap(psi_ref - psi) (limited)."""

    kp_psi: float = Field(ge=0, description="rad/rad")
    max_bank_rad: float = Field(gt=0)
    live_fields: ClassVar[frozenset[str]] = PitchLoop.live_fields | {"kp_psi", "max_bank_rad"}


class CruiseGuidance(LevelFlight):
    """Cruise with the pitch offset kp_h (h_ref - h) - kd_h hdot - kp_Va (Va_ref - Va)."""

    kind: Literal["cruise"]
    kp_h: float = Field(ge=0, description="rad/m")
    kd_h: float = Field(ge=0, description="rad s/m")
    kp_Va: float = Field(ge=0, description="rad of nose-down per m/s of airspeed deficit")
    live_fields: ClassVar[frozenset[str]] = LevelFlight.live_fields | {"kp_h", "kd_h", "kp_Va"}


class EnergyBalance(StrictModel):
    """The pitch loop of total-energy control (TECS): the pitch flies the energy balance, the
    throttle channel the total energy (its error signal ``E``, config.ERROR_NAMES).

    Specific energies as heights (m): potential h, kinetic Va^2 / (2 g). With the speed weight
    w (0: the pitch holds height only, 2: speed only, 1: both alike) the balance error is
    B = (2 - w) (h_ref - h) - w (Va_ref^2 - Va^2) / (2 g), and the pitch offset
    kp_balance B - kd_balance (2 - w) hdot (the kinetic rate is left out: the derivative of
    the measured airspeed is noise), plus ki_speed times the integral of (Va - Va_ref) dt,
    limited to +-max_speed_integral_rad (ArduPilot's and PX4's TECS integrate the pitch loop:
    at low frequency the pitch holds the speed and the surplus goes into height).
    """

    speed_weight: float = Field(ge=0, le=2, description="w: 0 pitch for height only, 2 for speed only")
    kp_balance: float = Field(ge=0, description="rad of pitch per m of energy-balance error")
    kd_balance: float = Field(ge=0, description="rad s/m, damping on the climb rate")
    ki_speed: float = Field(
        0.0, ge=0, description="rad per m/s per s: the speed integrator, pitch up for the integral of "
                               "(Va - Va_ref) dt (0: none)")
    max_speed_integral_rad: float = Field(0.1, ge=0, description="rad, the integrator's share of the pitch offset at most")
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"speed_weight", "kp_balance", "kd_balance", "ki_speed", "max_speed_integral_rad"})


class TECSCruiseGuidance(LevelFlight, EnergyBalance):
    """Straight-and-level cruise by total-energy control (:class:`EnergyBalance`)."""

    kind: Literal["cruise_tecs"]
    live_fields: ClassVar[frozenset[str]] = LevelFlight.live_fields | EnergyBalance.live_fields


class Waypoint(StrictModel):
    """A route point (NED north, east, m) and the radius of the turn flown at it (m; 0 at the
    first and the last point, which are not turned at)."""

    pn: float
    pe: float
    turn_radius_m: float = Field(0.0, ge=0)


class RouteGuidance(PitchLoop, EnergyBalance):
    """Level flight along straight legs between waypoints, each corner flown as an arc of the
    point's turn radius (route.py), altitude_m held by the cruise's total-energy control
    (:class:`EnergyBalance` on the pitch loop of :class:`PitchLoop`; the throttle channel
    tracks ``E``).

    Lateral guidance (L1, Park et al. 2004): the reference point lies l1_distance_m ahead on
    the path; eta = wrap(chi_path - chi) - asin(cross_track / l1_distance_m) (chi: the course
    over ground), the lateral acceleration a = V^2 kappa + 2 V^2 sin(eta) / L1 (kappa the
    path's curvature), bank phi_ref = atan(a / g) limited to max_bank_rad; the yaw reference
    leads the measured heading by eta (limited to max_yaw_lead_rad), so the rudder helps the
    course and never holds a crab against the wind. Nothing is live: the mission builds each
    mode's controller at the mode's entry and changes none in flight.
    """

    kind: Literal["route"]
    altitude_m: float = Field(gt=0, description="m, held along the route")
    waypoints: list[Waypoint] = Field(min_length=2)
    l1_distance_m: float = Field(gt=0, description="m, look-ahead of the L1 law")
    max_bank_rad: float = Field(gt=0, lt=1.2)
    max_yaw_lead_rad: float = Field(gt=0, description="rad, limit of the yaw reference's lead on the heading")
    live_fields: ClassVar[frozenset[str]] = frozenset()


class TransitionLateralLoop(StrictModel):
    """A transition's hold of the line along its heading through its start: the reference
    attitude is tilted about the horizontal heading axis by
    beta = -(lateral_kp * cross_track + lateral_kd * cross_track_rate), limited to
    max_lateral_tilt_rad (+ tilts the thrust, or in level flight the lift, to the right); the
    same rotation leans the thrust near the vertical and banks the wing near level."""

    lateral_kp: float = Field(ge=0, description="rad/m")
    lateral_kd: float = Field(ge=0, description="rad s/m")
    max_lateral_tilt_rad: float = Field(ge=0, lt=0.8)


class FrontTransitionGuidance(TransitionLateralLoop):
    """Hover -> level flight (tail-sitter front transition, PX4 VT_F_TRANS_DUR-like).

    From the latched start (position, altitude, time t0) the pitch reference falls from 90 deg
    to end_pitch_rad over pitch_over_s (a smoothstep: no rate step at either end), wings level,
    heading heading_rad; the altitude reference stays at the start altitude (the throttle holds
    it while the wing takes over the weight). Then the pitch stays at end_pitch_rad.
    """

    kind: Literal["front_transition"]
    pitch_over_s: float = Field(gt=0, description="s, duration of the pitch-over")
    end_pitch_rad: float = Field(gt=-0.5, lt=1.5, description="rad, pitch at the end of the pitch-over")
    heading_rad: float = Field(description="rad, course of the transition (NED, 0 = north)")


class BackTransitionGuidance(TransitionLateralLoop):
    """Level flight -> hover: the pitch reference rises from the latched pitch to
    90 deg + brake_pitch_rad over pitch_up_s (a smoothstep 3 x^2 - 2 x^3 of the time fraction
    x: no rate step at either end; beyond 90 deg the thrust brakes),
    heading latched, altitude reference the start altitude (the throttle holds it)."""

    kind: Literal["back_transition"]
    pitch_up_s: float = Field(gt=0, description="s")
    brake_pitch_rad: float = Field(ge=0, lt=0.6, description="rad beyond vertical: the thrust brakes")


class HoverHoldGuidance(StrictModel):
    """Hover at altitude_m (None: the start altitude) over a hold point that moves from the
    latched start toward ``target`` (NED north, east, m; None: stays) at approach_speed_mps."""

    kind: Literal["hover"]
    altitude_m: float | None = Field(None, gt=0)
    target: tuple[float, float] | None = None
    approach_speed_mps: float = Field(gt=0, description="m/s, speed of the hold point")
    climb_rate_mps: float = Field(gt=0)
    climb_accel_mps2: float = Field(gt=0, description="ramp of the climb-rate reference")
    outer: HoverOuterLoop


ModeGuidance = Annotated[
    Union[TakeoffGuidance, LandingGuidance, CruiseGuidance, TECSCruiseGuidance, RouteGuidance,
          FrontTransitionGuidance, BackTransitionGuidance, HoverHoldGuidance], Field(discriminator="kind")
]
"""The guidance of one flight mode (guidance.GUIDANCE has a class for each kind)."""


class Pad(StrictModel):
    """Where the mission takes off and lands: NED north, east (m) and the pad's height above
    the ground plane (m; the sim's ground is pd = 0, so a pad below it is unreachable)."""

    pn: float
    pe: float
    h_m: float = Field(0.0, description="m above the ground plane (>= 0)")

    @model_validator(mode="after")
    def _on_or_above_ground(self) -> "Pad":
        if self.h_m < 0.0:
            raise ValueError(f"h_m: {self.h_m} m is below the ground (pd = 0): the pad is unreachable")
        if self.h_m > 0.0:
            raise ValueError(f"h_m: {self.h_m} m: the sim has one ground plane (pd = 0); a raised pad is not modelled")
        return self


class Mode(StrictModel):
    """One flight mode of the mission: its guidance, the channel set that flies it (a name of
    controller.channel_sets, or ``default`` for controller.channels), its wind estimator
    (None: controller.wind; hover modes estimate from the hover force, level flight from the
    air data), its airspeed estimator (None: controller.air_data) and its timeout (s from
    entering the mode; reaching it aborts the mission)."""

    channels: str = "default"
    wind: WindEstimator | None = None
    air_data: AirDataEstimator | None = None
    timeout_s: float = Field(gt=0)


class TakeoffMode(Mode):
    """Vertical climb from the pad; done once |h - target| <= altitude_tolerance_m and the
    speed <= speed_tolerance_mps for settle_s (measured)."""

    guidance: TakeoffGuidance
    altitude_tolerance_m: float = Field(gt=0)
    speed_tolerance_mps: float = Field(gt=0)
    settle_s: float = Field(ge=0)


class FrontTransitionMode(Mode):
    """Done once min_duration_s (PX4 VT_TRANS_MIN_TM-like) have passed, the (filtered)
    airspeed >= transition_airspeed_mps and the wing flies (the vane's alpha <= max_alpha_rad);
    aborts (back to hover) at timeout_s (PX4 VT_TRANS_TIMEOUT) or once the altitude is
    max_altitude_loss_m below the start (quad-chute)."""

    guidance: FrontTransitionGuidance
    transition_airspeed_mps: float = Field(gt=0)
    min_duration_s: float = Field(ge=0)
    max_alpha_rad: float = Field(gt=0)
    max_altitude_loss_m: float = Field(gt=0)


class FixedWingMode(Mode):
    """The route in level flight. Done once the distance to the pad along the last leg is the
    back transition's distance (BackTransitionMode.distance_m); aborts once the altitude is
    max_altitude_loss_m below the route's."""

    guidance: RouteGuidance
    max_altitude_loss_m: float = Field(gt=0)


class BackTransitionMode(Mode):
    """Started distance_m = V^2 / (2 deceleration_mps2) + margin_m before the pad, V the measured
    ground speed (PX4 VT_B_DEC_MSS-like: a tailwind starts it earlier; the configuration check
    takes the route's airspeed, calm air); done once the pitch-up is over and the ground speed <= exit_ground_speed_mps, or
    at timeout_s, which here ends the mode normally (PX4 VT_B_TRANS_DUR) instead of aborting;
    aborts once the altitude is max_altitude_loss_m below the start (quad-chute)."""

    guidance: BackTransitionGuidance
    deceleration_mps2: float = Field(gt=0, description="m/s^2, the mean deceleration measured in the back transition")
    margin_m: float = Field(ge=0)
    exit_ground_speed_mps: float = Field(gt=0)
    max_altitude_loss_m: float = Field(gt=0)
    throttle_from_hover_trim: float = Field(
        0.0, ge=0, le=1, description="the throttle starts from at least this share of the hover trim (the phase's "
                                     "initial_command) instead of the level-flight throttle alone (0): the pitch-up "
                                     "takes the lift before the altitude loop brings the thrust up")

    def distance_m(self, speed_mps: float) -> float:
        """m before the pad at which the back transition starts at ground speed ``speed_mps`` (m/s)."""
        return speed_mps**2 / (2.0 * self.deceleration_mps2) + self.margin_m


class HoverMode(Mode):
    """Hover back to the pad (the guidance's target is the pad); done once within
    capture_radius_m of it at a speed <= speed_tolerance_mps for settle_s."""

    guidance: HoverHoldGuidance
    capture_radius_m: float = Field(gt=0)
    speed_tolerance_mps: float = Field(gt=0)
    settle_s: float = Field(ge=0)


class LandingMode(Mode):
    """Descent onto the pad (the guidance holds the pad); done at the motor cut."""

    guidance: LandingGuidance


class AbortMode(StrictModel):
    """Where an abort goes: hover holding the abort position (the guidance's target is ignored)."""

    channels: str = "default"
    wind: WindEstimator | None = None
    air_data: AirDataEstimator | None = None
    guidance: HoverHoldGuidance


class MissionGuidance(StrictModel):
    """The full VTOL mission (mission.py): takeoff -> front_transition -> fixed_wing ->
    back_transition -> hover -> landing, each a :class:`Mode`; ``abort`` on a timeout or an
    altitude loss. The pad, the route and the altitudes are data here."""

    kind: Literal["mission"]
    pad: Pad
    takeoff: TakeoffMode
    front_transition: FrontTransitionMode
    fixed_wing: FixedWingMode
    back_transition: BackTransitionMode
    hover: HoverMode
    landing: LandingMode
    abort: AbortMode

    def modes(self) -> dict[str, Mode | AbortMode]:
        return {name: getattr(self, name) for name in MISSION_MODES}

    @model_validator(mode="after")
    def _consistent(self) -> "MissionGuidance":
        pad = (self.pad.pn, self.pad.pe)
        last = self.fixed_wing.guidance.waypoints[-1]
        if (last.pn, last.pe) != pad:
            raise ValueError(f"fixed_wing.guidance.waypoints: the last point ({last.pn}, {last.pe}) "
                             f"must be the pad ({pad[0]}, {pad[1]}): the back transition is placed before it")
        if self.hover.guidance.target is not None and tuple(self.hover.guidance.target) != pad:
            raise ValueError(f"hover.guidance.target {self.hover.guidance.target} is not the pad {pad} (leave it out)")
        if self.landing.guidance.hold_position is not None and tuple(self.landing.guidance.hold_position) != pad:
            raise ValueError(f"landing.guidance.hold_position {self.landing.guidance.hold_position} is not the pad {pad} (leave it out)")
        return self


MISSION_MODES = ("takeoff", "front_transition", "fixed_wing", "back_transition", "hover", "landing", "abort")
"""The mission's modes in flying order (``abort``: only after an abort)."""

Guidance = Annotated[
    Union[TakeoffGuidance, LandingGuidance, CruiseGuidance, TECSCruiseGuidance, RouteGuidance,
          FrontTransitionGuidance, BackTransitionGuidance, HoverHoldGuidance, MissionGuidance],
    Field(discriminator="kind")
]


class ControllerConfig(StrictModel):
    """Everything the AWPID controller needs: step, guidance, outer loops and the 4 channels."""

    dt_s: float = Field(gt=0, description="controller period (s), the sim step")
    gravity_mps2: float = Field(9.81, gt=0)
    airspeed_filter_s: float = Field(
        gt=0, description="s, time constant of the wind-along-path low-pass of the airspeed filter (airspeed.py)"
    )
    sensitivity_clip: float = Field(
        gt=0, description="|d(y_hat)/d(u)| is clipped to this before it drives adaptation"
    )
    wind: WindEstimator = WindEstimator()
    air_data: AirDataEstimator | None = Field(
        None, description="the IMU-fused airspeed estimator (air_data.py); None: the complementary filter")
    guidance: Guidance
    channels: Channels
    live_fields: ClassVar[frozenset[str]] = frozenset(
        {"airspeed_filter_s", "sensitivity_clip", "guidance", "channels"})
    channel_sets: dict[str, Channels] = Field(
        default_factory=dict, description="further named channel sets a mission's modes fly with (mission.py)")

    @model_validator(mode="after")
    def _channel_sets_named(self) -> "ControllerConfig":
        if "default" in self.channel_sets:
            raise ValueError("channel_sets: 'default' is the name of controller.channels")
        if isinstance(self.guidance, MissionGuidance):
            for name, mode in self.guidance.modes().items():
                if mode.channels != "default" and mode.channels not in self.channel_sets:
                    raise ValueError(f"guidance.{name}.channels: {mode.channels!r} is not 'default' "
                                     f"nor among channel_sets {sorted(self.channel_sets)}")
        elif self.channel_sets:
            raise ValueError("channel_sets: only a mission (guidance.kind mission) switches channel sets")
        self._route_reachable()
        return self

    def _route_reachable(self) -> None:
        """A route's turns within the bank limit and, in a mission, room for the back transition."""
        guidance, where = self.guidance, "guidance"
        if isinstance(guidance, MissionGuidance):
            guidance, where = self.guidance.fixed_wing.guidance, "guidance.fixed_wing.guidance"
        if not isinstance(guidance, RouteGuidance):
            return
        problems = route_problems(guidance.waypoints, guidance.airspeed_mps, guidance.max_bank_rad,
                                  self.gravity_mps2, where)
        if not problems and isinstance(self.guidance, MissionGuidance):
            last = build_path(guidance.waypoints)[-1]
            distance = self.guidance.back_transition.distance_m(guidance.airspeed_mps)
            if distance > last.length:
                problems.append(f"guidance.back_transition: starts {distance:.1f} m before the pad, beyond the "
                                f"last leg's straight {last.length:.1f} m ({where}.waypoints)")
        if problems:
            raise ValueError("; ".join(problems))

    def air_data_vehicles(self) -> dict[str, str]:
        """The vehicle each air-data estimator's model is of, by its dotted path (``air_data``,
        ``guidance.<mode>.air_data`` in a mission); empty without an estimator."""
        found = {} if self.air_data is None else {"air_data": self.air_data.vehicle}
        if isinstance(self.guidance, MissionGuidance):
            found.update({f"guidance.{name}.air_data": mode.air_data.vehicle
                          for name, mode in self.guidance.modes().items() if mode.air_data is not None})
        return found

    def channels_named(self, name: str) -> Channels:
        """controller.channels for ``default``, else channel_sets[name]."""
        return self.channels if name == "default" else self.channel_sets[name]


def frozen_adaptation(config: ControllerConfig) -> ControllerConfig:
    """``config`` with ``adaptation: {law: none}`` on every channel (of every channel set, in a
    mission): the same controller with its gains held where they start (a campaign's
    ``freeze_adaptation: true`` variant)."""
    data = config.model_dump()
    for channels in (data["channels"], *data["channel_sets"].values()):
        for channel in channels.values():
            channel["adaptation"] = {"law": "none"}
    return ControllerConfig.model_validate(data)


def scaled_gains(config: ControllerConfig, scale: GainTriple) -> ControllerConfig:
    """``config`` with every channel's starting ``gains`` (of every channel set, in a mission)
    multiplied by ``scale`` per gain, the bounds and the adaptation left as they are (a
    campaign variant's ``gain_scale``: a detuned start, e.g. kp and ki x0.5). A scaled gain
    outside its channel's [gain_min, gain_max] is a validation error naming it."""
    data = config.model_dump()
    for channels in (data["channels"], *data["channel_sets"].values()):
        for channel in channels.values():
            channel["gains"] = {name: value * getattr(scale, name) for name, value in channel["gains"].items()}
    return ControllerConfig.model_validate(data)


def is_live(config: BaseModel, path: str) -> bool:
    """Whether the dotted ``path`` (from ``config``, e.g. ``channels.delta_e.gains.kp``) may
    change in flight: every model along it lists the next key in its ``live_fields``."""
    node = config
    for key in path.split("."):
        if not isinstance(node, BaseModel) or key not in node.live_fields:
            return False
        node = getattr(node, key)
    return True


def changed_paths(old: BaseModel, new: BaseModel, prefix: str = "") -> tuple[list[str], list[str]]:
    """(live, fixed): the dotted paths of the fields where ``new`` differs from ``old``, split by
    :func:`is_live`. A model replaced by one of another type (a new guidance kind or adaptation
    law) is a change of its fixed discriminator."""
    live: list[str] = []
    fixed: list[str] = []
    for name in type(old).model_fields:
        path = f"{prefix}{name}"
        before, after = getattr(old, name), getattr(new, name, None)
        if before == after:
            continue
        if name not in old.live_fields:
            fixed.append(path)
        elif isinstance(before, BaseModel) and type(after) is type(before):
            sub_live, sub_fixed = changed_paths(before, after, path + ".")
            live += sub_live
            fixed += sub_fixed
        elif isinstance(before, BaseModel):  # another kind / law: its fixed tag differs
            tags = [f"{path}.{tag}" for tag in type(before).model_fields
                    if tag not in before.live_fields and getattr(before, tag) != getattr(after, tag, None)]
            fixed += tags or [path]
        else:
            live.append(path)
    return live, fixed
