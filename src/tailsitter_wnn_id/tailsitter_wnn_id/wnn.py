"""Online Morlet-wavelet network with an IIR output, MIMO (paper section 4.2, eqs 19-31).

For every output i (the 12 states) and input q (the 4 actuators), in normalised units
(see docs/wnn.md for every choice the paper leaves open):

    tau_il(k-m) = (s_i(k-m) - b_il) / a_il                       daughter-wavelet argument (eq 19)
    z_i(k-m)    = sum_l w_il h(tau_il(k-m))                       hidden signal (eq 21)
    y_hat_i(k)  = sum_q sum_m c_iqm z_i(k-m) u_q + sum_j d_ij v r_i(k-j)        (eq 20)

with m = 1..M, j = 1..N, u_q = u_q(k-1) the newest applied command, s the wavelet argument
(time t, or the normalised measured output for the regressor variant), r the fed-back output
(y_hat for the paper's parallel model, measured y for the series-parallel variant) and v the
persistent signal. The LMS of eqs 22-31 descends E_i = e_i^2 / 2 with e_i = y_i - y_hat_i
(eq 24), each parameter group with its own rate. This class holds the state and the
configuration; the arithmetic of one update is in the compiled ``wnn_kernels`` (its ``update``:
the whole regular update in one call).
"""
from __future__ import annotations

import numpy as np

from tailsitter_sim.frames import STATE_NAMES

from .config import N_INPUTS, N_OUTPUTS, WNNConfig
from . import wnn_kernels as kernels
from .identifier import OnlineIdentifier
from .identifier_kernels import IRREGULAR


