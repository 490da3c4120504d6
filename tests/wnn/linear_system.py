"""A known, stable, linear MIMO system for the identifier tests (imported by conftest and tests)."""
import numpy as np

SCALING = {"output_scale": [0.05] * 12, "input_scale": [0.05] * 4}


class LinearSystem:
    """x(k+1) = A x(k) + B u(k), y = x: 12 decoupled first-order states (poles 0.9..0.99)
    driven by 4 inputs through a dense B (seeded)."""

    def __init__(self, seed: int = 0):
        rng = np.random.default_rng(seed)
        self.A = np.diag(rng.uniform(0.9, 0.99, 12))
        self.B = 0.05 * rng.standard_normal((12, 4))

    def inputs(self, k: int) -> np.ndarray:
        """Square waves of four phases, amplitude 0.05."""
        return 0.05 * np.sign(np.sin(0.3 * k + np.arange(4)))

    def fly(self, identifiers, steps: int):
        """Run every identifier online; return ({name: errors (steps, 12)}, outputs (steps, 12))."""
        x, u = np.zeros(12), np.zeros(4)
        errors = {ident.name: np.empty((steps, 12)) for ident in identifiers}
        ys = np.empty((steps, 12))
        for k in range(steps):
            ys[k] = x
            for ident in identifiers:
                errors[ident.name][k] = ident.update(u, x).error
            u = self.inputs(k)
            x = self.A @ x + self.B @ u
        return errors, ys
