"""Slope limiters for the MUSCL-Hancock reconstruction.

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


@njit(cache=True, inline="always")
def slope_d(a, b, limiter):
    """:func:`limited_slope` (the same value, bit for bit) and its partials
    ``(L, dL/da, dL/db)`` (the implicit scheme's Newton Jacobian,
    :mod:`~meso_ddt.transient.implicit`); zero at extrema. Van Leer's
    ``2ab/(a + b)`` is smooth away from extrema; the others are piecewise
    linear (the partials of the branch taken)."""
    if a * b <= 0.0:
        return 0.0, 0.0, 0.0
    if limiter == 0:
        if abs(a) < abs(b):
            return a, 1.0, 0.0
        return b, 0.0, 1.0
    if limiter == 1:
        s = a + b
        return 2.0 * a * b / s, 2.0 * b * b / (s * s), 2.0 * a * a / (s * s)
    if limiter == 2:
        c = 0.5 * (a + b)
        if abs(2.0 * a) < abs(2.0 * b):
            m, ma, mb = 2.0 * a, 2.0, 0.0
        else:
            m, ma, mb = 2.0 * b, 0.0, 2.0
        if abs(c) < abs(m):
            return c, 0.5, 0.5
        return m, ma, mb
    # superbee: the larger of minmod(2a, b) and minmod(a, 2b)
    if abs(2.0 * a) < abs(b):
        s1, a1, b1 = 2.0 * a, 2.0, 0.0
    else:
        s1, a1, b1 = b, 0.0, 1.0
    if abs(a) < abs(2.0 * b):
        s2, a2, b2 = a, 1.0, 0.0
    else:
        s2, a2, b2 = 2.0 * b, 0.0, 2.0
    if abs(s1) > abs(s2):
        return s1, a1, b1
    return s2, a2, b2
