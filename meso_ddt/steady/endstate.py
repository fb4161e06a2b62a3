"""Jump conditions of the steady compaction wave (docs/model.md, section 7).

Wave moving right at speed ``D`` into the bed at rest (``phi0``, ``P = 0``,
``rho_0 = rho_s0 phi0``), piston speed ``u_p``. Mass, momentum, and the
equilibrium ``P_s = beta_eq(phi, rho_s)``::

    rho_s phi (D - u_p) = rho_0 D
    phi P_s             = rho_0 D u_p
    P_s                 = beta_eq(phi, rho_s)

Incompressible: ``phi_f = phi0 D/(D - u_p)``; Murnaghan: ``rho_s`` from the
cold curve. Every point of the wave lies on the Rayleigh line
``phi P_s = rho_0 D^2 (1 - rho_0/(rho_s phi))``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..model import model_for
from ..params import Params, ParameterError


@dataclass(frozen=True)
class EndState:
    """Compacted end state behind a steady wave (SI units)."""

    u_p: float       # piston (particle) speed, m/s
    D: float         # wave speed, m/s
    phi_f: float     # solid volume fraction
    rho_s_f: float   # solid density, kg/m^3
    P_s_f: float     # solid pressure, Pa
    solid: str

    @property
    def P_f(self) -> float:
        """Granular (flux) pressure phi P_s (Pa)."""
        return self.phi_f * self.P_s_f


def check_speed(u_p) -> float:
    try:
        u = float(u_p)
    except (TypeError, ValueError):
        raise ParameterError([f"u_p = {u_p!r} is not a number: must be > 0 m/s"]) from None
    if not (np.isfinite(u) and u > 0.0):
        raise ParameterError([f"u_p = {u_p!r} is out of range: must be > 0 m/s (finite)"])
    return u


def end_state(u_p: float, params: Params) -> EndState:
    """Wave speed and compacted state for piston speed ``u_p`` (m/s)."""
    u_p = check_speed(u_p)
    cl = eos = model_for(params)
    phi0, rs0 = params.phi0, params.rho_s0
    rho0 = rs0 * phi0
    hi = 1.0 - (1.0 - phi0) * 1e-12   # beta_eq -> inf as phi -> 1
    if not cl.compressible:
        def g(phi):
            return cl.beta_eq(phi, rs0) * (phi - phi0) - rs0 * phi0 * u_p ** 2
        phi_f = brentq(g, phi0, hi, xtol=1e-15, rtol=1e-15, maxiter=500)
        D = u_p * phi_f / (phi_f - phi0)
        rho_s = rs0
        P_s = rs0 * phi0 * u_p ** 2 / (phi_f - phi0)
    else:
        def rho_s_eq(phi):
            # P_s(rho_s) = beta_eq(phi, rho_s): beta_eq = rho_s phi B' is linear in rho_s
            b1 = cl.beta_eq(phi, rs0) / rs0
            top = rs0 * 1.5
            while eos.P_s(top) - b1 * top <= 0.0:
                top *= 1.5
            return brentq(lambda r: eos.P_s(r) - b1 * r, rs0, top, xtol=1e-14, rtol=1e-15)

        def g(phi):
            r = rho_s_eq(phi)
            rho = r * phi
            D = rho * u_p / (rho - rho0)
            return phi * float(eos.P_s(r)) - rho0 * D * u_p

        phi_f = brentq(g, phi0 + 1e-9, 1.0 - (1.0 - phi0) * 1e-9, xtol=1e-15, rtol=1e-15, maxiter=500)
        rho_s = rho_s_eq(phi_f)
        rho = rho_s * phi_f
        D = rho * u_p / (rho - rho0)
        P_s = float(eos.P_s(rho_s))
    return EndState(u_p, float(D), float(phi_f), float(rho_s), float(P_s), params.solid)
