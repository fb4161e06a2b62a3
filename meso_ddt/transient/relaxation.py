"""Compaction source step (Eqs. 2, 3, 5) per cell at fixed specific volume
``V`` (m3/kg) and internal energy ``e`` (DESIGN 3).

* Eq. 2: ``dphi/dt = phi (1 - phi)/mu_c (P_s - beta)`` with
  ``rho_s = 1/(phi V)``, ``P_s = P_s(rho_s)`` (Murnaghan), ``beta`` of
  closure A.
* Eq. 3: ``dphi_tilde/dt = max(f(phi) - phi_tilde, 0)/mu_tilde``, or, in
  the equilibrium limit, ``phi_tilde = max(phi_tilde, f(phi))``.

Time integration: SDIRK2 (Alexander; L-stable, stiffly accurate, second
order, ``gamma = 1 - 1/sqrt(2)``), a Newton solve per stage (analytic
Jacobian, damped so that ``0 < phi < 1`` and ``phi - phi_tilde < psi_star``).
A cell at rest has zero residual and is accepted before any iteration.

Energy: at fixed ``V`` and ``e`` the thermal energy gains exactly
``-(Delta e_cold + Delta B)`` (``de_cold = -P_s dphi / rho``,
``dB = beta/rho (dphi - dphi_tilde)``, Eq. 6), which is the Eq. 5
dissipation ``[(P_s - beta) dphi + beta dphi_tilde]/rho`` integrated along
the step; it is returned in J/kg.

Closure A is assumed to have ``beta`` proportional to ``rho_s`` (so that
``beta = rho K y/(1-y)/rho_s0`` at fixed ``V``), which gives the partial
derivatives used by Newton.
"""
from __future__ import annotations

import math

from .._numba import njit, prange

from ..closures import CP_PSI_STAR, a_B, a_beta, a_beta_eq, a_dbeta_dphi, a_f, a_fprime
from ..eos import murn_dP_drho, murn_e_cold, murn_P_s

GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
TOL = 1e-8        # Newton accepts x + dx once |dx| <= TOL: quadratic convergence
                  # leaves an error ~ C dx^2 far below round-off
SKIP = 1e-15      # a cell whose change h G is within a few ulps of phi is left as it is
MAX_IT = 50


@njit(cache=True)
def _pow(x, a):
    """x**a with fast paths for integer and half-integer a (Murnaghan n = 9,
    closure A q = 1.5)."""
    ia = int(a)
    if a == ia:
        return x ** ia
    if a - ia == 0.5:
        return x ** ia * math.sqrt(x)
    return x ** a


@njit(cache=True)
def e_cold_fast(rho_s, ep):
    """Same as :func:`meso_ddt.eos.murn_e_cold` (J/kg), with :func:`_pow`."""
    n = ep[2]
    eta = rho_s / ep[0]
    return ep[1] / (n * ep[0]) * ((_pow(eta, n - 1.0) - 1.0) / (n - 1.0) + 1.0 / eta - 1.0)


@njit(cache=True)
def eval_eq(phi, V, pt_n, cp, ep, mu_c):
    """Fused form of :func:`rate_eq` (same closure A and Murnaghan formulas,
    two powers per call): (G, dG/dphi) at fixed V."""
    rs0, K0, n = ep[0], ep[1], ep[2]
    phi0, psi_s, q, K, cr0 = cp[0], cp[1], cp[2], cp[3], cp[4]
    rho = 1.0 / V
    rho_s = rho / phi
    eta = rho_s / rs0
    en1 = _pow(eta, n - 1.0)
    P_s = K0 / n * (en1 * eta - 1.0)
    c2 = K0 / rs0 * en1
    x = max(phi - phi0, 0.0) / (1.0 - phi0)
    y = 0.0
    dy = 0.0
    eq_branch = False
    if x > 0.0:
        xq = _pow(x, q)
        if phi - psi_s * xq > pt_n:
            eq_branch = True
            y = xq
            dy = q * xq / x / (1.0 - phi0)
    if not eq_branch:
        y = (phi - pt_n) / psi_s
        dy = 1.0 / psi_s
        if y <= 0.0:
            y = 0.0
            dy = 0.0
    one_y = 1.0 - y
    cb = rho / cr0 * K
    beta = cb * y / one_y
    dbeta = cb * dy / (one_y * one_y)
    k = phi * (1.0 - phi) / mu_c
    G = k * (P_s - beta)
    dG = (1.0 - 2.0 * phi) / mu_c * (P_s - beta) + k * (-c2 * rho_s / phi - dbeta)
    return G, dG


