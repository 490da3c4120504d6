"""A known linear system is identified to a stated RMS (after a 5 s warm-up at 100 Hz)."""
import numpy as np

from linear_system import SCALING
from tailsitter_wnn_id.factory import make_identifier

STEPS, WARMUP = 2000, 500
# the linear system's states are all first-order lags, none a ramp: every output as a level
LMS = {"scaling": SCALING, "mu_w": 0.3, "mu_c": 0.3, "mu_d": 0.3, "increment_outputs": ()}


def _relative_rms(errors, ys):
    """Per state: RMS of the error after warm-up over the standard deviation of the output."""
    return np.sqrt((errors[WARMUP:] ** 2).mean(axis=0)) / ys[WARMUP:].std(axis=0)


def test_linear_system_is_identified_to_stated_rms(linear_system):
    identifiers = [
        make_identifier("wnn", LMS, seed=0),
        make_identifier("wnn_sp", {**LMS, "remedies": {"normalized": True}}, seed=0),
        make_identifier("rls", {"scaling": SCALING}),
    ]
    errors, ys = linear_system.fly(identifiers, STEPS)
    rls, wnn_sp, wnn = (_relative_rms(errors[n], ys) for n in ("rls", "wnn_sp", "wnn"))
    assert rls.max() < 1e-3  # the ARX structure contains the system: exact up to round-off
    assert wnn_sp.max() < 0.2 and wnn_sp.mean() < 0.1  # measured 0.117 / 0.071
    assert wnn.mean() < 0.8  # measured 0.749 (max 0.94): the paper's parallel network fits poorly (docs/wnn.md)
    assert all(i.counters["guard_trips"] == 0 for i in identifiers)


def test_rls_recovers_the_input_matrix(linear_system):
    rls = make_identifier("rls", {"scaling": SCALING})
    linear_system.fly([rls], 1500)
    sensitivity = rls.update(np.zeros(4), np.zeros(12)).sensitivity
    # to 0.1 % of max |B|: the square waves excite the lagged regressors only nearly independently
    np.testing.assert_allclose(sensitivity, linear_system.B, atol=1e-3 * np.abs(linear_system.B).max())


def test_same_seed_same_numbers_other_seed_other_numbers(linear_system):
    runs = [linear_system.fly([make_identifier("wnn", LMS, seed=s)], 300)[0]["wnn"] for s in (4, 4, 5)]
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])
