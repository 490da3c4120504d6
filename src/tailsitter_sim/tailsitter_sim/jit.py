"""The numba decorator of every compiled kernel in tailsitter_sim.

``cache=True`` (compiled once per machine, loaded afterwards), no fastmath (no reassociation,
no fused multiply-add contraction: results are IEEE-exact and equal to the same expression
evaluated by CPython on floats), numpy's error model (division by zero gives inf/nan, no
exception), so kernels and the Python code they replace agree bit for bit.
"""
from numba import njit

exact_jit = njit(cache=True, fastmath=False, error_model="numpy")
