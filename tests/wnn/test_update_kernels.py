"""The one-call update kernels (rls_kernels.update, wnn_kernels.update) give the stepwise
update's numbers bit for bit: estimates, errors, sensitivities, parameters and counters, over
inputs that also take every rare branch (non-finite inputs, angle jumps, guard trips, wrapping)."""
import copy

import numpy as np
import pytest

from tailsitter_wnn_id.factory import make_identifier

CASES = {
    "rls": ("rls", {}),
    "rls_tight_guard": ("rls", {"guard": {"max_output": 3.0, "max_error": 1.0, "max_param": 60.0},
                                "max_trace": 50.0, "p0": 1.0}),
    "wnn": ("wnn", {}),
    "wnn_sp": ("wnn_sp", {}),
    "wnn_remedies": ("wnn", {"remedies": {"error_filter_alpha": 0.5, "rate_ramp_s": 3.0, "max_step": 0.01,
                                          "decay": 1e-4, "normalized": True}}),
    "wnn_sp_filter_decay": ("wnn_sp", {"remedies": {"error_filter_alpha": 0.3, "stability_limit": 0.0,
                                                    "decay": 1e-3}}),
    "wnn_tight_guard": ("wnn", {"guard": {"max_output": 3.0, "max_error": 2.0, "max_param": 3.0}}),
}


class Stepwise:
    """An identifier whose every update takes the stepwise path."""

    def __init__(self, identifier):
        self.identifier = identifier

    def update(self, u, y):
        ident = self.identifier
        return ident._update_stepwise(np.asarray(u, float), np.asarray(y, float))


def _inputs(seed: int, wild: bool, steps: int):
    """(u, y) pairs: a random walk (wild: many guard trips) or a stable response, with NaN and
    inf inputs, 2 pi angle jumps and output jumps now and then."""
    rng = np.random.default_rng(seed)
    y, u = np.zeros(12), np.array([0.0, 0.0, 0.5, 0.0])
    y[10] = 1.5
    for k in range(steps):
        u = u + 0.02 * rng.standard_normal(4)
        if wild:
            y = y + 0.05 * rng.standard_normal(12) + 0.01 * np.tanh(u).sum()
        else:
            y = 0.98 * y + 0.02 * np.tanh(u).sum() + 0.001 * rng.standard_normal(12)
            y[10] = 1.5 + 0.1 * np.sin(k / 50)
        yk, uk = y.copy(), u.copy()
        if k % 97 == 50:
            yk[3] = np.nan
        if k % 113 == 77:
            uk[1] = np.inf
        if k % 61 == 30:
            yk[11] += 2 * np.pi
        if k % 151 == 99:
            yk[5] += 50.0
        yield uk, yk


@pytest.mark.parametrize("wild", [False, True], ids=["stable", "random_walk"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_one_call_update_equals_the_stepwise_update(case, wild):
    name, config = CASES[case]
    fast = make_identifier(name, config, seed=2)
    slow = Stepwise(make_identifier(name, config, seed=2))
    regular = 0
    for k, (u, y) in enumerate(_inputs(7, wild, 600)):
        if k == 300:  # a copy goes on with the same numbers (the kernel's arguments are re-made)
            fast = copy.deepcopy(fast)
        before = fast.updates
        a, b = fast.update(u, y), slow.update(u, y)
        regular += before >= 2 and fast._arguments is not None
        for got, want in ((a.y_hat, b.y_hat), (a.error, b.error), (a.sensitivity, b.sensitivity)):
            np.testing.assert_array_equal(got, want, err_msg=f"{case} update {k}")
    np.testing.assert_array_equal(fast.theta, slow.identifier.theta)
    assert fast.counters == slow.identifier.counters
    assert 20 < regular < 600 - 20  # both paths were taken (the tight guards trip at most updates)
