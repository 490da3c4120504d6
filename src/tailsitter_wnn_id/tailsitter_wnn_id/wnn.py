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

# order of the wavelet groups in theta: [i, group, l]
_W, _A, _B = 0, 1, 2


class WNNIdentifier(OnlineIdentifier):
    """The wavelet-network identifier; ``config`` selects the paper's network or the variant.

    Parameters (views into the flat ``theta``): ``w``, ``a``, ``b`` (12, L), ``c`` (12, 4, M),
    ``d`` (12, N).
    """

    def __init__(self, config: WNNConfig, seed: int = 0):
        self.config = config
        self.seed = seed
        self.name = "wnn" if (config.wavelet_argument, config.feedback) == ("time", "estimate") else "wnn_sp"
        P, Q, L, M, N = N_OUTPUTS, N_INPUTS, config.n_wavelets, config.forward_taps, config.feedback_taps
        self._shapes = {"wab": (P, 3, L), "c": (P, Q, M), "d": (P, N)}
        wab_rates = np.broadcast_to(np.array([config.mu_w, config.mu_a, config.mu_b])[None, :, None], (P, 3, L))
        self._rates = np.concatenate(
            [wab_rates.ravel(), np.full(P * Q * M, config.mu_c), np.full(P * N, config.mu_d)]
        )
        # output index i of every parameter, so that e_i scales its gradients in one operation
        self._owner = np.concatenate(
            [np.repeat(np.arange(P), int(np.prod(shape[1:]))) for shape in self._shapes.values()]
        )
        super().__init__(config.scaling, config.guard)

    def _views(self, flat: np.ndarray) -> dict[str, np.ndarray]:
        """Named views of a flat parameter-sized array: wab (12, 3, L), w, a, b, c, d."""
        views, start = {}, 0
        for key, shape in self._shapes.items():
            size = int(np.prod(shape))
            views[key] = flat[start:start + size].reshape(shape)
            start += size
        wab = views["wab"]
        views.update(w=wab[:, _W], a=wab[:, _A], b=wab[:, _B])
        return views

    def _reset_model(self) -> None:
        cfg = self.config
        rng = np.random.default_rng(self.seed)
        self.theta = np.empty(self._rates.size)
        self._grad = np.zeros_like(self.theta)
        p, self._g = self._views(self.theta), self._views(self._grad)
        self.w, self.a, self.b, self.c, self.d = p["w"], p["a"], p["b"], p["c"], p["d"]
        s = cfg.param_init_scale
        self.w[:] = rng.uniform(-s, s, self.w.shape)
        self.a[:] = rng.uniform(*cfg.a_init, self.a.shape)
        self.b[:] = rng.uniform(*cfg.b_init, self.b.shape)
        self.c[:] = rng.uniform(-s, s, self.c.shape)
        self.d[:] = rng.uniform(-s / 10.0, s / 10.0, self.d.shape)
        self.d[:, 0] += 1.0  # start near a hold of the last output (docs/wnn.md)
        self._theta0 = self.theta.copy()
        M, N, L = cfg.forward_taps, cfg.feedback_taps, cfg.n_wavelets
        # broadcast views [i, l, m] of the wavelet parameters (they follow theta in place)
        self._w3, self._a3, self._b3 = self.w[:, None, :], self.a[:, :, None], self.b[:, :, None]
        rows = N_OUTPUTS if cfg.wavelet_argument == "regressor" else 1
        self._source = np.zeros((rows, 1, M))  # s(k-1) .. s(k-M), broadcast over l
        self._fed_back = np.zeros((N_OUTPUTS, N))  # v r(k-1) .. v r(k-N)
        # per output and tap: [h, -h' tau, -h'] (the factors of dy/dw, dy/da, dy/db before w/a)
        self._basis = np.zeros((N_OUTPUTS, 3, L, M))
        self._last_y_n = np.zeros(N_OUTPUTS)
        self._e_filtered = np.zeros(N_OUTPUTS)
        self._k = 0

    def _start(self, u_n: np.ndarray, y_n: np.ndarray) -> None:
        cfg = self.config
        if cfg.wavelet_argument == "time":
            self._source[0, 0] = -cfg.dt_s * np.arange(1, cfg.forward_taps + 1)
        else:
            self._source[:, 0] = y_n[:, None]
        self._fed_back[:] = cfg.persistent_signal * y_n[:, None]
        self._last_y_n[:] = y_n

    # ----- eq 19-21, 20 ----------------------------------------------------------------------------
    def _predict(self, u_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau = (self._source - self._b3) / self._a3  # [i, l, m], eq 19
        gauss = np.exp(-0.5 * tau * tau)
        omega_tau = self.config.morlet_omega * tau
        cos = np.cos(omega_tau)
        h = np.multiply(cos, gauss, out=self._basis[:, _W])  # Morlet h(tau) (wavelets.morlet)
        z = (self._w3 @ h)[:, 0, :]  # z_i(k-m), eq 21
        sensitivity = (self.c @ z[:, :, None])[:, :, 0]  # d y_hat_i / d u_q = sum_m c_iqm z_i(k-m)
        y_hat = sensitivity @ u_n + (self.d * self._fed_back).sum(axis=1)  # eq 20
        self._cache = (u_n, tau, omega_tau, cos, gauss, z)
        return y_hat, sensitivity

    # ----- eq 22-31 ----------------------------------------------------------------------------------
    def gradients(self) -> dict[str, np.ndarray]:
        """d y_hat_i / d theta of the last ``_predict`` (past r and s held fixed), per group.

        dy/dw_il = sum_m beta_im h, dy/da_il = sum_m beta_im w_il h' (-tau / a_il),
        dy/db_il = sum_m beta_im w_il h' (-1 / a_il), with beta_im = sum_q c_iqm u_q;
        dy/dc_iqm = z_i(k-m) u_q; dy/dd_ij = v r_i(k-j). Returned arrays are views into the
        flat gradient buffer (overwritten by the next call).
        """
        g, basis = self._g, self._basis
        u_n, tau, omega_tau, cos, gauss, z = self._cache
        minus_dh = np.multiply(  # -h'(tau) (wavelets.morlet_derivative)
            self.config.morlet_omega * np.sin(omega_tau) + tau * cos, gauss, out=basis[:, _B]
        )
        np.multiply(minus_dh, tau, out=basis[:, _A])
        beta = (u_n @ self.c)[:, :, None]  # d y_hat_i / d z_i(k-m), (12, M, 1)
        np.matmul(basis.reshape(N_OUTPUTS, -1, basis.shape[-1]), beta, out=g["wab"].reshape(N_OUTPUTS, -1, 1))
        g["wab"][:, _A:] *= (self.w / self.a)[:, None, :]
        np.multiply(z[:, None, :], u_n[None, :, None], out=g["c"])
        g["d"][:] = self._fed_back
        return g

    def _learn(self, error_n: np.ndarray) -> None:
        rem = self.config.remedies
        if rem.error_filter_alpha > 0.0:
            self._e_filtered = rem.error_filter_alpha * self._e_filtered + (1.0 - rem.error_filter_alpha) * error_n
            error_n = self._e_filtered
        self.gradients()
        # Delta theta = -dE_i/dtheta = e_i dy_hat_i/dtheta (eq 26); theta += mu Delta theta (eqs 27-31)
        step = self._rates * self._grad * error_n[self._owner]
        if rem.normalized:
            step /= (1.0 + np.bincount(self._owner, weights=self._grad * self._grad, minlength=N_OUTPUTS))[self._owner]
        if rem.rate_ramp_s > 0.0:
            progress = min(1.0, self._k * self.config.dt_s / rem.rate_ramp_s)
            step *= rem.rate_ramp_start + (1.0 - rem.rate_ramp_start) * progress
        if rem.max_step > 0.0:
            np.clip(step, -rem.max_step, rem.max_step, out=step)
        self.theta += step
        if rem.decay > 0.0:
            self.theta -= rem.decay * (self.theta - self._theta0)
        np.maximum(self.a, self.config.a_min, out=self.a)  # keeps a > 0 (projection)

    def _advance(self, u_n: np.ndarray, y_n: np.ndarray, y_hat_n: np.ndarray) -> None:
        cfg = self.config
        self._k += 1
        self._source[:, 0, 1:] = self._source[:, 0, :-1]
        self._source[:, 0, 0] = (self._k - 1) * cfg.dt_s if cfg.wavelet_argument == "time" else y_n
        self._fed_back[:, 1:] = self._fed_back[:, :-1]
        self._fed_back[:, 0] = cfg.persistent_signal * (y_hat_n if cfg.feedback == "estimate" else y_n)
        self._last_y_n[:] = y_n

    def _restart_recursion(self, outputs: np.ndarray) -> None:
        self._fed_back[outputs] = self.config.persistent_signal * self._last_y_n[outputs, None]
        self._e_filtered[outputs] = 0.0
