"""Build an identifier from its name: the one place that maps names to classes and configs."""
from __future__ import annotations

from .config import RLSConfig, WNNConfig
from .identifier import OnlineIdentifier
from .rls import RLSIdentifier
from .wnn import WNNIdentifier

CONFIG_MODELS = {"wnn": WNNConfig, "wnn_sp": WNNConfig, "rls": RLSConfig}


def make_identifier(name: str, config=None, seed: int = 0) -> OnlineIdentifier:
    """``name`` in CONFIG_MODELS; ``config`` a matching model, a dict of its fields, or None (defaults).

    ``wnn`` is the paper-faithful network, ``wnn_sp`` the improved variant (wavelets of the
    measured output, series-parallel feedback) unless ``config`` says otherwise, ``rls`` the
    ARX baseline. The returned identifier's ``name`` is ``name``.
    """
    if name not in CONFIG_MODELS:
        raise ValueError(f"identifier name {name!r}: expected one of {sorted(CONFIG_MODELS)}")
    model = CONFIG_MODELS[name]
    if config is None or isinstance(config, dict):
        fields = dict(config or {})
        if name == "wnn_sp":
            fields = {**WNN_SP_DEFAULTS, **fields}
        config = model.model_validate(fields)
    elif not isinstance(config, model):
        raise TypeError(f"config for identifier {name!r}: expected {model.__name__}, got {type(config).__name__}")
    identifier = WNNIdentifier(config, seed) if model is WNNConfig else RLSIdentifier(config)
    identifier.name = name
    return identifier


# The improved variant (docs/wnn.md): wavelets of the normalised measured output, series-parallel
# feedback, normalised LMS (the paper's "bounded updates" remedy) with the rates that suit it.
WNN_SP_DEFAULTS = {
    "wavelet_argument": "regressor", "feedback": "measured", "a_init": (0.5, 2.0), "b_init": (-1.0, 1.0),
    "mu_w": 1.0, "mu_c": 1.0, "mu_d": 1.0, "mu_a": 0.01, "mu_b": 0.01, "remedies": {"normalized": True},
}
