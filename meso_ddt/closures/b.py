"""Closure B: an exponential crush curve (docs/closures.md, candidate "E"), the
second built-in closure and the worked example of a closure plug-in.

Form
----
With ``x = max(phi - phi0, 0)/(1 - phi0)`` the equilibrium no-load
volume fraction is::

    f(phi) = phi - psi_star g(x),     g(x) = (exp(a x) - 1)/(exp(a) - 1)

(closure A has ``g = x**q``), and the recoverable energy is the
logarithmic lock-up energy of :mod:`meso_ddt.closures.lockup`,
``B' = (K/rho_s0) y/(1 - y)``, ``y = (phi - phi_tilde)/psi_star``,
``beta = rho_s phi B'``. Where A's crush curve starts flat (``g'(0) = 0``
for q > 1: the first compaction is all recoverable), B's starts with a
finite slope ``g'(0) = a/(e^a - 1)``, so part of the very first
compaction is irreversible, and it steepens exponentially towards the
compacted state instead of as a power.

The constraints of docs/closures.md
-----------------------------------
* ``f(phi0) = phi0``: ``g(0) = 0``.
* ``f <= phi``: ``g >= 0``.
* ``f' >= 0``: ``f' = 1 - psi_star a e^(a x)/((e^a - 1)(1 - phi0))`` is
  smallest at ``x = 1``, ``1 - psi_star a e^a/((e^a - 1)(1 - phi0))``;
  :func:`check` refuses parameters that make it negative (0.736 for the
  defaults).
* ``B' >= 0`` and ``beta = rho_s phi B'``: from the lock-up energy.
* ``psi_eq = psi_star g(x) <= psi_star`` with equality only at phi = 1:
  the equilibrium branch never locks up.

Calibration (as closure A, to the paper's Section 4 at 85.6 m/s, R = 25 um,
incompressible solid, N = 100)
-------------------------------------------------------------------------
Three numbers fix the three constants:

1. ``K``: the compacted end state, ``beta_eq(phi_f) = P_s`` with the
   paper's ``phi_f = 0.9196``, ``P_s = 34.52 MPa``:
   ``K = 34.52 MPa (1 - g_f)/(phi_f g_f)``, ``g_f = g(x_f)``.
2. ``psi_star``: the same recoverable energy in the compacted state as
   closure A, ``B_f = 127.9 J/kg`` (the energy the wave stores rather
   than dissipates; with 1 and the end state's momentum balance it keeps
   the total Eq. 5 dissipation of closure A).
3. ``a``: the paper's peak heating rate of the localization centre,
   ``S_hat = 0.52 GW/cm3`` (closure A gives 0.529).

Steps 1-2 are closed form for a given ``a``; step 3 is Newton on ``a``
(``python scripts/calibrate_closure_b.py``). The defaults below are
the candidate "E" of docs/closures.md: ``K`` and ``psi_star`` are steps 1-2 at
``a = 2.5387`` exactly, and that ``a`` gives a peak ``S_hat`` of
0.5208 GW/cm3, the paper's 0.52 to its two digits. The peak moves only
0.0145 GW/cm3 per unit of ``a``, so the paper's digits fix ``a`` to about
+-0.35: the exact root for 0.52000 (``a = 2.4811``, ``psi_star =
0.032795``, ``K = 3.4537e7 Pa``) gives the same end state, a peak
``T_hat`` of 731.2 K (defaults 731.8 K) and a threshold of 85.65 m/s
(defaults 85.59 m/s, the same as closure A), both inside the paper's
bracket of 85.6-85.7 m/s. The script prints both sets.

Result: with every anchor met, closure B's Fig. 7 thresholds lie within
1.6 % of closure A's everywhere (``scripts/fig7_closures.py``): the
steady problem sees a closure almost only through ``beta_eq``.
"""
from __future__ import annotations

import math

from .._numba import njit
from ..spec import Spec
from . import lockup
from .lockup import CP_PSI_STAR, B, dB, crush_x, psi_max  # noqa: F401  (the protocol's energy functions)

NAME = "B"
DESCRIPTION = "exponential crush curve f = phi - psi_star (e^(a x) - 1)/(e^a - 1), logarithmic lock-up energy"
PARAMETERS = {
    "a_crush": Spec("1", "closure B shape of the crush curve", 0.0, 50.0, default=2.5387),
    "psi_star": Spec("1", "lock-up value of phi - phi_tilde", 0.0, 1.0, default=0.032995),
    "K_beta": Spec("Pa", "intragranular stiffness", 0.0, default=3.5332e7),
}
CP_PHI0, CP_A, CP_EM1 = range(3, 6)


def vector(p) -> tuple:
    """The kernels' parameter vector for Params ``p``:
    ``(psi_star, K, rho_s0, phi0, a, exp(a) - 1)``."""
    return (float(p.psi_star), float(p.K_beta), float(p.rho_s0), float(p.phi0), float(p.a_crush),
            math.expm1(p.a_crush))


def fprime_min(p) -> float:
    """The smallest f'(phi), at phi -> 1."""
    a = p.a_crush
    return 1.0 - p.psi_star * a * math.exp(a) / (math.expm1(a) * (1.0 - p.phi0))


def check(p) -> list:
    """Conditions on the parameters beyond their ranges."""
    errors = lockup.check(p)
    if errors:
        return errors
    if fprime_min(p) < 0.0:
        return [f"a_crush = {p.a_crush!r} is out of range with psi_star = {p.psi_star!r}: closure B "
                f"needs psi_star a e^a/((e^a - 1)(1 - phi0)) <= 1 so that f(phi) increases"]
    return []


@njit(cache=True, error_model="numpy")
def psi_eq(phi, cp):
    """(phi - f(phi), 1 - f'(phi)) = psi_star (g(x), g'(x)/(1 - phi0))."""
    phi0 = cp[CP_PHI0]
    x = crush_x(phi, phi0)
    if x <= 0.0:
        return 0.0, 0.0
    a = cp[CP_A]
    ps = cp[CP_PSI_STAR]
    return ps * (math.expm1(a * x) / cp[CP_EM1]), ps * (a * math.exp(a * x) / cp[CP_EM1] / (1.0 - phi0))
