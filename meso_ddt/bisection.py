"""Bisection for ignition thresholds (steady and tube)."""
from __future__ import annotations


def bisect(ignites, lo: float, hi: float, tol: float) -> tuple[float, float]:
    """Shrink [lo, hi] (lo does not ignite, hi does) until hi - lo <= tol;
    ``ignites(u)`` -> bool. Returns the final (lo, hi)."""
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if ignites(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi
