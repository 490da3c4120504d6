"""What every online identifier shares: the output record, input screening, scaling, the guard.

An identifier is updated once per step with ``u_prev`` = u(k-1) (the command applied over
[t_{k-1}, t_k)) and ``y`` = y(k), the paper's 12-state vector ``pn pe pd u v w p q r phi theta
psi`` (m, m/s, rad/s, rad). It returns its estimate y_hat(k) made *before* seeing y(k) (the
a-priori estimate), the error of eq 24 and the sensitivity d y_hat / d u(k-1).

Angles (phi theta psi) are unwrapped before the model sees them (a jump of the measured angle
by about 2 pi is taken as the continuation of the angle), the estimate is returned wrapped to
(-pi, pi] and the error is wrapped too (``wrap_to_pi``). Outputs listed as *increments* are
identified through their per-step change around its first value: the model's target is
``(y(k) - y(k-1) - dy0) / increment_scale`` with ``dy0 = y(1) - y(0)``, and ``y_hat(k) =
y(k-1) + dy0 + increment_scale * (model output)``.
"""
from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from tailsitter_sim.frames import as_vector

from . import identifier_kernels as kernels
from .config import N_INPUTS, N_OUTPUTS, GuardConfig, ScalingConfig

ANGLES = [9, 10, 11]  # phi theta psi in y12
_ANGLES = slice(9, 12)


