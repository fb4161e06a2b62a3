"""Murnaghan solid (docs/solids.md): a barotropic cold curve, no thermal
pressure, so mechanics and heat decouple exactly as in the paper::

    P_s    = (K0/n) ((rho_s/rho_s0)**n - 1)                                   [Pa]
    c2     = dP_s/drho_s = (K0/rho_s0) (rho_s/rho_s0)**(n-1)                  [m2 s-2]
    e_cold = K0/(n rho_s0) (((rho_s/rho_s0)**(n-1) - 1)/(n-1) + rho_s0/rho_s - 1)   [J/kg]

``de_cold = P_s/rho_s**2 drho_s`` holds exactly. ``K0`` defaults to the
bulk modulus of Table 1, ``E/(3(1 - 2 nu))`` = 13.33 GPa; ``n = 9``; the
sound speed at rest is about 2650 m/s.

Parameter vector ``ep`` (tuple): ``(rho_s0, K0, n, n - 1, k, half)`` with
``(n - 1, k, half)`` from :func:`meso_ddt.powers.split_exponent`.
"""
from __future__ import annotations

from .._numba import njit
from ..powers import split_exponent, xpow
from ..spec import Spec

NAME = "murnaghan"
DESCRIPTION = "barotropic Murnaghan cold curve, no thermal pressure"
COMPRESSIBLE = True
PARAMETERS = {
    "K0": Spec("Pa", "solid bulk modulus (default E/(3(1 - 2 nu)))", 0.0, optional=True, default=None),
    "n_murnaghan": Spec("1", "Murnaghan exponent", 1.0, default=9.0),
}
EP_RHO_S0, EP_K0, EP_N, EP_A, EP_K, EP_H = range(6)


def resolve(values: dict, core: dict) -> dict:
    """Derived defaults: ``K0 = E/(3(1 - 2 nu))`` unless given."""
    if values.get("K0") is None and core["nu"] < 0.5:
        values["K0"] = core["E"] / (3.0 * (1.0 - 2.0 * core["nu"]))
    return values


def vector(p) -> tuple:
    """The kernels' parameter vector for Params ``p``."""
    return (float(p.rho_s0), float(p.K0), float(p.n_murnaghan), *split_exponent(p.n_murnaghan - 1.0))


@njit(cache=True, error_model="numpy")
def state(rho_s, ep):
    """(P_s (Pa), c2 = dP_s/drho_s (m2 s-2))."""
    rs0, K0, n = ep[EP_RHO_S0], ep[EP_K0], ep[EP_N]
    eta = rho_s / rs0
    en1 = xpow(eta, ep[EP_A], ep[EP_K], ep[EP_H])
    return K0 / n * (en1 * eta - 1.0), K0 / rs0 * en1


@njit(cache=True, error_model="numpy")
def e_cold(rho_s, ep):
    """Cold energy (J/kg), zero at rho_s0."""
    rs0, K0, n = ep[EP_RHO_S0], ep[EP_K0], ep[EP_N]
    eta = rho_s / rs0
    en1 = xpow(eta, ep[EP_A], ep[EP_K], ep[EP_H])
    return K0 / (n * rs0) * ((en1 - 1.0) / (n - 1.0) + 1.0 / eta - 1.0)
