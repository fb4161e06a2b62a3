"""The bulk material as kernels see it: a closure and a solid, one
definition of every formula the solvers use (docs/model.md, docs/closures.md, docs/solids.md).

A *model* ``m`` is the tuple ``(closure handle, cp, solid handle, ep)``
made by :class:`meso_ddt.model.Model`; the functions below take it first.
From the closure's ``psi_eq``, ``B``, ``dB`` and the solid's ``state``,
``e_cold`` (:mod:`meso_ddt.closures`, :mod:`meso_ddt.solids`)::

    f(phi)               = phi - psi_eq(phi)                  equilibrium no-load fraction
    f'(phi)              = 1 - dpsi_eq/dphi
    B(phi, phi_tilde)    = B(phi - phi_tilde)                 [J/kg]  Eq. 6
    beta(phi, pt, rho_s) = rho_s phi B'(phi - pt)             [Pa]    Eq. 6: dB = beta/rho dpsi
    beta_eq(phi, rho_s)  = beta(phi, f(phi), rho_s)
    P_s, c2, e_cold      from the solid                       [Pa, m2 s-2, J/kg]

and, at fixed specific volume ``V = 1/rho`` (the compaction source step),
``beta = rho B'(psi)`` with ``dbeta/dphi = rho B''(psi) dpsi/dphi``.
They are small ``@njit`` functions inlined by Numba (numpy error model: a
zero divisor gives inf/NaN, which the solvers reject), so a kernel's call
reaches the plug-in's function directly.
"""
from __future__ import annotations

from ._numba import njit
from .dispatch import (closure_B, closure_dB, closure_psi_eq, closure_psi_max, solid_compressible,
                       solid_e_cold, solid_state)

M_CL, M_CP, M_SO, M_EP = range(4)


@njit(cache=True, error_model="numpy", inline="always")
def psi_eq(m, phi):
    """(phi - f(phi), 1 - f'(phi)) of the closure."""
    return closure_psi_eq(m[M_CL], phi, m[M_CP])


@njit(cache=True, error_model="numpy", inline="always")
def f(m, phi):
    """Equilibrium no-load volume fraction f(phi)."""
    return phi - psi_eq(m, phi)[0]


@njit(cache=True, error_model="numpy", inline="always")
def fprime(m, phi):
    """df/dphi."""
    return 1.0 - psi_eq(m, phi)[1]


@njit(cache=True, error_model="numpy", inline="always")
def B(m, phi, phi_tilde):
    """Recoverable compaction energy B(phi - phi_tilde) (J/kg), Eq. 6."""
    return closure_B(m[M_CL], phi - phi_tilde, m[M_CP])


@njit(cache=True, error_model="numpy", inline="always")
def dB(m, psi):
    """(B'(psi), B''(psi)) (J/kg)."""
    return closure_dB(m[M_CL], psi, m[M_CP])


@njit(cache=True, error_model="numpy", inline="always")
def psi_max(m):
    """Lock-up bound on phi - phi_tilde."""
    return closure_psi_max(m[M_CL], m[M_CP])


@njit(cache=True, error_model="numpy", inline="always")
def beta(m, phi, phi_tilde, rho_s):
    """Intragranular stress beta = rho_s phi B'(phi - phi_tilde) (Pa)."""
    return rho_s * phi * dB(m, phi - phi_tilde)[0]


@njit(cache=True, error_model="numpy", inline="always")
def beta_eq(m, phi, rho_s):
    """beta on the equilibrium branch phi_tilde = f(phi) (Pa)."""
    return rho_s * phi * dB(m, psi_eq(m, phi)[0])[0]


@njit(cache=True, error_model="numpy", inline="always")
def stress_fixed_V(m, phi, pt_n, rho):
    """(beta, dbeta/dphi) at fixed V = 1/rho (Pa) with phi_tilde =
    max(pt_n, f(phi)) (Eq. 3's equilibrium limit): on the equilibrium branch
    (f(phi) > pt_n) psi follows psi_eq, otherwise psi = phi - pt_n (no load
    below pt_n)."""
    pe, dpe = psi_eq(m, phi)
    if pe > 0.0 and phi - pe > pt_n:
        psi = pe
        dpsi = dpe
    else:
        psi = phi - pt_n
        dpsi = 1.0
        if psi <= 0.0:
            psi = 0.0
            dpsi = 0.0
    b1, b2 = dB(m, psi)
    return rho * b1, rho * b2 * dpsi


@njit(cache=True, error_model="numpy", inline="always")
def stress_partials_V(m, phi, phi_tilde, rho):
    """(beta, dbeta/dphi, dbeta/dphi_tilde) at fixed V = 1/rho and free
    phi_tilde (Eq. 3 with finite mu_tilde)."""
    b1, b2 = dB(m, phi - phi_tilde)
    return rho * b1, rho * b2, -rho * b2


