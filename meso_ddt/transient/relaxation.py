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

:func:`relax_all` (all cells) does the equilibrium case array-at-a-time:
passes over blocks of cells that LLVM vectorizes, threads over blocks, and
:func:`relax_cell` for the cells that need more than one undamped Newton
iteration per stage; every cell's result is bit for bit relax_cell's. The
pass kernels use Numba's numpy error model (a zero divisor gives inf/NaN,
which Newton then rejects, instead of raising).
"""
from __future__ import annotations

import math

import numpy as np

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


@njit(cache=True, inline="always")
def _eq_rate(phi, rho, rho_s, P_s, c2, y, dy, cr0, K, mu_c):
    """(G, dG/dphi) of Eq. 2 at fixed V from closure A's ``y`` (and dy/dphi):
    ``beta = rho K y / (cr0 (1 - y))``; shared by :func:`eval_eq` and the
    block form."""
    one_y = 1.0 - y
    cb = rho / cr0 * K
    beta = cb * y / one_y
    dbeta = cb * dy / (one_y * one_y)
    k = phi * (1.0 - phi) / mu_c
    G = k * (P_s - beta)
    dG = (1.0 - 2.0 * phi) / mu_c * (P_s - beta) + k * (-c2 * rho_s / phi - dbeta)
    return G, dG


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
    return _eq_rate(phi, rho, rho_s, P_s, c2, y, dy, cr0, K, mu_c)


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


# ----------------------------------------------------------------------
# Array-at-a-time source step (equilibrium phi_tilde).
#
# relax_cell is one long chain of dependent divisions, square roots and
# branches (G0 -> guess -> Newton -> stage 2 -> energies), so one cell at a
# time runs at the latency of that chain. The same arithmetic done as passes
# over a block of cells has independent cells in every pass: the passes
# below are branch-free (selects) and compile to SIMD loops, and cells whose
# Newton solve is not the plain one-iteration case are redone by relax_cell.
# Every formula below is eval_eq / relax_cell's, operation for operation, so
# the result of a cell is bit for bit the same as relax_cell's.

BLOCK = 64        # cells per block: a block's scratch stays in L1, and the
                  # blocks are spread over the threads (relax_all) because the
                  # active cells lie in one part of the bed (behind the wave)
IPOW_MAX = 15     # integer parts of the exponents handled by _ipow (4 bits)


@njit(cache=True, inline="always", error_model="numpy")
def _ipow(x, k):
    """x**k for 0 <= k <= IPOW_MAX by the same square-and-multiply sequence
    as Numba's float**int (so bit for bit equal to ``x ** k``), unrolled so
    that a loop over cells with the same k vectorizes."""
    r = 1.0
    a = x
    if k & 1:
        r *= a
    a *= a
    if k & 2:
        r *= a
    a *= a
    if k & 4:
        r *= a
    a *= a
    if k & 8:
        r *= a
    return r


@njit(cache=True, inline="always", error_model="numpy")
def _upow(x, k, half):
    """:func:`_pow` for an exponent k + half/2 (k <= IPOW_MAX), bit for bit."""
    r = _ipow(x, k)
    if half:
        r = r * math.sqrt(x)
    return r


@njit(cache=True, inline="always", error_model="numpy")
def _eval_eq_v(phi, V, pt_n, rs0, K0, n, kn, hn, phi0, psi_s, q, kq, hq, K, cr0, mu_c):
    """:func:`eval_eq` with the exponents n - 1 = kn + hn/2 and q = kq + hq/2
    resolved outside the cell loop and both closure branches computed and
    selected (no data-dependent branch, so the cell loop vectorizes); the
    same operations in the same order, so (G, dG/dphi) are bit for bit
    eval_eq's. Units as eval_eq (1/s)."""
    rho = 1.0 / V
    rho_s = rho / phi
    eta = rho_s / rs0
    en1 = _upow(eta, kn, hn)
    P_s = K0 / n * (en1 * eta - 1.0)
    c2 = K0 / rs0 * en1
    x = max(phi - phi0, 0.0) / (1.0 - phi0)
    xq = _upow(x, kq, hq)
    eq_branch = x > 0.0 and phi - psi_s * xq > pt_n
    # non-equilibrium branch: y = (phi - pt_n)/psi_s clipped at 0
    yn = (phi - pt_n) / psi_s
    dyn = 1.0 / psi_s
    if yn <= 0.0:
        yn = 0.0
        dyn = 0.0
    y = xq if eq_branch else yn
    dy = (q * xq / x / (1.0 - phi0)) if eq_branch else dyn
    return _eq_rate(phi, rho, rho_s, P_s, c2, y, dy, cr0, K, mu_c)


