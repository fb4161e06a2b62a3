"""Slope limiters for the MUSCL-Hancock reconstruction (DESIGN 3).

A limiter maps the backward and forward differences ``a = w_i - w_{i-1}``,
``b = w_{i+1} - w_i`` of a cell quantity to a limited slope (change across
the cell, same units as ``w``); zero at extrema. Codes (used by the
kernels): 0 minmod, 1 van Leer, 2 monotonized central (MC), 3 superbee.
"""
from __future__ import annotations

from .._numba import njit

LIMITERS = {"minmod": 0, "vanleer": 1, "mc": 2, "superbee": 3}


@njit(cache=True)
def _minmod2(a, b):
    if a * b <= 0.0:
        return 0.0
    return a if abs(a) < abs(b) else b


@njit(cache=True)
def limited_slope(a, b, limiter):
    """Limited slope from the differences ``a`` (backward) and ``b`` (forward)."""
    if a * b <= 0.0:
        return 0.0
    if limiter == 0:
        return _minmod2(a, b)
    if limiter == 1:
        return 2.0 * a * b / (a + b)
    if limiter == 2:
        c = 0.5 * (a + b)
        m = 2.0 * a if abs(2.0 * a) < abs(2.0 * b) else 2.0 * b
        return c if abs(c) < abs(m) else m
    # superbee
    s1 = _minmod2(2.0 * a, b)
    s2 = _minmod2(a, 2.0 * b)
    return s1 if abs(s1) > abs(s2) else s2
