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
(eq 24), each parameter group with its own rate. All outputs are processed at once (arrays
indexed [i, l, m], [i, q, m], [i, j]); there is no per-output loop.
"""
from __future__ import annotations

import numpy as np

from .config import N_INPUTS, N_OUTPUTS, WNNConfig
from .identifier import OnlineIdentifier

# order of the wavelet groups in a parameter row and in the wavelet basis
_W, _A, _B = 0, 1, 2


class WNNIdentifier(OnlineIdentifier):
    """The wavelet-network identifier; ``config`` selects the paper's network or the variant.

    Parameters: one row per output i of the (12, 3L + 4M + N) matrix ``theta.reshape(12, -1)``,
    laid out [w_i (L) | a_i (L) | b_i (L) | c_i (4, M) | d_i (N)]; ``w``, ``a``, ``b`` (12, L),
    ``c`` (12, 4, M) and ``d`` (12, N) are views into it. The gradient buffer has the same
    layout, so its c and d columns are the regressor of eq 20's linear part.
    """

    def __init__(self, config: WNNConfig, seed: int = 0):
        self.config = config
        self.seed = seed
        self.name = "wnn" if (config.wavelet_argument, config.feedback) == ("time", "estimate") else "wnn_sp"
        L, M, N = config.n_wavelets, config.forward_taps, config.feedback_taps
        self._widths = {"w": L, "a": L, "b": L, "c": N_INPUTS * M, "d": N}
        rates = {"w": config.mu_w, "a": config.mu_a, "b": config.mu_b, "c": config.mu_c, "d": config.mu_d}
        self._row_rates = np.concatenate([np.full(width, rates[key]) for key, width in self._widths.items()])
        self._owner = np.repeat(np.arange(N_OUTPUTS), self._row_rates.size)
        self._time_lags = -config.dt_s * np.arange(1, M + 1)  # t(k-m) - t(k), m = 1..M
        super().__init__(config.scaling, config.guard)

    def _views(self, rows: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a (12, row) array: w, a, b, c, d, and wab = [w a b], ab, cd."""
        views, start = {}, 0
        for key, width in self._widths.items():
            views[key] = rows[:, start:start + width]
            start += width
        L = self.config.n_wavelets
        views["c"] = views["c"].reshape(N_OUTPUTS, N_INPUTS, -1)
        views.update(wab=rows[:, : 3 * L], ab=rows[:, L : 3 * L].reshape(N_OUTPUTS, 2, L), cd=rows[:, 3 * L :])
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
        self._source = np.zeros((rows, 1, M))  # s(k-1) .. s(k-M), broadcast over l
        self._fed_back = np.zeros((N_OUTPUTS, cfg.feedback_taps))  # v r(k-1) .. v r(k-N)
        self._last_y_n = np.zeros(N_OUTPUTS)
        self._e_filtered = np.zeros(N_OUTPUTS)
        self._k = 0

    def _bind_views(self) -> None:
        self._rows, self._grad_rows = self.theta.reshape(N_OUTPUTS, -1), self._grad.reshape(N_OUTPUTS, -1)
        self._rates = np.broadcast_to(self._row_rates, self._rows.shape)
        self._p, self._g = self._views(self._rows), self._views(self._grad_rows)
        self.w, self.a, self.b, self.c, self.d = (self._p[key] for key in "wabcd")
        # broadcast views [i, l, m] of the wavelet parameters (they follow theta in place)
        self._w3, self._a3, self._b3 = self.w[:, None, :], self.a[:, :, None], self.b[:, :, None]

    def _start(self, u_n: np.ndarray, y_n: np.ndarray) -> None:
        if self.config.wavelet_argument == "time":
            self._source[0, 0] = self._time_lags
        else:
            self._source[:, 0] = y_n[:, None]
        self._fed_back[:] = self.config.persistent_signal * y_n[:, None]
        self._last_y_n[:] = y_n

    # ----- eq 19-21, 20 ----------------------------------------------------------------------------
    def _predict(self, u_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g = self._g
        tau = (self._source - self._b3) / self._a3  # [i, l, m], eq 19
        gauss = np.exp(-0.5 * tau * tau)
        omega_tau = self.config.morlet_omega * tau
        cos = np.cos(omega_tau)
        h = np.multiply(cos, gauss, out=self._basis[:, _W])  # Morlet h(tau) (wavelets.morlet)
        z = (self._w3 @ h)[:, 0, :]  # z_i(k-m), eq 21
        np.multiply(z[:, None, :], u_n[None, :, None], out=g["c"])  # dy/dc_iqm = z_i(k-m) u_q
        g["d"][:] = self._fed_back  # dy/dd_ij = v r_i(k-j)
        y_hat = np.einsum("ij,ij->i", self._p["cd"], g["cd"])  # eq 20
        sensitivity = (self.c @ z[:, :, None])[:, :, 0]  # d y_hat_i / d u_q = sum_m c_iqm z_i(k-m)
        self._cache = (u_n, tau, omega_tau, cos, gauss)
        return y_hat, sensitivity

    # ----- eq 22-31 ----------------------------------------------------------------------------------
    def gradients(self) -> dict[str, np.ndarray]:
        """d y_hat_i / d theta of the last ``_predict`` (past r and s held fixed), per group.

        dy/dw_il = sum_m beta_im h, dy/da_il = sum_m beta_im w_il h' (-tau / a_il),
        dy/db_il = sum_m beta_im w_il h' (-1 / a_il), with beta_im = sum_q c_iqm u_q;
        dy/dc_iqm = z_i(k-m) u_q; dy/dd_ij = v r_i(k-j). Returned arrays are views into the
        gradient buffer (overwritten by the next update).
        """
        g, basis = self._g, self._basis
        u_n, tau, omega_tau, cos, gauss = self._cache
        minus_dh = np.multiply(  # -h'(tau) (wavelets.morlet_derivative)
            self.config.morlet_omega * np.sin(omega_tau) + tau * cos, gauss, out=basis[:, _B]
        )
        np.multiply(minus_dh, tau, out=basis[:, _A])
        beta = (u_n @ self.c)[:, :, None]  # d y_hat_i / d z_i(k-m), (12, M, 1)
        np.matmul(basis.reshape(N_OUTPUTS, -1, basis.shape[-1]), beta, out=g["wab"][:, :, None])
        g["ab"] *= (self.w / self.a)[:, None, :]
        return g

    def _learn(self, error_n: np.ndarray) -> None:
        rem = self.config.remedies
        if rem.error_filter_alpha > 0.0:
            self._e_filtered = rem.error_filter_alpha * self._e_filtered + (1.0 - rem.error_filter_alpha) * error_n
            error_n = self._e_filtered
        self.gradients()
        grad = self._grad_rows
        # Delta theta = -dE_i/dtheta = e_i dy_hat_i/dtheta (eq 26); theta += mu Delta theta (eqs 27-31)
        step = self._rates * grad * error_n[:, None]
        if rem.normalized:
            step /= (rem.epsilon + np.einsum("ij,ij->i", grad, grad))[:, None]
        if rem.rate_ramp_s > 0.0:
            progress = min(1.0, self._k * self.config.dt_s / rem.rate_ramp_s)
            step *= rem.rate_ramp_start + (1.0 - rem.rate_ramp_start) * progress
        if rem.max_step > 0.0:
            np.clip(step, -rem.max_step, rem.max_step, out=step)
        self._rows += step
        if rem.decay > 0.0:
            self.theta -= rem.decay * (self.theta - self._theta0)
        np.maximum(self.a, self.config.a_min, out=self.a)  # keeps a > 0 (projection)

    def _advance(self, u_n: np.ndarray, y_n: np.ndarray, y_hat_n: np.ndarray) -> None:
        cfg = self.config
        self._k += 1
        if cfg.wavelet_argument == "time":
            np.add(self._time_lags, self._k * cfg.dt_s, out=self._source[0, 0])
        else:
            self._source[:, 0, 1:] = self._source[:, 0, :-1]
            self._source[:, 0, 0] = y_n
        self._fed_back[:, 1:] = self._fed_back[:, :-1]
        self._fed_back[:, 0] = cfg.persistent_signal * (y_hat_n if cfg.feedback == "estimate" else y_n)
        self._last_y_n[:] = y_n

    def _restart_recursion(self, outputs: np.ndarray) -> None:
        self._fed_back[outputs] = self.config.persistent_signal * self._last_y_n[outputs, None]
        self._e_filtered[outputs] = 0.0
