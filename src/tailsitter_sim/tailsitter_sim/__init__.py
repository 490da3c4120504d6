"""Tail-sitter 6-DOF plant: vehicle parameters, aerodynamics, rigid body, environment and the sim node."""
