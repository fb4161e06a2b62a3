"""The health check of a transient run's state: a non-finite state,
``phi`` or ``phi_tilde`` outside (0, 1), a non-positive volume or
temperature stops the run with :class:`HealthError` naming the variable,
cell, time and step (the run object, :mod:`.tuberun`, checks after every
chunk)."""
from __future__ import annotations

import numpy as np


class HealthError(RuntimeError):
    """The solution left the physical range (NaN, phi outside (0, 1), T <= 0)."""


# the bulk fields a chunk's health check reads, with their allowed open
# ranges (lo < value < hi; None: no bound, finite only)
BULK_RANGES = (("phi", 0.0, 1.0), ("phi_tilde", 0.0, 1.0), ("V", 0.0, None), ("u", None, None),
               ("E", None, None))


def in_range(a, lo=None, hi=None) -> bool:
    """Whether every entry of ``a`` is finite and inside (lo, hi), from its
    min and max alone (a NaN makes both NaN, and NaN fails every test): the
    fast test of every chunk; :func:`bad_value` finds the entry."""
    a_min, a_max = a.min(), a.max()
    return bool(a_min > (-np.inf if lo is None else lo) and a_max < (np.inf if hi is None else hi))


def bad_value(name, a, t, steps, lo=None, hi=None, cells=None):
    """Message for the first non-finite or out-of-range entry of ``a``
    (allowed: lo < a < hi where given), else None."""
    a = np.asarray(a)
    ok = np.isfinite(a)
    if lo is not None:
        ok &= a > lo
    if hi is not None:
        ok &= a < hi
    if ok.all():
        return None
    i = np.unravel_index(int(np.argmin(ok)), a.shape)
    c = int(i[0]) if cells is None else int(cells[i[0]])
    allowed = "finite" + (f", > {lo:g}" if lo is not None else "") + (f", < {hi:g}" if hi is not None else "")
    return (f"{name} = {float(a[i])!r} in cell {c} at t = {t:.6e} s, step {steps} "
            f"(allowed: {allowed}): the run stopped; the last good frame is kept")
