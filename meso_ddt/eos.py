"""Solid equations of state (DESIGN 1.3).

``incompressible`` (the paper): ``rho_s = rho_s0``, ``e_s = c_v T - lam q``.

``murnaghan``: barotropic cold curve, no thermal pressure, so mechanics and
heat decouple exactly as in the paper::

    P_s    = (K0/n) ((rho_s/rho_s0)**n - 1)                               [Pa]
    e_cold = K0/(n rho_s0) (((rho_s/rho_s0)**(n-1) - 1)/(n-1) + rho_s0/rho_s - 1)   [J/kg]
    e_s    = e_cold(rho_s) + c_v T - lam q

``de_cold = P_s / rho_s**2 drho_s`` holds exactly. Functions take the EOS
parameter vector ``ep = [rho_s0, K0, n]``.
"""
from __future__ import annotations

import math

import numpy as np
from ._numba import njit

from .params import Params

EP_RHO_S0, EP_K0, EP_N = range(3)


def eos_params(params: Params) -> np.ndarray:
    """EOS parameter vector ``ep`` for the kernels."""
    return np.array([params.rho_s0, params.K0, params.n_murnaghan], dtype=np.float64)


@njit(cache=True)
def murn_P_s(rho_s, ep):
    """Murnaghan solid pressure P_s(rho_s) (Pa)."""
    return ep[EP_K0] / ep[EP_N] * ((rho_s / ep[EP_RHO_S0]) ** ep[EP_N] - 1.0)


@njit(cache=True)
def murn_dP_drho(rho_s, ep):
    """dP_s/drho_s = c_s**2 (m^2/s^2)."""
    eta = rho_s / ep[EP_RHO_S0]
    return ep[EP_K0] / ep[EP_RHO_S0] * eta ** (ep[EP_N] - 1.0)


@njit(cache=True)
def murn_c_s(rho_s, ep):
    """Solid sound speed (m/s)."""
    return math.sqrt(murn_dP_drho(rho_s, ep))


@njit(cache=True)
def murn_e_cold(rho_s, ep):
    """Cold (elastic) energy e_cold(rho_s) (J/kg), zero at rho_s0."""
    n = ep[EP_N]
    eta = rho_s / ep[EP_RHO_S0]
    return ep[EP_K0] / (n * ep[EP_RHO_S0]) * ((eta ** (n - 1.0) - 1.0) / (n - 1.0) + 1.0 / eta - 1.0)


@njit(cache=True)
def murn_rho_s(P_s, ep):
    """Inverse cold curve: rho_s for a given P_s (Pa); needs P_s > -K0/n."""
    return ep[EP_RHO_S0] * (1.0 + ep[EP_N] * P_s / ep[EP_K0]) ** (1.0 / ep[EP_N])


class Incompressible:
    name = "incompressible"

    def __init__(self, params: Params):
        self.rho_s0 = params.rho_s0

    def rho_s(self, P_s):
        return np.full_like(np.asarray(P_s, dtype=float), self.rho_s0) if np.ndim(P_s) else self.rho_s0

    def e_cold(self, rho_s):
        return 0.0 * np.asarray(rho_s, dtype=float)


class Murnaghan:
    name = "murnaghan"

    def __init__(self, params: Params):
        self.ep = eos_params(params)
        self.rho_s0 = params.rho_s0

    def P_s(self, rho_s):
        return self.ep[EP_K0] / self.ep[EP_N] * ((np.asarray(rho_s) / self.rho_s0) ** self.ep[EP_N] - 1.0)

    def rho_s(self, P_s):
        return self.rho_s0 * (1.0 + self.ep[EP_N] * np.asarray(P_s) / self.ep[EP_K0]) ** (1.0 / self.ep[EP_N])

    def c_s(self, rho_s):
        return np.sqrt(self.ep[EP_K0] / self.rho_s0 * (np.asarray(rho_s) / self.rho_s0) ** (self.ep[EP_N] - 1.0))

    def e_cold(self, rho_s):
        n = self.ep[EP_N]
        eta = np.asarray(rho_s) / self.rho_s0
        return self.ep[EP_K0] / (n * self.rho_s0) * ((eta ** (n - 1.0) - 1.0) / (n - 1.0) + 1.0 / eta - 1.0)


EOS = {"incompressible": Incompressible, "murnaghan": Murnaghan}


def make_eos(params: Params):
    return EOS[params.solid](params)
