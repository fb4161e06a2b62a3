"""Step-size control of the adaptive TR-BDF2 integrators (the implicit
bulk scheme, :mod:`meso_ddt.transient.implicit`, and the steady solver's
particle path, :mod:`meso_ddt.steady.path`): one definition of the
controller.

The error norm ``e`` of a step is scaled so that ``e <= 1`` accepts it; the
embedded estimate is of third order, so the exponent is 1/3.
"""
from __future__ import annotations

import math

from ._numba import njit

SAFETY = 0.9
FAC_MIN = 0.2
FAC_MAX = 5.0


@njit(cache=True)
def accept_factor(e, h, h_old, e_old, first):
    """Factor of the next step after an accepted step ``h`` (s) with error
    norm ``e``: the predictive (Gustafsson) controller, which also uses the
    previous accepted step ``h_old`` and its norm ``e_old`` unless
    ``first``; clipped to [FAC_MIN, FAC_MAX]."""
    e = max(e, 1e-10)
    fac = SAFETY * e ** (-1.0 / 3.0)
    if not first:
        fac = min(fac, SAFETY * e ** (-1.0 / 3.0) * (h / h_old) * (e_old / e) ** (1.0 / 3.0))
    return min(FAC_MAX, max(FAC_MIN, fac))


@njit(cache=True)
def reject_factor(e, on_inf):
    """Factor of the retried step after a step rejected with error norm
    ``e > 1``: ``max(FAC_MIN, SAFETY e^(-1/3))``, ``on_inf`` where the norm
    is infinite (a failed step)."""
    if e == math.inf:
        return on_inf
    return max(FAC_MIN, SAFETY * e ** (-1.0 / 3.0))
