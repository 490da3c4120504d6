"""Adaptive wavelet PID controller (paper section 4.3), per-phase guidance and the awpid node.

ROS-free core: :class:`Controller` (eqs 32-35 + guidance), :class:`ControllerConfig`.
"""
from .config import CHANNELS, ERROR_NAMES, Y12_NAMES, ControllerConfig
from .controller import Controller, ControllerOutput

__all__ = ["CHANNELS", "ERROR_NAMES", "Y12_NAMES", "Controller", "ControllerConfig", "ControllerOutput"]