class WNNIdentifier(OnlineIdentifier):
    """The wavelet-network identifier; ``config`` selects the paper's network or the variant.

    Parameters: one row per output i of the (12, 3L + 4M + N) matrix ``theta.reshape(12, -1)``,
    laid out [w_i (L) | a_i (L) | b_i (L) | c_i (4, M) | d_i (N)]; ``w``, ``a``, ``b`` (12, L),
    ``c`` (12, 4, M) and ``d`` (12, N) are views into it. The gradient buffer has the same
    layout (its c and d columns are the regressor of eq 20's linear part).
    """

    LIVE_FIELDS = ("mu_w", "mu_a", "mu_b", "mu_c", "mu_d")

    def __init__(self, config: WNNConfig, seed: int = 0):
        self.config = config
        self.seed = seed
        self.name = "wnn" if (config.wavelet_argument, config.feedback) == ("time", "estimate") else "wnn_sp"
        L, M, N = config.n_wavelets, config.forward_taps, config.feedback_taps
        self._widths = {"w": L, "a": L, "b": L, "c": N_INPUTS * M, "d": N}
        self._retuned()
        self._owner = np.repeat(np.arange(N_OUTPUTS), self._row_rates.size)
        self._time_lags = -config.dt_s * np.arange(1, M + 1)  # t(k-m) - t(k), m = 1..M
        self._no_time_lags = np.empty(0)  # the regressor argument's (kernels.advance)
        increments = np.isin(STATE_NAMES, config.increment_outputs)
        super().__init__(config.scaling, config.guard, increments, config.increment_scale)

    def _retuned(self) -> None:
        """The per-parameter learning rates of one output's row (eqs 27-31), from the config."""
        cfg = self.config
        rates = {"w": cfg.mu_w, "a": cfg.mu_a, "b": cfg.mu_b, "c": cfg.mu_c, "d": cfg.mu_d}
        self._row_rates = np.concatenate([np.full(width, rates[key]) for key, width in self._widths.items()])

    def _views(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Named views w, a, b (12, L), c (12, 4, M), d (12, N) of a (12, row) array."""
        views, start = {}, 0
        for key, width in self._widths.items():
            views[key] = rows[:, start:start + width]
            start += width
        views["c"] = views["c"].reshape(N_OUTPUTS, N_INPUTS, -1)
        return views

    def _reset_model(self) -> None:
        cfg = self.config
        rng = np.random.default_rng(self.seed)
        self.theta = np.empty(self._owner.size)
        self._grad = np.zeros_like(self.theta)
        L, M = cfg.n_wavelets, cfg.forward_taps
        # per output: [h, -h' tau, -h'] at every tap (the factors of dy/dw, dy/da, dy/db before w/a)
        self._basis = np.zeros((N_OUTPUTS, 3, L, M))
        self._bind_views()
        s = cfg.param_init_scale
        self.w[:] = rng.uniform(-s, s, self.w.shape)
        self.a[:] = rng.uniform(*cfg.a_init, self.a.shape)
        self.b[:] = rng.uniform(*cfg.b_init, self.b.shape)
        self.c[:] = rng.uniform(-s, s, self.c.shape)
        self.d[:] = rng.uniform(-s / 10.0, s / 10.0, self.d.shape)
        self.d[:, 0] += 1.0  # start near a hold of the last output (docs/wnn.md)
        self._theta0 = self.theta.copy()
        rows = N_OUTPUTS if cfg.wavelet_argument == "regressor" else 1
        self._source = np.zeros((rows, M))  # s(k-1) .. s(k-M)
        self._fed_back = np.zeros((N_OUTPUTS, cfg.feedback_taps))  # v r(k-1) .. v r(k-N)
        self._last_y_n = np.zeros(N_OUTPUTS)
        self._e_filtered = np.zeros(N_OUTPUTS)
        self._k = 0

    def _bind_views(self) -> None:
        self._rows, self._grad_rows = self.theta.reshape(N_OUTPUTS, -1), self._grad.reshape(N_OUTPUTS, -1)
        self._g = self._views(self._grad_rows)
        self.w, self.a, self.b, self.c, self.d = self._views(self._rows).values()

    def _start(self, u_n: np.ndarray, y_n: np.ndarray) -> None:
        if self.config.wavelet_argument == "time":
            self._source[0] = self._time_lags
        else:
            self._source[:] = y_n[:, None]
        self._fed_back[:] = self.config.persistent_signal * y_n[:, None]
        self._last_y_n[:] = y_n

    # ----- eq 19-21, 20 (wnn_kernels.predict) ----------------------------------------------------
    def _predict(self, u_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cfg = self.config
        self._u_n = u_n
        return kernels.predict(self._rows, self._grad_rows, self._basis, self._source, self._fed_back, u_n,
                               cfg.morlet_omega, cfg.n_wavelets, cfg.forward_taps, cfg.feedback_taps)

    # ----- eq 22-31 ----------------------------------------------------------------------------------
    def gradients(self) -> dict[str, np.ndarray]:
        """d y_hat_i / d theta of the last ``_predict`` (past r and s held fixed), per group.

        dy/dw_il = sum_m beta_im h, dy/da_il = sum_m beta_im w_il h' (-tau / a_il),
        dy/db_il = sum_m beta_im w_il h' (-1 / a_il), with beta_im = sum_q c_iqm u_q;
        dy/dc_iqm = z_i(k-m) u_q; dy/dd_ij = v r_i(k-j). Returned arrays are views into the
        gradient buffer (overwritten by the next update).
        """
        kernels.wavelet_gradients(self._rows, self._grad_rows, self._basis, self._u_n,
                                  self.config.n_wavelets, self.config.forward_taps)
        return self._g

    def _learn(self, error_n: np.ndarray) -> None:
        # Delta theta = -dE_i/dtheta = e_i dy_hat_i/dtheta (eq 26); theta += mu Delta theta (eqs 27-31),
        # then the projection a >= a_min (wnn_kernels.learn, the update kernel's own learning step)
        cfg, rem = self.config, self.config.remedies
        kernels.learn(self._rows, self._grad_rows, self._basis, self._u_n, cfg.n_wavelets, cfg.forward_taps,
                      self._row_rates, error_n, self._e_filtered, rem.error_filter_alpha, self._k, cfg.dt_s,
                      rem.rate_ramp_s, rem.rate_ramp_start, rem.normalized, rem.epsilon, rem.stability_limit,
                      rem.max_step, cfg.a_min, rem.decay, self.theta, self._theta0)

    def _advance(self, u_n: np.ndarray, y_n: np.ndarray, y_hat_n: np.ndarray) -> None:
        cfg = self.config
        self._k += 1
        time_lags = self._time_lags if cfg.wavelet_argument == "time" else self._no_time_lags
        kernels.advance(self._source, self._fed_back, self._last_y_n, y_n,
                        y_hat_n if cfg.feedback == "estimate" else y_n, cfg.persistent_signal, time_lags,
                        self._k * cfg.dt_s)

    def _model_arguments(self) -> tuple:
        cfg, rem = self.config, self.config.remedies
        time_lags = self._time_lags if cfg.wavelet_argument == "time" else self._no_time_lags
        return (self._rows, self._grad_rows, self._basis, self._source, self._fed_back,
                cfg.morlet_omega, cfg.n_wavelets, cfg.forward_taps, cfg.feedback_taps, self._row_rates,
                self._e_filtered, rem.error_filter_alpha, rem.rate_ramp_s, rem.rate_ramp_start, cfg.dt_s,
                rem.normalized, rem.epsilon, rem.stability_limit, rem.max_step, cfg.a_min, rem.decay, self._theta0,
                self._last_y_n, cfg.persistent_signal, time_lags, cfg.feedback == "estimate")

    def _regular_update(self, u, y, snapshot, y_hat, error, sensitivity) -> int:
        """``wnn_kernels.update``: the steps of :meth:`_predict`, :meth:`_learn` and
        :meth:`_advance` in one compiled call."""
        status = kernels.update(u, y, snapshot, self._k, *self._update_arguments(), y_hat, error, sensitivity)
        if status != IRREGULAR:
            self._k += 1
        return status

    def _restart_recursion(self, outputs: np.ndarray) -> None:
        self._fed_back[outputs] = self.config.persistent_signal * self._last_y_n[outputs, None]
        self._e_filtered[outputs] = 0.0
