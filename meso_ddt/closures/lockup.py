"""The logarithmic lock-up energy shared by closures A and B (docs/closures.md).

With ``psi = phi - phi_tilde`` and ``y = psi/psi_star``::

    B(psi)  = (K psi_star/rho_s0) (-ln(1 - y) - y)        [J/kg]
    B'(psi) = (K/rho_s0) y/(1 - y)                        [J/kg]
    B''     = (K/(rho_s0 psi_star)) / (1 - y)**2          [J/kg]

so that ``beta = rho_s phi B'`` (Eq. 6) vanishes in the no-load state and
grows without bound at lock-up, ``psi -> psi_star``. A closure using it
starts its parameter vector with ``(psi_star, K, rho_s0)``.
"""
from __future__ import annotations

import math

from .._numba import njit

CP_PSI_STAR, CP_K, CP_RHO_S0 = range(3)


def check(p) -> list:
    """The lock-up bound must leave room above the initial packing:
    ``psi_star < 1 - phi0``."""
    if p.psi_star >= 1.0 - p.phi0:
        return [f"psi_star = {p.psi_star!r} is out of range: must be < 1 - phi0 = {1 - p.phi0:g}"]
    return []


@njit(cache=True, inline="always")
def crush_x(phi, phi0):
    """Compaction crush_x ``x = max(phi - phi0, 0)/(1 - phi0)`` of the
    crush curves (0 at the initial packing, 1 at full density)."""
    return max(phi - phi0, 0.0) / (1.0 - phi0)


@njit(cache=True, error_model="numpy")
def B(psi, cp):
    """Recoverable compaction energy (J/kg), zero for psi <= 0."""
    ps = cp[CP_PSI_STAR]
    y = psi / ps
    if y <= 0.0:
        return 0.0
    return cp[CP_K] * ps / cp[CP_RHO_S0] * (-math.log1p(-y) - y)


@njit(cache=True, error_model="numpy")
def dB(psi, cp):
    """(B', B'') (J/kg); zero for psi <= 0, infinite at lock-up."""
    ps = cp[CP_PSI_STAR]
    y = psi / ps
    if y <= 0.0:
        return 0.0, 0.0
    if y >= 1.0:
        return math.inf, math.inf
    one_y = 1.0 - y
    c = cp[CP_K] / cp[CP_RHO_S0]
    return c * y / one_y, c / ps / (one_y * one_y)


@njit(cache=True, error_model="numpy")
def psi_max(cp):
    """Lock-up: psi < psi_star."""
    return cp[CP_PSI_STAR]