def wrap_to_pi(angle):
    """Angle(s) in rad wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def _wrap_in_place(angles: np.ndarray) -> None:
    """wrap_to_pi of a view, skipped by one dot product when every |angle| < pi (the hot path)."""
    if not angles @ angles < math.pi**2:
        angles[:] = wrap_to_pi(angles)


@dataclass(slots=True)
class IdentifierOutput:
    """One update's result, in physical units. A value: read it, do not change it (not frozen:
    a frozen dataclass costs about 0.6 us per update to build).

    y_hat: (12,) estimate of y(k); error: (12,) y(k) - y_hat(k) (eq 24);
    sensitivity: (12, 4), entry [i, q] = d y_hat_i / d u_q (unit of state i per rad or per
    throttle unit).
    """

    y_hat: np.ndarray
    error: np.ndarray
    sensitivity: np.ndarray


class OnlineIdentifier(ABC):
    """Base class: screens inputs, normalises around the operating point, runs the guard.

    Subclasses keep all their adaptive parameters in one flat array ``self.theta`` (so the
    guard can check, snapshot and restore them in one operation), the output each parameter
    belongs to in ``self._owner`` (-1: shared by all outputs), and implement the hooks below;
    they work in normalised units only.
    """

    name: str = "identifier"
    LIVE_FIELDS: tuple[str, ...] = ()
    """Config fields that may change in flight (:meth:`retune`): learning rates, forgetting."""

    def __init__(self, scaling: ScalingConfig, guard: GuardConfig, increments: np.ndarray | None = None,
                 increment_scale: float = 1.0):
        """``increments``: (12,) bool, outputs identified through their per-step change, in
        units of ``increment_scale`` (the output's unit per update)."""
        self._increments = np.zeros(N_OUTPUTS, bool) if increments is None else np.asarray(increments, bool)
        self._y_scale = np.where(self._increments, increment_scale, np.asarray(scaling.output_scale, dtype=float))
        self._u_scale = np.asarray(scaling.input_scale, dtype=float)
        self._sensitivity_scale = self._y_scale[:, None] / self._u_scale[None, :]
        self._guard = guard
        # |x_j| <= bound for every j whenever x @ x <= bound^2: a one-operation fast test
        self._max_output_sq = guard.max_output**2
        self._max_param_sq = guard.max_param**2
        self._max_error_sq = guard.max_error**2
        self.theta = np.empty(0)
        # work arrays of the compiled steps (identifier_kernels), overwritten by every update
        self._work_u_n, self._work_y_n = np.empty(N_INPUTS), np.empty(N_OUTPUTS)
        self._work_error_n, self._work_origin = np.empty(N_OUTPUTS), np.empty(N_OUTPUTS)
        self._work = np.empty(3)
        self._rejected = np.zeros(N_OUTPUTS, bool)  # the outputs the guard rejects
        self.reset()

    def __setstate__(self, state: dict) -> None:
        """copy.deepcopy and pickle copy arrays one by one: re-make the parameter views."""
        self.__dict__.update(state)
        self._bind_views()
        self._arguments = None

    # ----- public interface -------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything learnt: fresh parameters, operating point and counters."""
        self.updates = 0
        self.guard_trips = 0
        self.rejected_inputs = 0
        self._u0: np.ndarray | None = None
        self._y0: np.ndarray | None = None
        self._last_u: np.ndarray | None = None
        self._last_y: np.ndarray | None = None
        self._y_prev: np.ndarray | None = None  # y(k-1), angles unwrapped
        self._dy0 = np.zeros(N_OUTPUTS)  # operating point of the increment outputs
        self._reset_model()
        self._good_theta = self.theta.copy()
        self._arguments: tuple | None = None  # the update kernel's (:meth:`_update_arguments`)

    @property
    def counters(self) -> dict[str, int]:
        """updates, divergence-guard trips and rejected (non-finite) inputs since reset."""
        return {"updates": self.updates, "guard_trips": self.guard_trips, "rejected_inputs": self.rejected_inputs}

    def update(self, u_prev, y) -> IdentifierOutput:
        """One online step with u(k-1) (4,) and y(k) (12,); returns the a-priori estimate."""
        return self.update_checked(as_vector(u_prev, N_INPUTS, "u_prev"), as_vector(y, N_OUTPUTS, "y"))

    def update_checked(self, u: np.ndarray, y: np.ndarray) -> IdentifierOutput:
        """:meth:`update` of inputs already checked by ``as_vector`` (float arrays of shape
        (4,) and (12,)): what a bank of identifiers calls, having checked them once for all.

        From the third update on, the model's compiled ``update`` kernel does the regular case
        in one call (:meth:`_regular_update`); inputs to screen or unwrap, and an estimate the
        guard rejects, take the stepwise update (:meth:`_update_stepwise`), which computes the
        same numbers call by call."""
        if self.updates >= 2:  # the operating point is known (samples 0 and 1)
            y_hat, error, sensitivity = np.empty(N_OUTPUTS), np.empty(N_OUTPUTS), np.empty((N_OUTPUTS, N_INPUTS))
            snapshot = (self.updates + 1) % self._guard.snapshot_interval == 0
            status = self._regular_update(u, y, snapshot, y_hat, error, sensitivity)
            if status != kernels.IRREGULAR:
                self._last_u, self._last_y = u, y  # the last finite inputs
                self.updates += 1
                return self._output(status, y_hat, error, sensitivity)
        return self._update_stepwise(u, y)

    def _output(self, status: int, y_hat: np.ndarray, error: np.ndarray, sensitivity: np.ndarray) -> IdentifierOutput:
        """The update's output after ``kernels.finish`` (its ``status`` bits): the parameters
        bounded if they left the norm, the angles of the estimate and error wrapped if needed."""
        if status & kernels.OUT_OF_BOUND:
            self._bound_parameters()
        if status & kernels.WRAP:
            _wrap_in_place(y_hat[_ANGLES])
            _wrap_in_place(error[_ANGLES])
        return IdentifierOutput(y_hat, error, sensitivity)

    def _update_stepwise(self, u: np.ndarray, y: np.ndarray) -> IdentifierOutput:
        """The update call by call, with the rare branches: screening, the first two samples,
        angle unwrapping, a guard trip, wrapping."""
        self._arguments = None  # the arrays of the operating point may be new after this update
        if self._u0 is not None and kernels.regular_inputs(u, y, self._y_prev, self._work):
            self._last_u, self._last_y = u, y  # the last finite inputs
        else:
            u, y = self._screen(u, "_last_u"), self._screen(y, "_last_y")
            if u is None or y is None:  # nothing finite seen yet: nothing can be learnt or estimated
                zeros = np.zeros(N_OUTPUTS)
                return IdentifierOutput(zeros, zeros.copy(), np.zeros((N_OUTPUTS, N_INPUTS)))
            if self._u0 is None:
                self._u0, self._y0, self._y_prev = u.copy(), y.copy(), y.copy()
                self._dy0 = np.zeros(N_OUTPUTS)
                self._start((u - self._u0) / self._u_scale, np.zeros(N_OUTPUTS))
            turn = y[_ANGLES] - self._y_prev[_ANGLES]
            if not turn @ turn < math.pi**2:  # continuous angles: a jump by ~2 pi continues the angle
                y = y.copy()
                y[_ANGLES] = self._y_prev[_ANGLES] + wrap_to_pi(turn)
        if self.updates == 1:  # second sample: the operating point of the increments, y(1) - y(0)
            self._dy0 = np.where(self._increments, y - self._y_prev, 0.0)
        u_n, y_n, error_n, origin = self._work_u_n, self._work_y_n, self._work_error_n, self._work_origin
        kernels.normalise(u, y, self._u0, self._y0, self._y_prev, self._dy0, self._increments, self._u_scale,
                          self._y_scale, u_n, y_n, origin)  # origin: y(k-1) + dy0 on the increments, else y0
        y_hat_n, sens_n = self._predict(u_n)
        guard = self._guard
        if kernels.rejected_outputs(y_n, y_hat_n, error_n, y, self._y_prev, self._y_scale, guard.max_output,
                                    guard.max_error, self._max_output_sq, self._max_error_sq, self._rejected):
            # a runaway estimate, or one further from the measurement than max_error plus the
            # measurement's own step (a jump is no runaway)
            self._trip(np.flatnonzero(self._rejected))
            y_hat_n, sens_n = self._predict(u_n)
            error_n = y_n - y_hat_n
        self._learn(error_n)
        self._advance(u_n, y_n, y_hat_n)
        self.updates += 1
        y_hat, error, sensitivity = np.empty(N_OUTPUTS), np.empty(N_OUTPUTS), np.empty((N_OUTPUTS, N_INPUTS))
        status = kernels.finish(self.theta, self._max_param_sq, self._good_theta,
                                self.updates % self._guard.snapshot_interval == 0, y, self._y_prev, origin,
                                self._y_scale, y_hat_n, sens_n, self._sensitivity_scale, y_hat, error, sensitivity,
                                self._work)  # y_prev = y: the caller may reuse its buffer
        return self._output(status, y_hat, error, sensitivity)

    def retune(self, config) -> None:
        """Take ``config`` (same model) from the next update on; only ``LIVE_FIELDS`` may
        differ from the running configuration (ValueError naming the first other field).
        What was learnt is kept."""
        if type(config) is not type(self.config):
            raise ValueError(f"{self.name}: a {type(self.config).__name__} is needed, got {type(config).__name__}")
        for field in type(config).model_fields:
            if field not in self.LIVE_FIELDS and getattr(config, field) != getattr(self.config, field):
                raise ValueError(f"{field}: cannot change in flight (live: {', '.join(self.LIVE_FIELDS)})")
        self.config = config
        self._retuned()
        self._arguments = None

    def _retuned(self) -> None:
        """Refresh whatever was derived from a live field of ``self.config``."""

    # ----- guard and screening ------------------------------------------------------------
    def _screen(self, value: np.ndarray, last_attr: str) -> np.ndarray | None:
        """Replace non-finite entries by the last finite value of that entry (and count)."""
        if not math.isfinite(value @ value):  # fast test; the element test below decides
            finite = np.isfinite(value)
            if not finite.all():
                self.rejected_inputs += 1
                last = getattr(self, last_attr)
                if last is None:
                    return None
                value = np.where(finite, value, last)
        setattr(self, last_attr, value)
        return value

    def _bound_parameters(self) -> None:
        """The parameters' norm is above the guard's bound: trip the outputs that own a parameter
        beyond max_param (all of them for a shared one), if any."""
        owners = self._owner[~(np.abs(self.theta) <= self._guard.max_param)]
        if owners.size:
            self._trip(np.arange(N_OUTPUTS) if (owners < 0).any() else np.unique(owners))

    def _update_arguments(self) -> tuple:
        """The arguments of the model's ``update`` kernel after (u, y, snapshot) and the model's
        own per-call ones: :meth:`_kernel_arguments`, then :meth:`_model_arguments`. Made once
        and kept in ``self._arguments`` (about 0.7 us of attribute reads a step otherwise) until
        reset, retune, copy or a stepwise update, which may replace an array."""
        if self._arguments is None:
            self._arguments = (*self._kernel_arguments(), *self._model_arguments())
        return self._arguments

    def _kernel_arguments(self) -> tuple:
        """The shared part of :meth:`_update_arguments`, up to the model's arrays
        (``identifier_kernels``: prepare, the guard's test, finish)."""
        guard = self._guard
        return (self._u0, self._y0, self._y_prev, self._dy0, self._increments, self._u_scale, self._y_scale,
                self._work_u_n, self._work_y_n, self._work_origin, self._work, self._work_error_n,
                guard.max_output, guard.max_error, self._max_output_sq, self._max_error_sq, self._rejected,
                self.theta, self._max_param_sq, self._good_theta, self._sensitivity_scale)

    def _trip(self, outputs: np.ndarray) -> None:
        """Divergence guard: restore the last good parameters of ``outputs`` (and the shared
        ones), count it, and restart those outputs' recursion from the measured outputs."""
        self.guard_trips += 1
        mask = np.isin(self._owner, outputs) | (self._owner < 0)
        self.theta[mask] = self._good_theta[mask]
        self._restart_recursion(outputs)

    # ----- model hooks (normalised units) -----------------------------------------------------
    @abstractmethod
    def _reset_model(self) -> None:
        """Fresh parameters in ``self.theta`` (from the seed) and empty histories."""

    @abstractmethod
    def _bind_views(self) -> None:
        """(Re)create the named views into ``self.theta`` (and other buffers)."""

    @abstractmethod
    def _start(self, u_n: np.ndarray, y_n: np.ndarray) -> None:
        """Fill the histories with the first (normalised) sample."""

    @abstractmethod
    def _predict(self, u_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A-priori estimate y_hat_n(k) (12,) and sensitivity d y_hat_n / d u_n (12, 4)."""

    @abstractmethod
    def _learn(self, error_n: np.ndarray) -> None:
        """Adapt ``self.theta`` with the error of the last ``_predict``."""

    @abstractmethod
    def _advance(self, u_n: np.ndarray, y_n: np.ndarray, y_hat_n: np.ndarray) -> None:
        """Shift the histories by one step."""

    @abstractmethod
    def _model_arguments(self) -> tuple:
        """The model's part of :meth:`_update_arguments`: its arrays and settings, in its
        ``update`` kernel's order."""

    @abstractmethod
    def _regular_update(self, u: np.ndarray, y: np.ndarray, snapshot: bool, y_hat: np.ndarray, error: np.ndarray,
                        sensitivity: np.ndarray) -> int:
        """The model's compiled ``update`` kernel with :meth:`_update_arguments` and the
        model's state: the whole update into y_hat, error and sensitivity, or
        ``identifier_kernels.IRREGULAR`` with nothing kept."""

    @abstractmethod
    def _restart_recursion(self, outputs: np.ndarray) -> None:
        """After a guard trip: past estimates of ``outputs`` become the last measured outputs."""
