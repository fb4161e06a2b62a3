"""Bulk closures: intragranular stress ``beta``, equilibrium no-load volume
fraction ``f`` and recoverable compaction energy ``B`` (DESIGN 1.2).

The paper leaves these to its Ref. [9]; closure A is thermodynamically
consistent (``dB = beta/rho dpsi``, Eq. 6) and calibrated to the paper's end
state. With ``x = max(phi - phi0, 0)/(1 - phi0)``, ``psi = phi - phi_tilde``,
``y = psi/psi_star``::

    f(phi)   = phi - psi_star x**q
    B(psi)   = (K psi_star / rho_s0) (-ln(1 - y) - y)          [J/kg]
    beta     = (rho_s / rho_s0) phi K y / (1 - y)              [Pa]
    beta_eq  = beta(phi, f(phi))

The numerics live in ``@njit`` functions of floats whose last argument is the
closure's parameter vector ``cp`` (see :meth:`ClosureA.cp`), so kernels take
arrays and floats only. :class:`ClosureA` is the Python face of the same
functions. A new closure implements the :class:`Closure` protocol and its own
kernels, and is registered in :data:`CLOSURES`.
"""
from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from ._numba import njit

from .params import Params

# cp layout for closure A
CP_PHI0, CP_PSI_STAR, CP_Q, CP_K, CP_RHO_S0 = range(5)


@njit(cache=True)
def a_x(phi, cp):
    """Normalized compaction x = max(phi - phi0, 0)/(1 - phi0)."""
    phi0 = cp[CP_PHI0]
    return max(phi - phi0, 0.0) / (1.0 - phi0)


@njit(cache=True)
def a_f(phi, cp):
    """Equilibrium no-load volume fraction f(phi) (DESIGN 1.2)."""
    return phi - cp[CP_PSI_STAR] * a_x(phi, cp) ** cp[CP_Q]


@njit(cache=True)
def a_fprime(phi, cp):
    """df/dphi."""
    x = a_x(phi, cp)
    if x <= 0.0:
        return 1.0
    return 1.0 - cp[CP_PSI_STAR] * cp[CP_Q] * x ** (cp[CP_Q] - 1.0) / (1.0 - cp[CP_PHI0])


@njit(cache=True)
def a_beta(phi, phi_tilde, rho_s, cp):
    """Intragranular stress beta(phi, phi_tilde, rho_s) (Pa), zero for psi <= 0."""
    y = (phi - phi_tilde) / cp[CP_PSI_STAR]
    if y <= 0.0:
        return 0.0
    if y >= 1.0:
        return math.inf
    return rho_s / cp[CP_RHO_S0] * phi * cp[CP_K] * y / (1.0 - y)


@njit(cache=True)
def a_dbeta_dphi(phi, phi_tilde, rho_s, cp):
    """Partial of beta with respect to phi at fixed phi_tilde and rho_s (Pa)."""
    y = (phi - phi_tilde) / cp[CP_PSI_STAR]
    if y <= 0.0:
        return 0.0
    one_y = 1.0 - y
    c = rho_s / cp[CP_RHO_S0] * cp[CP_K]
    return c * (y / one_y + phi / (cp[CP_PSI_STAR] * one_y * one_y))


@njit(cache=True)
def a_beta_eq(phi, rho_s, cp):
    """beta on the equilibrium manifold phi_tilde = f(phi) (Pa)."""
    xq = a_x(phi, cp) ** cp[CP_Q]
    return rho_s / cp[CP_RHO_S0] * phi * cp[CP_K] * xq / (1.0 - xq)


@njit(cache=True)
def a_B(phi, phi_tilde, cp):
    """Recoverable compaction energy B(psi) (J/kg), Eq. 6."""
    y = (phi - phi_tilde) / cp[CP_PSI_STAR]
    if y <= 0.0:
        return 0.0
    return cp[CP_K] * cp[CP_PSI_STAR] / cp[CP_RHO_S0] * (-math.log1p(-y) - y)


class Closure(Protocol):
    """What a bulk closure provides (all SI)."""

    def beta(self, phi, phi_tilde, rho_s): ...
    def beta_eq(self, phi, rho_s): ...
    def f(self, phi): ...
    def fprime(self, phi): ...
    def B(self, phi, phi_tilde): ...


class ClosureA:
    """Closure A of DESIGN 1.2 for the parameters ``params``."""

    name = "A"

    def __init__(self, params: Params):
        self.params = params
        self.cp = np.array([params.phi0, params.psi_star, params.q_beta,
                            params.K_beta, params.rho_s0], dtype=np.float64)

    def beta(self, phi, phi_tilde, rho_s):
        return _vec(a_beta, self.cp, phi, phi_tilde, rho_s)

    def beta_eq(self, phi, rho_s=None):
        rho_s = self.params.rho_s0 if rho_s is None else rho_s
        return _vec(a_beta_eq, self.cp, phi, rho_s)

    def f(self, phi):
        return _vec(a_f, self.cp, phi)

    def fprime(self, phi):
        return _vec(a_fprime, self.cp, phi)

    def B(self, phi, phi_tilde):
        return _vec(a_B, self.cp, phi, phi_tilde)


def _vec(fn, cp, *args):
    if all(isinstance(a, (float, int)) for a in args):     # fast scalar path
        return float(fn(*[float(a) for a in args], cp))
    arrs = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in args])
    if arrs[0].ndim == 0:
        return float(fn(*[float(a) for a in arrs], cp))
    out = np.empty(arrs[0].shape)
    for idx in np.ndindex(out.shape):
        out[idx] = fn(*[a[idx] for a in arrs], cp)
    return out


CLOSURES = {"A": ClosureA}


def make_closure(params: Params) -> Closure:
    """The closure object named by ``params.closure``."""
    return CLOSURES[params.closure](params)
