"""Bracketing searches for ignition thresholds (steady and tube).

:func:`bisect` halves the bracket; :func:`ksection` runs ``k`` speeds per
round (on ``k`` workers at once) and shrinks it ``k + 1``-fold: with
``k = 1`` it is the bisection, step for step. Both assume that ignition
is monotone in the piston speed; :func:`ksection` reports a speed that
breaks it instead of hiding it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field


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


@dataclass
class KSection:
    """Result of :func:`ksection`: the final bracket (``lo`` does not
    ignite, ``hi`` does; m/s), the rounds run, every speed tried with its
    outcome, and the non-monotone pairs found: (igniting speed,
    non-igniting speed above it)."""

    lo: float
    hi: float
    rounds: int = 0
    tried: list = field(default_factory=list)
    non_monotone: list = field(default_factory=list)

    @property
    def threshold(self) -> float:
        return 0.5 * (self.lo + self.hi)


def rounds_needed(lo: float, hi: float, tol: float, k: int) -> int:
    """Rounds of a k-section from the bracket width hi - lo to <= tol:
    ceil(log((hi - lo)/tol)/log(k + 1)) (README, Transient studies)."""
    if hi - lo <= tol:
        return 0
    return max(1, math.ceil(math.log((hi - lo) / tol) / math.log(k + 1) - 1e-12))


def speeds(lo: float, hi: float, k: int) -> list:
    """The k speeds of a round, evenly inside (lo, hi)."""
    return [lo + (hi - lo) * i / (k + 1) for i in range(1, k + 1)]


def ksection(ignites_many, lo: float, hi: float, tol: float, k: int, on_round=None) -> KSection:
    """Shrink [lo, hi] (lo does not ignite, hi does) until hi - lo <= tol,
    ``k`` speeds per round: ``ignites_many(list of speeds)`` -> list of
    bools (run them at once). The new bracket is (highest non-igniting
    speed below the lowest igniting one, lowest igniting speed); a
    non-igniting speed above an igniting one is recorded in
    ``non_monotone``. ``on_round(result)`` is called after every round."""
    if int(k) != k or k < 1:
        raise ValueError(f"k = {k!r} is not allowed: must be an integer >= 1")
    out = KSection(lo, hi)
    while out.hi - out.lo > tol:
        us = speeds(out.lo, out.hi, int(k))
        res = [bool(r) for r in ignites_many(us)]
        out.rounds += 1
        out.tried += list(zip(us, res))
        hot = [u for u, r in zip(us, res) if r]
        new_hi = min(hot, default=out.hi)
        cold = [u for u, r in zip(us, res) if not r]
        out.non_monotone += [(new_hi, u) for u in cold if u > new_hi]
        out.lo = max([u for u in cold if u < new_hi], default=out.lo)
        out.hi = new_hi
        if on_round is not None:
            on_round(out)
    return out