@njit(cache=True, inline="always", error_model="numpy")
def _newton1(x, a, g, G, dG):
    """First Newton iterate of x - a - g G(x) = 0 from x, as _newton_eq
    would return it after one iteration without damping (R == 0, or
    0 < x + dx < 1 and |dx| <= TOL); NaN in every other case (those cells
    are redone by relax_cell). NaN rather than a flag keeps the cell loops
    down to few arrays (LLVM vectorizes a loop only if it can check the
    overlap of its arrays with a few comparisons)."""
    R = x - a - g * G
    dx = -R / (1.0 - g * dG)
    xn = x + dx
    ok = (xn > 0.0 and xn < 1.0) and abs(dx) <= TOL
    if R == 0.0:       # _newton_eq returns x itself
        xn = x
        ok = True
    return xn if ok else math.nan


@njit(cache=True, error_model="numpy")
def _pass_start(lo, hi, V, phi, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_xg, s_st):
    """Pass 1: rate G0 at the old state, skip test (``s_st`` 0 at rest, else
    1) and the stage-1 guess phi + g G0/(1 - g dG0) (linearly implicit Euler)
    to ``s_xg``."""
    rs0, K0, n = ep[0], ep[1], ep[2]
    phi0, psi_s, q, K, cr0 = cp[0], cp[1], cp[2], cp[3], cp[4]
    g = GAMMA * h
    for i in range(lo, hi):
        p = phi[i]
        G0, dG0 = _eval_eq_v(p, V[i], pt[i], rs0, K0, n, kn, hn, phi0, psi_s, q, kq, hq, K, cr0, mu_c)
        xg = p + g * G0 / (1.0 - g * dG0)
        if not (xg > 0.0 and xg < 1.0):
            xg = p
        s_xg[i] = xg
        s_st[i] = 0 if abs(h * G0) <= SKIP * p else 1    # as relax_cell (a NaN rate is not skipped)


@njit(cache=True, error_model="numpy")
def _pass_stage1(lo, hi, V, phi, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_xg, s_a, s_g2):
    """Pass 2: stage-1 Newton iteration from the guess ``s_xg``; stage-2
    start ``a = phi + (1 - gamma) h G1`` to ``s_a`` and the stage-2 guess
    linearized about x1 to ``s_g2`` (NaN where stage 1 needs relax_cell).
    (Every pass writes arrays it does not read: LLVM does not vectorize a
    loop that reads and writes one array through Numba's index.)"""
    rs0, K0, n = ep[0], ep[1], ep[2]
    phi0, psi_s, q, K, cr0 = cp[0], cp[1], cp[2], cp[3], cp[4]
    g = GAMMA * h
    c1 = (1.0 - GAMMA) * h
    for i in range(lo, hi):
        p = phi[i]
        xg = s_xg[i]
        G, dG = _eval_eq_v(xg, V[i], pt[i], rs0, K0, n, kn, hn, phi0, psi_s, q, kq, hq, K, cr0, mu_c)
        x1 = _newton1(xg, p, g, G, dG)
        G1 = (x1 - p) / g             # G(x1) from the stage equation
        a = p + c1 * G1
        xg2 = (a + g * (G1 - dG * x1)) / (1.0 - g * dG)
        if not (xg2 > 0.0 and xg2 < 1.0):
            xg2 = x1                  # NaN stays NaN
        s_a[i] = a
        s_g2[i] = xg2