@njit(cache=True)
def _newton_eq(a, g, x, V, pt_n, cp, ep, mu_c):
    """Solve x - a - g G(x) = 0 from the guess x; returns (x, dG at the last
    iterate, iterations, ok)."""
    dG = 0.0
    for it in range(MAX_IT):
        G, dG = eval_eq(x, V, pt_n, cp, ep, mu_c)
        R = x - a - g * G
        if R == 0.0:
            return x, dG, it + 1, True
        dx = -R / (1.0 - g * dG)
        xn = x + dx
        for _ in range(60):
            if xn > 0.0 and xn < 1.0:   # valid in equilibrium mode (y < 1 follows)
                break
            dx *= 0.5
            xn = x + dx
        x = xn
        if abs(dx) <= TOL:
            return x, dG, it + 1, True
    return x, dG, MAX_IT, False


@njit(cache=True)
def rate_eq(phi, V, pt_n, cp, ep, mu_c):
    """Eq. 2 rate with phi_tilde = max(pt_n, f(phi)) and its phi-derivative
    at fixed V: (G (1/s), dG/dphi (1/s))."""
    rho_s = 1.0 / (phi * V)
    P_s = murn_P_s(rho_s, ep)
    f = a_f(phi, cp)
    if f > pt_n:
        beta = a_beta_eq(phi, rho_s, cp)
        dbeta = (a_dbeta_dphi(phi, f, rho_s, cp) - beta / phi) * (1.0 - a_fprime(phi, cp))
    else:
        beta = a_beta(phi, pt_n, rho_s, cp)
        dbeta = a_dbeta_dphi(phi, pt_n, rho_s, cp) - beta / phi
    dP = -murn_dP_drho(rho_s, ep) * rho_s / phi
    k = phi * (1.0 - phi) / mu_c
    G = k * (P_s - beta)
    dG = (1.0 - 2.0 * phi) / mu_c * (P_s - beta) + k * (dP - dbeta)
    return G, dG


@njit(cache=True)
def _valid(phi, pt, cp):
    return phi > 0.0 and phi < 1.0 and (phi - pt) < cp[CP_PSI_STAR]


@njit(cache=True)
def rates_finite(phi, pt, V, cp, ep, mu_c, mu_t):
    """Eq. 2 and Eq. 3 rates (finite mu_tilde) and their Jacobian at fixed V:
    (G, H, G_phi, G_pt, H_phi, H_pt)."""
    rho_s = 1.0 / (phi * V)
    P_s = murn_P_s(rho_s, ep)
    beta = a_beta(phi, pt, rho_s, cp)
    db = a_dbeta_dphi(phi, pt, rho_s, cp) - beta / phi   # d beta/dphi at fixed V, = -d beta/d pt
    dP = -murn_dP_drho(rho_s, ep) * rho_s / phi
    k = phi * (1.0 - phi) / mu_c
    G = k * (P_s - beta)
    G_phi = (1.0 - 2.0 * phi) / mu_c * (P_s - beta) + k * (dP - db)
    G_pt = k * db
    f = a_f(phi, cp)
    if f > pt:
        H = (f - pt) / mu_t
        H_phi = a_fprime(phi, cp) / mu_t
        H_pt = -1.0 / mu_t
    else:
        H = 0.0
        H_phi = 0.0
        H_pt = 0.0
    return G, H, G_phi, G_pt, H_phi, H_pt


@njit(cache=True)
def _stage_finite(a1, a2, g, x0, y0, V, cp, ep, mu_c, mu_t):
    """Solve (x, y) = (a1, a2) + g (G, H)(x, y); returns (x, y, iterations, ok)."""
    x, y = x0, y0
    if not _valid(x, y, cp):
        x, y = a1, a2
    for it in range(MAX_IT):
        G, H, Gx, Gy, Hx, Hy = rates_finite(x, y, V, cp, ep, mu_c, mu_t)
        R1 = x - a1 - g * G
        R2 = y - a2 - g * H
        if R1 == 0.0 and R2 == 0.0:
            return x, y, it, True
        j11 = 1.0 - g * Gx
        j12 = -g * Gy
        j21 = -g * Hx
        j22 = 1.0 - g * Hy
        det = j11 * j22 - j12 * j21
        dx = -(R1 * j22 - j12 * R2) / det
        dy = -(j11 * R2 - j21 * R1) / det
        xn, yn = x + dx, y + dy
        for _ in range(60):
            if _valid(xn, yn, cp):
                break
            dx *= 0.5
            dy *= 0.5
            xn, yn = x + dx, y + dy
        x, y = xn, yn
        if abs(dx) <= TOL and abs(dy) <= TOL:
            return x, y, it + 1, True
    return x, y, MAX_IT, False


