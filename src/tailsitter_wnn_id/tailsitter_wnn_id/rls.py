"""Recursive least squares on a MIMO ARX model: the baseline identifier.

In normalised units, with the regressor shared by all 12 outputs

    phi(k)  = [y(k-1) .. y(k-na), u(k-1) .. u(k-nb), 1]            (12 na + 4 nb + 1,)
    y_hat(k) = Theta^T phi(k)                                      a-priori estimate
    K        = P phi / (lambda + phi^T P phi)
    Theta   += K e^T,   e = y(k) - y_hat(k)
    P        = (P - K phi^T P) / lambda

Because phi is common to every output, one covariance P serves all of them and one update
costs a few matrix-vector products. The sensitivity d y_hat / d u(k-1) is the block of Theta
that multiplies u(k-1). The arithmetic of one update is in the compiled ``rls_kernels`` (its
``update``: the whole regular update in one call).
"""
from __future__ import annotations

import numpy as np

from . import rls_kernels as kernels
from .config import N_INPUTS, N_OUTPUTS, RLSConfig
from .identifier import OnlineIdentifier


class RLSIdentifier(OnlineIdentifier):
    """ARX model fitted by exponentially forgetting RLS."""

    name = "rls"
    LIVE_FIELDS = ("forgetting",)

    def __init__(self, config: RLSConfig):
        self.config = config
        self._n_y = N_OUTPUTS * config.output_lags
        self._n_phi = self._n_y + N_INPUTS * config.input_lags + 1
        super().__init__(config.scaling, config.guard)

    def _reset_model(self) -> None:
        cfg = self.config
        # theta holds Theta (n_phi, 12) and P (n_phi, n_phi), so the guard covers both
        self.theta = np.zeros(self._n_phi * N_OUTPUTS + self._n_phi * self._n_phi)
        self._bind_views()
        self.P[:] = cfg.p0 * np.eye(self._n_phi)
        self.Theta[:N_OUTPUTS] = np.eye(N_OUTPUTS)  # start as a hold: y_hat(k) = y(k-1)
        self._owner = np.concatenate([np.tile(np.arange(N_OUTPUTS), self._n_phi), np.full(self._n_phi**2, -1)])
        self._phi = np.zeros(self._n_phi)
        self._phi[-1] = 1.0
        self._P_phi = np.empty(self._n_phi)  # work arrays of the kernels
        self._y_hat_n = np.empty(N_OUTPUTS)
        self._sensitivity_n = np.empty((N_OUTPUTS, N_INPUTS))

    def _bind_views(self) -> None:
        self.Theta = self.theta[: self._n_phi * N_OUTPUTS].reshape(self._n_phi, N_OUTPUTS)
        self.P = self.theta[self._n_phi * N_OUTPUTS :].reshape(self._n_phi, self._n_phi)

    def _start(self, u_n: np.ndarray, y_n: np.ndarray) -> None:
        self._phi[: self._n_y] = np.tile(y_n, self.config.output_lags)
        self._phi[self._n_y : -1] = np.tile(u_n, self.config.input_lags)

    def _predict(self, u_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The returned arrays are the identifier's own, overwritten by the next call."""
        kernels.predict(self._phi, self.Theta, u_n, self._n_y, self._y_hat_n, self._sensitivity_n)
        return self._y_hat_n, self._sensitivity_n

    def _learn(self, error_n: np.ndarray) -> None:
        kernels.learn(self.P, self.Theta, self._phi, error_n, self.config.forgetting, self.config.max_trace,
                      self._P_phi)

    def _advance(self, u_n: np.ndarray, y_n: np.ndarray, y_hat_n: np.ndarray) -> None:
        kernels.advance(self._phi, y_n, self._n_y, N_INPUTS)

    def _model_arguments(self) -> tuple:
        cfg = self.config
        return (self._phi, self.Theta, self.P, self._n_y, cfg.forgetting, cfg.max_trace, self._P_phi,
                self._y_hat_n, self._sensitivity_n)

    def _regular_update(self, u, y, snapshot, y_hat, error, sensitivity) -> int:
        return kernels.update(u, y, snapshot, *self._update_arguments(), y_hat, error, sensitivity)

    def _restart_recursion(self, outputs: np.ndarray) -> None:
        """The ARX regressor holds measured outputs only: nothing to restart."""
