"""Riemann solvers for the frozen bulk system.

At fixed ``phi`` the granular solid is barotropic: ``P = phi P_s(rho/phi)``
with sound speed ``c = c_s(rho_s)`` (``dP/drho`` at fixed ``phi`` equals
``dP_s/drho_s``), Lagrangian impedance ``Z = rho c`` (kg m-2 s-1).

* :func:`acoustic_flux` — the scheme's solver: linearized (acoustic) Riemann
  solver in the mass coordinate, impedances of the two sides::

      P* = (Z_R P_L + Z_L P_R + Z_L Z_R (u_L - u_R)) / (Z_L + Z_R)     [Pa]
      u* = (Z_L u_L + Z_R u_R + P_L - P_R) / (Z_L + Z_R)               [m/s]

The exact Riemann solution the tests compare with is in
``tests/exact_riemann.py``.
"""
from __future__ import annotations

from .._numba import njit


@njit(cache=True)
def acoustic_flux(P_L, u_L, Z_L, P_R, u_R, Z_R):
    """Acoustic Riemann solver: face pressure P* (Pa) and velocity u* (m/s)."""
    zs = Z_L + Z_R
    P_star = (Z_R * P_L + Z_L * P_R + Z_L * Z_R * (u_L - u_R)) / zs
    u_star = (Z_L * u_L + Z_R * u_R + P_L - P_R) / zs
    return P_star, u_star
