"""Closure A (docs/closures.md): the calibrated bulk closure of meso_ddt.

The paper leaves the intragranular stress ``beta`` and the equilibrium
no-load volume fraction ``f`` to its Ref. [9]; closure A is the
thermodynamically consistent form fitted to the paper's own numbers.
With ``x = max(phi - phi0, 0)/(1 - phi0)``::

    f(phi) = phi - psi_star x**q          (psi_eq = phi - f = psi_star x**q)

and the logarithmic lock-up energy of :mod:`meso_ddt.closures.lockup`
(``B' = (K/rho_s0) y/(1 - y)``, ``y = (phi - phi_tilde)/psi_star``,
``beta = rho_s phi B'``). ``K`` is fixed by the paper's compacted end
state, ``beta_eq(0.9196) = 34.52 MPa`` (incompressible); ``q = 1.5``,
``psi_star = 0.03``. The equilibrium branch never reaches lock-up
(``psi_eq < psi_star`` for phi < 1).

Parameter vector ``cp`` (tuple): ``(psi_star, K, rho_s0, phi0, q, k_q,
half_q)``, ``(q, k_q, half_q)`` from :func:`meso_ddt.powers.split_exponent`.
"""
from __future__ import annotations

from .._numba import njit
from ..powers import split_exponent, xpow
from ..spec import Spec
from . import lockup
from .lockup import CP_PSI_STAR, B, dB, crush_x, psi_max  # noqa: F401  (the protocol's energy functions)

NAME = "A"
DESCRIPTION = "power-law crush curve f = phi - psi_star x**q, logarithmic lock-up energy"
PARAMETERS = {
    "q_beta": Spec("1", "closure A exponent of the crush curve", 1.0, 10.0, lo_open=False, default=1.5),
    "psi_star": Spec("1", "lock-up value of phi - phi_tilde", 0.0, 1.0, default=0.03),
    "K_beta": Spec("Pa", "intragranular stiffness", 0.0, default=1.8350e7),
}
CP_PHI0, CP_Q, CP_KQ, CP_HQ = range(3, 7)


def vector(p) -> tuple:
    """The kernels' parameter vector for Params ``p``."""
    return (float(p.psi_star), float(p.K_beta), float(p.rho_s0), float(p.phi0),
            *split_exponent(p.q_beta))


def check(p) -> list:
    """Conditions on the parameters beyond their ranges."""
    errors = lockup.check(p)
    if errors:
        return errors
    if 1.0 - p.psi_star * p.q_beta / (1.0 - p.phi0) <= 0.0:
        return [f"psi_star = {p.psi_star!r} is out of range: closure A needs "
                f"psi_star * q_beta / (1 - phi0) < 1 so that f(phi) increases"]
    return []


@njit(cache=True, error_model="numpy")
def psi_eq(phi, cp):
    """(phi - f(phi), 1 - f'(phi)) = (psi_star x**q, psi_star q x**(q-1)/(1 - phi0))."""
    phi0 = cp[CP_PHI0]
    x = crush_x(phi, phi0)
    if x <= 0.0:
        return 0.0, 0.0
    xq = xpow(x, cp[CP_Q], cp[CP_KQ], cp[CP_HQ])
    ps = cp[CP_PSI_STAR]
    return ps * xq, ps * (cp[CP_Q] * xq / x / (1.0 - phi0))
