"""Build an identifier from its name: the one place that maps names to classes and configs."""
from __future__ import annotations

from pydantic import ValidationError
from tailsitter_sim.frames import as_vector
from tailsitter_sim.validation import error_lines

from .config import N_INPUTS, N_OUTPUTS, RLSConfig, WNNConfig, WNNSPConfig
from .identifier import OnlineIdentifier
from .rls import RLSIdentifier
from .wnn import WNNIdentifier

CONFIG_MODELS = {"wnn": WNNConfig, "wnn_sp": WNNSPConfig, "rls": RLSConfig}


def identifier_configs(section: dict, prefix: str = "identifiers") -> dict:
    """Validate a ``{name: fields}`` section into ``{name: CONFIG_MODELS[name] instance}``.

    ValueError naming ``<prefix>.<name>`` and the bad key for an unknown name or a bad field.
    """
    configs = {}
    for name, fields in section.items():
        if name not in CONFIG_MODELS:
            raise ValueError(f"{prefix}.{name}: unknown identifier, expected one of {sorted(CONFIG_MODELS)}")
        try:
            configs[name] = CONFIG_MODELS[name].model_validate(fields or {})
        except ValidationError as err:
            raise ValueError("; ".join(error_lines(err, (prefix, name)))) from None
    return configs


def check_update_periods(configs: dict, rate_hz: float, prefix: str = "identifiers") -> None:
    """ValueError naming ``<prefix>.<name>.dt_s`` for a network whose update period (the time
    argument of its wavelets) is not the sim's step 1 / ``rate_hz``."""
    for name, config in configs.items():
        if isinstance(config, WNNConfig) and abs(config.dt_s * rate_hz - 1.0) > 1e-9:
            raise ValueError(f"{prefix}.{name}.dt_s {config.dt_s} s is not 1 / sim.rate_hz "
                             f"({rate_hz} Hz)")


def make_identifier(name: str, config=None, seed: int = 0) -> OnlineIdentifier:
    """``name`` in CONFIG_MODELS; ``config`` a matching model, a dict of its fields, or None (defaults).

    ``wnn`` is the paper-faithful network (WNNConfig), ``wnn_sp`` the improved variant
    (WNNSPConfig: the same network with other defaults), ``rls`` the ARX baseline (RLSConfig).
    The returned identifier's ``name`` is ``name``.
    """
    if name not in CONFIG_MODELS:
        raise ValueError(f"identifier name {name!r}: expected one of {sorted(CONFIG_MODELS)}")
    model = CONFIG_MODELS[name]
    if config is None or isinstance(config, dict):
        config = model.model_validate(config or {})
    elif not isinstance(config, model):
        raise TypeError(f"config for identifier {name!r}: expected {model.__name__}, got {type(config).__name__}")
    identifier = WNNIdentifier(config, seed) if isinstance(config, WNNConfig) else RLSIdentifier(config)
    identifier.name = name
    return identifier


class IdentifierBank:
    """Every identifier of a phase, updated together in the order of ``configs``: the one
    object the in-process runner and the wnn_id node both drive, so their outputs and events
    agree (the node gets its names from ROS parameters, sorted; the runner in phase-file order).

    ``configs`` is ``{name: config}`` (as :func:`identifier_configs` returns); ``update``
    returns ``{name: IdentifierOutput}``; ``new_events`` the ``divergence:<name>`` of each
    identifier whose guard tripped for the first time since the last call.
    """

    def __init__(self, configs: dict, seed: int = 0) -> None:
        self.identifiers = {name: make_identifier(name, config, seed) for name, config in configs.items()}
        # per step: the bound update methods, and the identifiers not yet reported diverged
        self._updates = [(name, identifier.update_checked) for name, identifier in self.identifiers.items()]
        self._undiverged = list(self.identifiers.items())

    def update(self, u_prev, y) -> dict:
        u, y = as_vector(u_prev, N_INPUTS, "u_prev"), as_vector(y, N_OUTPUTS, "y")  # once for all
        return {name: update(u, y) for name, update in self._updates}

    def new_events(self) -> list[str]:
        events = []
        for name, identifier in self._undiverged:
            if identifier.guard_trips:
                events.append(f"divergence:{name}")
        if events:
            self._undiverged = [(name, ident) for name, ident in self._undiverged if not ident.guard_trips]
        return events

    def retune(self, name: str, config) -> None:
        """Identifier ``name`` takes ``config`` from its next update (OnlineIdentifier.retune)."""
        if name not in self.identifiers:
            raise ValueError(f"identifier {name!r} is not running ({', '.join(self.identifiers)})")
        self.identifiers[name].retune(config)

    def counters(self) -> dict[str, dict[str, int]]:
        """{name: {updates, guard_trips, rejected_inputs}}."""
        return {name: dict(identifier.counters) for name, identifier in self.identifiers.items()}
