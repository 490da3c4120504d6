"""Online wavelet-neural-network identifier (Morlet wavelets, IIR filter), baseline identifiers and the wnn_id node.

The ROS-free core: ``make_identifier(name, config, seed)`` builds ``wnn`` (the paper's network),
``wnn_sp`` (the improved variant) or ``rls`` (the ARX baseline); each has
``update(u_prev, y) -> IdentifierOutput``, ``reset()``, ``name`` and ``counters``.
"""
from .config import GuardConfig, RemediesConfig, RLSConfig, ScalingConfig, WNNConfig, WNNSPConfig
from .factory import make_identifier
from .identifier import IdentifierOutput, OnlineIdentifier
from .rls import RLSIdentifier
from .wnn import WNNIdentifier

__all__ = [
    "GuardConfig", "IdentifierOutput", "OnlineIdentifier", "RLSConfig", "RLSIdentifier", "RemediesConfig",
    "ScalingConfig", "WNNConfig", "WNNIdentifier", "WNNSPConfig", "make_identifier",
]
