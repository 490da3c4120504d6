"""Divergence guard, non-finite inputs and configuration errors."""
import numpy as np
import pytest
from pydantic import ValidationError

from linear_system import SCALING
from tailsitter_wnn_id.config import RLSConfig, WNNConfig
from tailsitter_wnn_id.factory import make_identifier

LMS = {"scaling": SCALING, "mu_w": 0.3, "mu_c": 0.3, "mu_d": 0.3}


class _Outlier:
    """The linear system with one absurd (finite) measurement of every state at step 800."""

    def __init__(self, system, value):
        self.system, self.value = system, value

    def fly(self, identifier, steps):
        x, u, errors = np.zeros(12), np.zeros(4), np.empty((steps, 12))
        for k in range(steps):
            errors[k] = identifier.update(u, np.full(12, self.value) if k == 800 else x).error
            u = self.system.inputs(k)
            x = self.system.A @ x + self.system.B @ u
        return errors


@pytest.mark.parametrize("name", ["wnn", "wnn_sp", "rls"])
def test_guard_fires_on_divergence_and_recovers(linear_system, name):
    config = {"scaling": SCALING} if name == "rls" else LMS
    clean = make_identifier(name, config, seed=0)
    faulty = make_identifier(name, config, seed=0)
    clean_errors = _Outlier(linear_system, 0.0).fly(clean, 1600)
    clean_errors[800] = 0.0
    errors = _Outlier(linear_system, 1e7).fly(faulty, 1600)
    assert faulty.counters["guard_trips"] >= 1 and clean.counters["guard_trips"] == 0
    assert np.all(np.isfinite(faulty.theta))
    late = slice(1300, 1600)  # 5 s after the fault
    rms_faulty = np.sqrt((errors[late] ** 2).mean())
    rms_clean = np.sqrt((clean_errors[late] ** 2).mean())
    assert rms_faulty < 2.0 * rms_clean + 1e-6


def test_guard_restores_only_the_diverged_output(linear_system):
    ident = make_identifier("wnn", LMS, seed=0)
    linear_system.fly([ident], 205)  # the last snapshot is taken at update 200
    good = ident._good_theta.copy()
    ident.theta[np.flatnonzero(ident._owner == 3)[0]] = np.nan
    before = ident.theta.copy()
    ident.update(np.zeros(4), np.zeros(12))
    assert ident.counters["guard_trips"] == 1
    assert np.all(np.isfinite(ident.theta))
    mine = ident._owner == 3
    # output 3 restarted from the snapshot (then learnt one step); the others learnt on
    assert np.abs(ident.theta[mine] - good[mine]).max() < np.abs(before[mine & np.isfinite(before)] - good[mine & np.isfinite(before)]).max() + 1e-2
    assert not np.allclose(ident.theta[~mine], good[~mine])


@pytest.mark.parametrize("name", ["wnn", "wnn_sp", "rls"])
def test_non_finite_inputs_never_enter_the_parameters(name):
    ident = make_identifier(name, None, seed=0)
    first = ident.update(np.full(4, np.nan), np.zeros(12))  # nothing finite seen yet
    assert ident.counters == {"updates": 0, "guard_trips": 0, "rejected_inputs": 1}
    assert np.all(first.y_hat == 0.0) and np.all(first.sensitivity == 0.0)
    for k in range(20):
        ident.update(np.full(4, 0.3), 0.1 * k * np.ones(12))
    y = 2.0 * np.ones(12)
    y[[2, 7]] = [np.nan, np.inf]
    out = ident.update(np.array([0.3, np.nan, 0.3, 0.3]), y)
    assert ident.counters["rejected_inputs"] == 3
    assert np.all(np.isfinite(ident.theta))
    assert np.all(np.isfinite(out.y_hat)) and np.all(np.isfinite(out.error))
    assert out.error[2] == pytest.approx(1.9 - out.y_hat[2])  # held value of y[2]


def test_bad_shapes_and_names_are_named():
    ident = make_identifier("wnn", None, seed=0)
    with pytest.raises(ValueError, match="u_prev"):
        ident.update(np.zeros(3), np.zeros(12))
    with pytest.raises(ValueError, match="y"):
        ident.update(np.zeros(4), np.zeros(13))
    with pytest.raises(ValueError, match="'kalman'"):
        make_identifier("kalman", None, 0)
    with pytest.raises(TypeError, match="RLSConfig"):
        make_identifier("rls", WNNConfig(), 0)


@pytest.mark.parametrize(
    "model, fields, key",
    [
        (WNNConfig, {"mu_w": -1.0}, "mu_w"),
        (WNNConfig, {"n_wavlets": 3}, "n_wavlets"),
        (WNNConfig, {"scaling": {"output_scale": [1.0] * 11}}, "output_scale"),
        (WNNConfig, {"a_init": (0.01, 1.0)}, "a_init"),
        (RLSConfig, {"forgetting": 1.5}, "forgetting"),
        (RLSConfig, {"max_trace": 1e9}, "max_trace"),
    ],
)
def test_config_errors_name_the_key(model, fields, key):
    with pytest.raises(ValidationError, match=key):
        model.model_validate(fields)


def test_variant_defaults_live_in_its_model():
    """A node or runner that validates ``identifiers.run.wnn_sp`` with CONFIG_MODELS gets the variant."""
    from tailsitter_wnn_id.factory import CONFIG_MODELS

    config = CONFIG_MODELS["wnn_sp"].model_validate({"remedies": {"error_filter_alpha": 0.2}})
    ident = make_identifier("wnn_sp", config, seed=0)
    assert (ident.config.wavelet_argument, ident.config.feedback) == ("regressor", "measured")
    assert ident.config.remedies.normalized and ident.config.remedies.error_filter_alpha == 0.2
    assert CONFIG_MODELS["wnn"]().wavelet_argument == "time" and not CONFIG_MODELS["wnn"]().remedies.normalized
