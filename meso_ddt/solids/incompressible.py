"""Incompressible solid (the paper): ``rho_s = rho_s0``, ``e_s = c_v T - lam q``.

``P_s`` is then not a function of the density but whatever the mechanics
needs (the steady solver takes it from the Rayleigh line); there is no
cold energy. The transient Godunov solver needs a sound speed and refuses
this solid.

Parameter vector ``ep``: ``(rho_s0,)``.
"""
from __future__ import annotations

import math

from .._numba import njit

NAME = "incompressible"
DESCRIPTION = "rigid grains, rho_s = rho_s0 (the paper's choice)"
COMPRESSIBLE = False
PARAMETERS = {}


def vector(p) -> tuple:
    return (float(p.rho_s0),)


@njit(cache=True, error_model="numpy")
def state(rho_s, ep):
    """(P_s, c2): undefined pressure, infinite stiffness."""
    return math.nan, math.inf


@njit(cache=True, error_model="numpy")
def e_cold(rho_s, ep):
    """No cold energy."""
    return 0.0
