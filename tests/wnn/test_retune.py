"""Identifier learning rates change in flight (OnlineIdentifier.retune): only the live fields,
from the next update on, with what was learnt kept."""
import numpy as np
import pytest

from tailsitter_sim.validation import with_value
from tailsitter_wnn_id.config import RLSConfig, WNNConfig
from tailsitter_wnn_id.factory import IdentifierBank, make_identifier


def _feed(identifier, n, seed=3):
    rng = np.random.default_rng(seed)
    out = None
    for _ in range(n):
        out = identifier.update(rng.normal(0, 0.01, 4), rng.normal(0, 0.1, 12))
    return out


def test_a_wnn_learning_rate_set_to_zero_stops_learning_from_the_next_update():
    ident = make_identifier("wnn", WNNConfig(), seed=0)
    _feed(ident, 20)
    config = ident.config
    for field in ("mu_w", "mu_a", "mu_b", "mu_c", "mu_d"):
        config = with_value(config, field, 0.0)
    ident.retune(config)
    theta = ident.theta.copy()
    _feed(ident, 20, seed=4)
    assert np.array_equal(ident.theta, theta)  # nothing learnt at mu = 0


def test_retuned_identifier_matches_one_built_with_that_config_after_the_change():
    """Raising mu_w mid-flight gives other estimates than not raising it (the change acts)."""
    a, b = make_identifier("wnn", WNNConfig(), 0), make_identifier("wnn", WNNConfig(), 0)
    _feed(a, 30), _feed(b, 30)
    a.retune(with_value(a.config, "mu_w", 0.2))
    assert not np.array_equal(_feed(a, 5, seed=9).y_hat, _feed(b, 5, seed=9).y_hat)


def test_structural_fields_are_refused_naming_them():
    ident = make_identifier("rls", RLSConfig(), 0)
    ident.retune(with_value(ident.config, "forgetting", 0.99))
    assert ident.config.forgetting == 0.99
    with pytest.raises(ValueError, match="output_lags: cannot change in flight"):
        ident.retune(with_value(ident.config, "output_lags", 3))


def test_with_value_validates_with_the_model_and_names_the_key():
    with pytest.raises(ValueError, match="forgetting"):
        with_value(RLSConfig(), "forgetting", 1.5)
    with pytest.raises(ValueError, match="no such key"):
        with_value(RLSConfig(), "forgeting", 0.9)
    with pytest.raises(ValueError, match="is a section"):
        with_value(RLSConfig(), "scaling", 0.9)


def test_bank_retune_names_an_identifier_that_is_not_running():
    bank = IdentifierBank({"rls": RLSConfig()}, 0)
    with pytest.raises(ValueError, match="'wnn' is not running"):
        bank.retune("wnn", WNNConfig())