@njit(cache=True, error_model="numpy", inline="always")
def rho_s_of(phi, V):
    """Solid density 1/(phi V) (kg m-3)."""
    return 1.0 / (phi * V)


@njit(cache=True, error_model="numpy", inline="always")
def solid_state_of(m, rho_s):
    """(P_s (Pa), c2 = dP_s/drho_s (m2 s-2))."""
    return solid_state(m[M_SO], rho_s, m[M_EP])


@njit(cache=True, error_model="numpy", inline="always")
def e_cold(m, rho_s):
    """Cold energy (J/kg)."""
    return solid_e_cold(m[M_SO], rho_s, m[M_EP])


@njit(cache=True, error_model="numpy", inline="always")
def compressible(m):
    """True if the solid has a cold curve."""
    return solid_compressible(m[M_SO])


# The Eq. 2 and Eq. 3 rates and their partials: one definition for the
# explicit source step (:mod:`meso_ddt.transient.relaxation`), the implicit
# Newton assembly (:mod:`meso_ddt.transient.implicit.cells`) and the
# steady particle path (:mod:`meso_ddt.steady.path`). The operation order
# is part of the definition (the pinned reference outputs are bit for bit).

@njit(cache=True, error_model="numpy", inline="always")
def compaction_rate(phi, P_s, beta, mu_c):
    """Eq. 2: Dphi/Dt = phi (1 - phi)/mu_c (P_s - beta) (1/s); P_s, beta in
    Pa, mu_c in Pa s."""
    return phi * (1.0 - phi) / mu_c * (P_s - beta)


@njit(cache=True, error_model="numpy", inline="always")
def compaction_partial(phi, dP_s, dbeta, mu_c):
    """A partial of Eq. 2 with phi held fixed: phi (1 - phi)/mu_c (dP_s -
    dbeta), for the partials (dP_s, dbeta) of P_s and beta in one variable
    (V or phi_tilde)."""
    return phi * (1.0 - phi) / mu_c * (dP_s - dbeta)


@njit(cache=True, error_model="numpy", inline="always")
def compaction_rate_dphi(phi, P_s, beta, dP_s, dbeta, mu_c):
    """dG/dphi of Eq. 2 (1/s), with dP_s = dP_s/dphi and dbeta = dbeta/dphi
    (Pa) along the same path (fixed V in the tube)."""
    return (1.0 - 2.0 * phi) / mu_c * (P_s - beta) + compaction_partial(phi, dP_s, dbeta, mu_c)


@njit(cache=True, error_model="numpy", inline="always")
def relaxation_rate(f_phi, fp_phi, phi_tilde, mu_t):
    """Eq. 3 with a finite relaxation time mu_t = mu_tilde (s): (H, dH/dphi,
    dH/dphi_tilde) (1/s) with H = (f(phi) - phi_tilde)/mu_t while f(phi) >
    phi_tilde (loading), 0 otherwise (no unloading); ``fp_phi`` = f'(phi)."""
    if f_phi > phi_tilde:
        return (f_phi - phi_tilde) / mu_t, fp_phi / mu_t, -1.0 / mu_t
    return 0.0, 0.0, 0.0


# rows of :func:`evaluate` (the Python face of the model)
(EV_F, EV_FPRIME, EV_B, EV_BETA, EV_BETA_EQ, EV_P_S, EV_C2, EV_E_COLD, EV_DB, EV_D2B) = range(10)
N_EV = 10


@njit(cache=True)
def evaluate(m, phi, phi_tilde, rho_s, out):
    """Every formula above at arrays ``phi``, ``phi_tilde``, ``rho_s``
    (same shape, 1-D) into ``out[EV_*, :]`` (the Python face,
    :class:`meso_ddt.model.Model`)."""
    for i in range(phi.shape[0]):
        p, pt, r = phi[i], phi_tilde[i], rho_s[i]
        pe, dpe = psi_eq(m, p)
        out[EV_F, i] = p - pe
        out[EV_FPRIME, i] = 1.0 - dpe
        out[EV_B, i] = B(m, p, pt)
        out[EV_BETA, i] = beta(m, p, pt, r)
        out[EV_BETA_EQ, i] = beta_eq(m, p, r)
        P_s, c2 = solid_state_of(m, r)
        out[EV_P_S, i] = P_s
        out[EV_C2, i] = c2
        out[EV_E_COLD, i] = e_cold(m, r)
        d1, d2 = dB(m, p - pt)
        out[EV_DB, i] = d1
        out[EV_D2B, i] = d2
