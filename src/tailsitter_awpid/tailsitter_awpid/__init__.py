"""Adaptive wavelet PID controller, per-phase guidance and the awpid node."""
