"""The Morlet mother wavelet h (paper section 4.2) and its derivative.

h(tau) = cos(omega tau) exp(-tau^2 / 2), the real Morlet wavelet; the daughter wavelets of eq 19
are h((t - b) / a). Both functions broadcast over numpy arrays.
"""
from __future__ import annotations

import numpy as np


def morlet(tau: np.ndarray, omega: float) -> np.ndarray:
    """h(tau) = cos(omega tau) exp(-tau^2 / 2)."""
    return np.cos(omega * tau) * np.exp(-0.5 * tau * tau)


def morlet_derivative(tau: np.ndarray, omega: float) -> np.ndarray:
    """dh/dtau = -(omega sin(omega tau) + tau cos(omega tau)) exp(-tau^2 / 2)."""
    return -(omega * np.sin(omega * tau) + tau * np.cos(omega * tau)) * np.exp(-0.5 * tau * tau)