@njit(cache=True, error_model="numpy")
def _pass_stage2(lo, hi, V, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_g2, s_a, s_x):
    """Pass 3: stage-2 Newton iteration from ``s_g2``; the new phi to ``s_x``
    (NaN where either stage needs relax_cell)."""
    rs0, K0, n = ep[0], ep[1], ep[2]
    phi0, psi_s, q, K, cr0 = cp[0], cp[1], cp[2], cp[3], cp[4]
    g = GAMMA * h
    for i in range(lo, hi):
        xg = s_g2[i]
        G, dG = _eval_eq_v(xg, V[i], pt[i], rs0, K0, n, kn, hn, phi0, psi_s, q, kq, hq, K, cr0, mu_c)
        s_x[i] = _newton1(xg, s_a[i], g, G, dG)


@njit(cache=True, inline="always", error_model="numpy")
def e_cold_k(rho_s, rs0, K0, n, kn, hn):
    """:func:`e_cold_fast` (J/kg) with n - 1 = kn + hn/2 resolved outside the
    cell loop (vectorizable), bit for bit the same."""
    eta = rho_s / rs0
    return K0 / (n * rs0) * ((_upow(eta, kn, hn) - 1.0) / (n - 1.0) + 1.0 / eta - 1.0)


@njit(cache=True, error_model="numpy")
def _pass_cold(lo, hi, V, phi, ep, kn, hn, s_x, s_eo, s_ec):
    """Pass 4: e_cold (J/kg, as :func:`e_cold_fast`) at the old phi to
    ``s_eo`` and at the new phi ``s_x`` to ``s_ec``."""
    rs0, K0, n = ep[0], ep[1], ep[2]
    for i in range(lo, hi):
        Vi = V[i]
        s_eo[i] = e_cold_k(1.0 / (phi[i] * Vi), rs0, K0, n, kn, hn)
        s_ec[i] = e_cold_k(1.0 / (s_x[i] * Vi), rs0, K0, n, kn, hn)


@njit(cache=True)
def _pass_finish(lo, hi, V, phi, pt, h, cp, ep, mu_c, mu_t, diss, iters, s_x, s_eo, s_ec, s_st):
    """Pass 5: phi_tilde = max(phi_tilde, f(phi)), B (:func:`a_f`,
    :func:`a_B`: libm pow and log1p, not vectorized) and the Eq. 5
    dissipation e_old - e_new (J/kg) of the cells done in passes 1-4; cells
    at rest are left as they are, and the others (``s_x`` NaN) are redone
    from the old state by relax_cell."""
    for i in range(lo, hi):
        x2 = s_x[i]
        if s_st[i] == 0:
            diss[i] += 0.0
            iters[i] = 0
        elif x2 == x2:
            p = phi[i]
            q0 = pt[i]
            pt2 = max(q0, a_f(x2, cp))
            e_old = s_eo[i] + a_B(p, q0, cp)
            e_new = s_ec[i] + a_B(x2, pt2, cp)
            phi[i] = x2
            pt[i] = pt2
            diss[i] += e_old - e_new
            iters[i] = 2
        else:
            p2, q2, d, it, ok = relax_cell(V[i], phi[i], pt[i], h, cp, ep, mu_c, mu_t, True)
            phi[i] = p2
            pt[i] = q2
            diss[i] += d
            iters[i] = it if ok else -1


@njit(cache=True)
def _relax_block_eq(lo, hi, V, phi, pt, h, cp, ep, mu_c, mu_t, diss, iters,
                    kn, hn, kq, hq, s_xg, s_a, s_g2, s_x, s_eo, s_ec, s_st):
    """SDIRK2 source step (equilibrium phi_tilde) of cells lo..hi-1 in five
    passes, bit for bit :func:`relax_cell` per cell. ``s_*`` is scratch
    (length >= hi); ``s_st`` 0 for a cell at rest (skipped), 1 otherwise.
    A cell whose stages are not both done in one undamped Newton iteration
    (``s_x`` NaN) is redone by relax_cell. Passes 2-4 run only over the
    block's active range (the bed ahead of the wave is at rest)."""
    _pass_start(lo, hi, V, phi, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_xg, s_st)
    a0 = lo
    while a0 < hi and s_st[a0] == 0:
        a0 += 1
    a1 = hi
    while a1 > a0 and s_st[a1 - 1] == 0:
        a1 -= 1
    if a1 > a0:
        _pass_stage1(a0, a1, V, phi, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_xg, s_a, s_g2)
        _pass_stage2(a0, a1, V, pt, h, cp, ep, mu_c, kn, hn, kq, hq, s_g2, s_a, s_x)
        _pass_cold(a0, a1, V, phi, ep, kn, hn, s_x, s_eo, s_ec)
    _pass_finish(lo, hi, V, phi, pt, h, cp, ep, mu_c, mu_t, diss, iters, s_x, s_eo, s_ec, s_st)