@njit(cache=True)
def relax_cell(V, phi, pt, h, cp, ep, mu_c, mu_t, equilibrium):
    """One SDIRK2 step of length h (s) for one cell at fixed V.

    Returns (phi_new, phi_tilde_new, dissipation J/kg, Newton iterations, ok)."""
    g = GAMMA * h
    if equilibrium:
        G0, dG0 = eval_eq(phi, V, pt, cp, ep, mu_c)
        if abs(h * G0) <= SKIP * phi:
            return phi, pt, 0.0, 0, True
        # stage 1 from the linearly implicit Euler guess
        xg = phi + g * G0 / (1.0 - g * dG0)
        if not (xg > 0.0 and xg < 1.0):
            xg = phi
        x1, dG1, i1, ok1 = _newton_eq(phi, g, xg, V, pt, cp, ep, mu_c)
        G1 = (x1 - phi) / g          # G(x1) from the stage equation
        a = phi + (1.0 - GAMMA) * h * G1
        # stage 2 from the guess linearized about x1
        xg = (a + g * (G1 - dG1 * x1)) / (1.0 - g * dG1)
        if not (xg > 0.0 and xg < 1.0):
            xg = x1
        x2, _, i2, ok2 = _newton_eq(a, g, xg, V, pt, cp, ep, mu_c)
        pt2 = max(pt, a_f(x2, cp))
        it = i1 + i2
        ok = ok1 and ok2
    else:
        G0, H0, _, _, _, _ = rates_finite(phi, pt, V, cp, ep, mu_c, mu_t)
        if abs(h * G0) <= SKIP * phi and abs(h * H0) <= SKIP * phi:
            return phi, pt, 0.0, 0, True
        x1, y1, i1, ok1 = _stage_finite(phi, pt, g, phi + g * G0, pt + g * H0, V, cp, ep, mu_c, mu_t)
        G1, H1, _, _, _, _ = rates_finite(x1, y1, V, cp, ep, mu_c, mu_t)
        a1 = phi + (1.0 - GAMMA) * h * G1
        a2 = pt + (1.0 - GAMMA) * h * H1
        x2, pt2, i2, ok2 = _stage_finite(a1, a2, g, a1 + g * G1, a2 + g * H1, V, cp, ep, mu_c, mu_t)
        it = i1 + i2
        ok = ok1 and ok2
    # Eq. 5 dissipation = -(Delta e_cold + Delta B) at fixed V and e
    e_old = e_cold_fast(1.0 / (phi * V), ep) + a_B(phi, pt, cp)
    e_new = e_cold_fast(1.0 / (x2 * V), ep) + a_B(x2, pt2, cp)
    return x2, pt2, e_old - e_new, it, ok


@njit(cache=True)
def relax_all(V, phi, pt, h, cp, ep, mu_c, mu_t, equilibrium, diss, iters):
    """Source step of length h (s) in every cell (threads over cells); adds
    the Eq. 5 dissipation (J/kg) to ``diss``. ``iters`` (int64 scratch, one
    per cell) gets the Newton iterations, negative where Newton failed.
    Returns (max iterations in a cell, total iterations, failures)."""
    for i in prange(V.shape[0]):
        p2, q2, d, it, ok = relax_cell(V[i], phi[i], pt[i], h, cp, ep, mu_c, mu_t, equilibrium)
        phi[i] = p2
        pt[i] = q2
        diss[i] += d
        iters[i] = it if ok else -1
    it_max = 0
    it_sum = 0
    fails = 0
    for i in range(V.shape[0]):
        if iters[i] < 0:
            fails += 1
        else:
            it_sum += iters[i]
            if iters[i] > it_max:
                it_max = iters[i]
    return it_max, it_sum, fails
