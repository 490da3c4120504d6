"""Tail-sitter 6-DOF plant: vehicle parameters, aerodynamics, rigid body, environment and the sim node.

Public API (ROS-free)::

    from tailsitter_sim import load_vehicle, Plant, Simulator, SimConfig, trim_level, trim_hover
"""
from .plant import Plant
from .simulator import ActuatorLag, Event, EVENT_KINDS, SensorNoise, SimConfig, Simulator
from .trim import Trim, TrimError, trim_hover, trim_hover_in_wind, trim_level
from .vehicle import Vehicle, VehicleConfigError, load_vehicle, shipped_vehicles

__all__ = [
    "ActuatorLag", "EVENT_KINDS", "Event", "Plant", "SensorNoise", "SimConfig", "Simulator", "Trim",
    "TrimError", "Vehicle", "VehicleConfigError", "load_vehicle", "shipped_vehicles", "trim_hover",
    "trim_hover_in_wind", "trim_level",
]