@njit(cache=True)
def _split_exponent(a):
    """(k, half, ok): a = k + half/2 with 0 <= k <= IPOW_MAX, as _pow's fast paths."""
    ia = int(a)
    if a >= 0.0 and ia <= IPOW_MAX:
        if a == ia:
            return ia, False, True
        if a - ia == 0.5:
            return ia, True, True
    return 0, False, False


@njit(cache=True)
def _spread_step(m):
    """The integer nearest m (sqrt(5) - 1)/2 that is coprime to m (1 for m <= 2)."""
    if m <= 2:
        return 1
    c = int(0.6180339887498949 * m + 0.5)
    for d in range(m):
        for s in (c + d, c - d):
            if 0 < s < m:
                a, b = s, m
                while b:
                    a, b = b, a % b
                if a == 1:
                    return s
    return 1


# Not cached on disk (the callers are): a cached caller compiled against a
# cached parallel callee loaded from another process's cache segfaults when
# both are loaded from the cache later (the parfor kernel names do not match;
# numba/numba issues 8578, 10128). Uncached, relax_all's code is linked into
# the cached callers (stepper.strang_step, advance, coupled.hydro_chunk), and
# only a direct call (tests, benchmarks) compiles it afresh.
@njit(parallel=True)
def relax_all(V, phi, pt, h, cp, ep, mu_c, mu_t, equilibrium, diss, iters):
    """Source step of length h (s) in every cell; adds the Eq. 5 dissipation
    (J/kg) to ``diss``. ``iters`` (int64 scratch, one per cell) gets the
    Newton iterations, negative where Newton failed. Returns (max iterations
    in a cell, total iterations, failures).

    Each cell gets exactly :func:`relax_cell`'s result. With equilibrium
    phi_tilde and the exponents n - 1 and q integer or half-integer (<= 15)
    the cells go in blocks of BLOCK through :func:`_relax_block_eq`, the
    blocks dealt to the threads in turn; otherwise relax_cell per cell."""
    N = V.shape[0]
    kn, hn, okn = _split_exponent(ep[2] - 1.0)
    kq, hq, okq = _split_exponent(cp[2])
    if equilibrium and okn and okq:
        s_xg = np.empty(N)
        s_a = np.empty(N)
        s_g2 = np.empty(N)
        s_x = np.empty(N)
        s_eo = np.empty(N)
        s_ec = np.empty(N)
        s_st = np.empty(N, dtype=np.int64)
        nblk = (N + BLOCK - 1) // BLOCK
        # prange hands each thread one contiguous range of j; j -> b = j P mod nblk
        # (P coprime to nblk, near nblk/golden ratio) spreads every such range
        # over the bed, so the threads share the active region behind the wave
        P = _spread_step(nblk)
        for j in prange(nblk):
            b = (j * P) % nblk
            lo = b * BLOCK
            hi = min(lo + BLOCK, N)
            _relax_block_eq(lo, hi, V, phi, pt, h, cp, ep, mu_c, mu_t, diss, iters,
                            kn, hn, kq, hq, s_xg, s_a, s_g2, s_x, s_eo, s_ec, s_st)
    else:
        for i in prange(N):
            p2, q2, d, it, ok = relax_cell(V[i], phi[i], pt[i], h, cp, ep, mu_c, mu_t, equilibrium)
            phi[i] = p2
            pt[i] = q2
            diss[i] += d
            iters[i] = it if ok else -1
    it_max = 0
    it_sum = 0
    fails = 0
    for i in range(N):
        if iters[i] < 0:
            fails += 1
        else:
            it_sum += iters[i]
            if iters[i] > it_max:
                it_max = iters[i]
    return it_max, it_sum, fails
