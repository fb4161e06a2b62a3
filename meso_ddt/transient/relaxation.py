"""Compaction source step (Eqs. 2, 3, 5) per cell at fixed specific volume
``V`` (m3/kg) and internal energy ``e``.

* Eq. 2: ``dphi/dt = phi (1 - phi)/mu_c (P_s - beta)`` with
  ``rho_s = 1/(phi V)``, ``P_s = P_s(rho_s)`` of the solid and ``beta`` of
  the closure (:mod:`meso_ddt.material`; the model ``m`` is the kernels'
  (closure, solid) tuple).
* Eq. 3: ``dphi_tilde/dt = max(f(phi) - phi_tilde, 0)/mu_tilde``, or, in
  the equilibrium limit, ``phi_tilde = max(phi_tilde, f(phi))``.

Time integration: SDIRK2 (Alexander; L-stable, stiffly accurate, second
order, diagonal ``d = 1 - 1/sqrt(2)``, :data:`meso_ddt.tableau.SDIRK2`), a
Newton solve per stage (analytic Jacobian, damped so that ``0 < phi < 1`` and ``phi - phi_tilde < psi_star``).
A cell at rest has zero residual and is accepted before any iteration.

Energy: at fixed ``V`` and ``e`` the thermal energy gains exactly
``-(Delta e_cold + Delta B)`` (``de_cold = -P_s dphi / rho``,
``dB = beta/rho (dphi - dphi_tilde)``, Eq. 6), which is the Eq. 5
dissipation ``[(P_s - beta) dphi + beta dphi_tilde]/rho`` integrated along
the step; it is returned in J/kg.

Every closure has ``beta = rho_s phi B'(phi - phi_tilde) = rho B'`` (Eq. 6),
so at fixed ``V`` the Newton derivatives come from ``B''``.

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
from ..tableau import SDIRK2
from ..material import (B, compaction_partial, compaction_rate, compaction_rate_dphi, e_cold, f, psi_eq, psi_max,
                        relaxation_rate, rho_s_of, solid_state_of, stress_fixed_V, stress_partials_V)
from .state import row_length
from .state import (ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_NEWTON_FAIL, ACC_NEWTON_MAX, ACC_NEWTON_SUM, DE_STEP, PHI,
                    PHI_TILDE, S_EQUILIBRIUM, S_MU_C, S_MU_TILDE, S_NEWTON_MAXIT, V)

D_SDIRK = SDIRK2.d   # the diagonal coefficient of both stages (meso_ddt.tableau)
TOL = 1e-8        # Newton accepts x + dx once |dx| <= TOL: quadratic convergence
                  # leaves an error ~ C dx^2 far below round-off
SKIP = 1e-15      # a cell whose change h G is within a few ulps of phi is left as it is


@njit(cache=True, error_model="numpy", inline="always")
def eval_eq(phi, V, phi_t_n, m, mu_c):
    """Eq. 2 rate at fixed V with phi_tilde = max(phi_t_n, f(phi)) and its
    phi-derivative: (G (1/s), dG/dphi (1/s)), ``G = phi (1 - phi)/mu_c
    (P_s - beta)`` (:func:`meso_ddt.material.stress_fixed_V`). One
    definition for the cell-by-cell and the block passes (inlined by Numba,
    so that the passes' cell loops hold no call and LLVM vectorizes them)."""
    rho = 1.0 / V
    rho_s = rho_s_of(phi, V)
    P_s, c2 = solid_state_of(m, rho_s)
    beta, dbeta = stress_fixed_V(m, phi, phi_t_n, rho)
    G = compaction_rate(phi, P_s, beta, mu_c)
    dG = compaction_rate_dphi(phi, P_s, beta, -c2 * rho_s / phi, dbeta, mu_c)
    return G, dG


@njit(cache=True)
def _newton_eq(a, g, x, V, phi_t_n, m, mu_c, maxit):
    """Solve x - a - g G(x) = 0 from the guess x; returns (x, dG at the last
    iterate, iterations, ok)."""
    dG = 0.0
    for it in range(maxit):
        G, dG = eval_eq(x, V, phi_t_n, m, mu_c)
        R = x - a - g * G
        if R == 0.0:
            return x, dG, it + 1, True
        dx = -R / (1.0 - g * dG)
        xn = x + dx
        for _ in range(60):
            if xn > 0.0 and xn < 1.0:   # valid in equilibrium mode (psi < psi_max follows)
                break
            dx *= 0.5
            xn = x + dx
        x = xn
        if abs(dx) <= TOL:
            return x, dG, it + 1, True
    return x, dG, maxit, False


@njit(cache=True)
def _valid(phi, phi_t, m):
    return phi > 0.0 and phi < 1.0 and (phi - phi_t) < psi_max(m)


@njit(cache=True, error_model="numpy")
def rates_finite(phi, phi_t, V, m, mu_c, mu_t):
    """Eq. 2 and Eq. 3 rates (finite mu_tilde) and their Jacobian at fixed V:
    (G, H, G_phi, G_pt, H_phi, H_pt) (1/s)."""
    rho = 1.0 / V
    rho_s = rho_s_of(phi, V)
    P_s, c2 = solid_state_of(m, rho_s)
    beta, b_phi, b_pt = stress_partials_V(m, phi, phi_t, rho)
    G = compaction_rate(phi, P_s, beta, mu_c)
    G_phi = compaction_rate_dphi(phi, P_s, beta, -c2 * rho_s / phi, b_phi, mu_c)
    G_pt = compaction_partial(phi, 0.0, b_pt, mu_c)
    pe, dpe = psi_eq(m, phi)
    H, H_phi, H_pt = relaxation_rate(phi - pe, 1.0 - dpe, phi_t, mu_t)
    return G, H, G_phi, G_pt, H_phi, H_pt


@njit(cache=True)
def _stage_finite(a1, a2, g, x0, y0, V, m, mu_c, mu_t, maxit):
    """Solve (x, y) = (a1, a2) + g (G, H)(x, y); returns (x, y, iterations, ok)."""
    x, y = x0, y0
    if not _valid(x, y, m):
        x, y = a1, a2
    for it in range(maxit):
        G, H, Gx, Gy, Hx, Hy = rates_finite(x, y, V, m, mu_c, mu_t)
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
            if _valid(xn, yn, m):
                break
            dx *= 0.5
            dy *= 0.5
            xn, yn = x + dx, y + dy
        x, y = xn, yn
        if abs(dx) <= TOL and abs(dy) <= TOL:
            return x, y, it + 1, True
    return x, y, maxit, False


@njit(cache=True)
def stored_energy(m, V, phi, phi_t):
    """e_cold + B (J/kg): the energy a source step at fixed V and e trades
    against the thermal energy (Eq. 5 dissipation = its decrease)."""
    return e_cold(m, rho_s_of(phi, V)) + B(m, phi, phi_t)


@njit(cache=True)
def relax_cell(V, phi, phi_t, h, m, s):
    """One SDIRK2 step of length h (s) for one cell at fixed V, with the
    run's settings ``s`` (``S_MU_C``, ``S_MU_TILDE``, ``S_EQUILIBRIUM``,
    ``S_NEWTON_MAXIT``).

    Returns (phi_new, phi_tilde_new, dissipation J/kg, Newton iterations, ok)."""
    mu_c, mu_t = s[S_MU_C], s[S_MU_TILDE]
    maxit = int(s[S_NEWTON_MAXIT])
    g = D_SDIRK * h
    if s[S_EQUILIBRIUM] != 0.0:
        G0, dG0 = eval_eq(phi, V, phi_t, m, mu_c)
        if abs(h * G0) <= SKIP * phi:
            return phi, phi_t, 0.0, 0, True
        # stage 1 from the linearly implicit Euler guess
        xg = phi + g * G0 / (1.0 - g * dG0)
        if not (xg > 0.0 and xg < 1.0):
            xg = phi
        x1, dG1, i1, ok1 = _newton_eq(phi, g, xg, V, phi_t, m, mu_c, maxit)
        G1 = (x1 - phi) / g          # G(x1) from the stage equation
        a = phi + (1.0 - D_SDIRK) * h * G1
        # stage 2 from the guess linearized about x1
        xg = (a + g * (G1 - dG1 * x1)) / (1.0 - g * dG1)
        if not (xg > 0.0 and xg < 1.0):
            xg = x1
        x2, _, i2, ok2 = _newton_eq(a, g, xg, V, phi_t, m, mu_c, maxit)
        phi_t2 = max(phi_t, f(m, x2))
        it = i1 + i2
        ok = ok1 and ok2
    else:
        G0, H0, _, _, _, _ = rates_finite(phi, phi_t, V, m, mu_c, mu_t)
        if abs(h * G0) <= SKIP * phi and abs(h * H0) <= SKIP * phi:
            return phi, phi_t, 0.0, 0, True
        x1, y1, i1, ok1 = _stage_finite(phi, phi_t, g, phi + g * G0, phi_t + g * H0, V, m, mu_c, mu_t, maxit)
        G1, H1, _, _, _, _ = rates_finite(x1, y1, V, m, mu_c, mu_t)
        a1 = phi + (1.0 - D_SDIRK) * h * G1
        a2 = phi_t + (1.0 - D_SDIRK) * h * H1
        x2, phi_t2, i2, ok2 = _stage_finite(a1, a2, g, a1 + g * G1, a2 + g * H1, V, m, mu_c, mu_t, maxit)
        it = i1 + i2
        ok = ok1 and ok2
    # Eq. 5 dissipation = -(Delta e_cold + Delta B) at fixed V and e
    return x2, phi_t2, stored_energy(m, V, phi, phi_t) - stored_energy(m, V, x2, phi_t2), it, ok


# ----------------------------------------------------------------------
# Array-at-a-time source step (equilibrium phi_tilde).
#
# relax_cell is one long chain of dependent divisions, square roots and
# branches (G0 -> guess -> Newton -> stage 2 -> energies), so one cell at a
# time runs at the latency of that chain. The same arithmetic done as passes
# over a block of cells has independent cells in every pass: the passes
# below are branch-free (selects) and compile to SIMD loops, and cells whose
# Newton solve is not the plain one-iteration case are redone by relax_cell.
# Every pass calls relax_cell's own functions (eval_eq, stored_energy) in the
# same order, so the result of a cell is bit for bit relax_cell's.

BLOCK = 64        # cells per block: a block's scratch stays in L1, and the
                  # blocks are spread over the threads (relax_all) because the
                  # active cells lie in one part of the bed (behind the wave)
# The passes' scratch, grouped so that no pass reads one row of an array
# and writes another row of the same array (LLVM then cannot vectorize
# the loop): pass 1 writes ``s1``, pass 2 reads ``s1`` and writes ``s2``,
# pass 3 reads ``s2`` and writes ``s3``, pass 4 reads ``s3`` and writes
# ``s4``; pass 5 reads them all.
S1_XG, S1_ST = range(2)       # stage-1 guess, 0 at rest / 1 active
S2_A, S2_G2 = range(2)        # stage-2 start and guess
S4_EO, S4_EC = range(2)       # e_cold at the old and the new phi


@njit(cache=True, error_model="numpy")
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
def _pass_start(lo, hi, V, phi, phi_t, h, m, mu_c, s_xg, s_st):
    """Pass 1: rate G0 at the old state, skip test (``s_st`` 0 at rest, else
    1) and the stage-1 guess phi + g G0/(1 - g dG0) (linearly implicit Euler)
    to ``s_xg``."""
    g = D_SDIRK * h
    for i in range(lo, hi):
        p = phi[i]
        G0, dG0 = eval_eq(p, V[i], phi_t[i], m, mu_c)
        xg = p + g * G0 / (1.0 - g * dG0)
        if not (xg > 0.0 and xg < 1.0):
            xg = p
        s_xg[i] = xg
        s_st[i] = 0.0 if abs(h * G0) <= SKIP * p else 1.0    # as relax_cell (a NaN rate is not skipped)


@njit(cache=True, error_model="numpy")
def _pass_stage1(lo, hi, V, phi, phi_t, h, m, mu_c, s_xg, s_a, s_g2):
    """Pass 2: stage-1 Newton iteration from the guess ``s_xg``; stage-2
    start ``a = phi + (1 - gamma) h G1`` to ``s_a`` and the stage-2 guess
    linearized about x1 to ``s_g2`` (NaN where stage 1 needs relax_cell).
    (Every pass writes arrays it does not read: LLVM does not vectorize a
    loop that reads and writes one array through Numba's index.)"""
    g = D_SDIRK * h
    c1 = (1.0 - D_SDIRK) * h
    for i in range(lo, hi):
        p = phi[i]
        xg = s_xg[i]
        G, dG = eval_eq(xg, V[i], phi_t[i], m, mu_c)
        x1 = _newton1(xg, p, g, G, dG)
        G1 = (x1 - p) / g             # G(x1) from the stage equation
        a = p + c1 * G1
        xg2 = (a + g * (G1 - dG * x1)) / (1.0 - g * dG)
        if not (xg2 > 0.0 and xg2 < 1.0):
            xg2 = x1                  # NaN stays NaN
        s_a[i] = a
        s_g2[i] = xg2


@njit(cache=True, error_model="numpy")
def _pass_stage2(lo, hi, V, phi_t, h, m, mu_c, s_g2, s_a, s_x):
    """Pass 3: stage-2 Newton iteration from ``s_g2``; the new phi to ``s_x``
    (NaN where either stage needs relax_cell)."""
    g = D_SDIRK * h
    for i in range(lo, hi):
        xg = s_g2[i]
        G, dG = eval_eq(xg, V[i], phi_t[i], m, mu_c)
        s_x[i] = _newton1(xg, s_a[i], g, G, dG)


@njit(cache=True, error_model="numpy")
def _pass_cold(lo, hi, V, phi, m, s_x, s_eo, s_ec):
    """Pass 4: e_cold (J/kg) at the old phi to ``s_eo`` and at the new phi
    ``s_x`` to ``s_ec``."""
    for i in range(lo, hi):
        Vi = V[i]
        s_eo[i] = e_cold(m, rho_s_of(phi[i], Vi))
        s_ec[i] = e_cold(m, rho_s_of(s_x[i], Vi))


@njit(cache=True)
def _pass_finish(lo, hi, q, h, m, s, iters, s1, s3, s4):
    """Pass 5: phi_tilde = max(phi_tilde, f(phi)), B (log1p, not vectorized)
    and the Eq. 5 dissipation e_old - e_new (J/kg) of the cells done in
    passes 1-4 (:func:`stored_energy` split in its two terms); cells at rest
    are left as they are, and the others (new phi ``s3`` NaN) are redone
    from the old state by relax_cell."""
    Vq = q[V]
    phi = q[PHI]
    phi_t = q[PHI_TILDE]
    diss = q[DE_STEP]
    s_st = s1[S1_ST]
    s_eo, s_ec = s4[S4_EO], s4[S4_EC]
    for i in range(lo, hi):
        x2 = s3[i]
        if s_st[i] == 0.0:
            diss[i] += 0.0
            iters[i] = 0.0
        elif x2 == x2:
            p = phi[i]
            q0 = phi_t[i]
            phi_t2 = max(q0, f(m, x2))
            e_old = s_eo[i] + B(m, p, q0)
            e_new = s_ec[i] + B(m, x2, phi_t2)
            phi[i] = x2
            phi_t[i] = phi_t2
            diss[i] += e_old - e_new
            iters[i] = 2.0
        else:
            p2, q2, d, it, ok = relax_cell(Vq[i], phi[i], phi_t[i], h, m, s)
            phi[i] = p2
            phi_t[i] = q2
            diss[i] += d
            iters[i] = it if ok else -1.0


@njit(cache=True)
def _relax_block_eq(lo, hi, q, h, m, s, iters, s1, s2, s3, s4):
    """SDIRK2 source step (equilibrium phi_tilde) of cells lo..hi-1 in five
    passes, bit for bit :func:`relax_cell` per cell (scratch ``s1``..``s4``
    as above, length >= hi). A cell whose stages are not both done in one
    undamped Newton iteration (new phi NaN) is redone by relax_cell.
    Passes 2-4 run only over the block's active range (the bed ahead of the
    wave is at rest)."""
    Vq = q[V]
    phi = q[PHI]
    phi_t = q[PHI_TILDE]
    mu_c = s[S_MU_C]
    s_xg, s_st = s1[S1_XG], s1[S1_ST]
    s_a, s_g2 = s2[S2_A], s2[S2_G2]
    _pass_start(lo, hi, Vq, phi, phi_t, h, m, mu_c, s_xg, s_st)
    a0 = lo
    while a0 < hi and s_st[a0] == 0.0:
        a0 += 1
    a1 = hi
    while a1 > a0 and s_st[a1 - 1] == 0.0:
        a1 -= 1
    if a1 > a0:
        _pass_stage1(a0, a1, Vq, phi, phi_t, h, m, mu_c, s_xg, s_a, s_g2)
        _pass_stage2(a0, a1, Vq, phi_t, h, m, mu_c, s_g2, s_a, s3)
        _pass_cold(a0, a1, Vq, phi, m, s3, s4[S4_EO], s4[S4_EC])
    _pass_finish(lo, hi, q, h, m, s, iters, s1, s3, s4)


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


@njit(cache=True, inline="always")
def relax_all(q, h, m, s, iters):
    """Source step of length h (s) in every cell of the bulk state ``q``
    (rows of :mod:`~meso_ddt.transient.state`; ``iters.shape[0]`` cells):
    ``q[PHI]``, ``q[PHI_TILDE]``
    updated at fixed ``q[V]`` and ``e``, the Eq. 5 dissipation (J/kg) added
    to ``q[DE_STEP]``. ``iters`` (scratch, one per cell) gets the Newton
    iterations, negative where Newton failed. Returns (max iterations in a
    cell, total iterations, failures, first failed cell or -1).

    Each cell gets exactly :func:`relax_cell`'s result. With equilibrium
    phi_tilde the cells go in blocks of BLOCK through :func:`_relax_block_eq`,
    the blocks dealt out with ``prange``; otherwise relax_cell per cell.
    Inlined (Numba IR) into the chunk kernel, which is the parallel function
    (a cached caller of a cached parallel callee crashes in a later process:
    numba issues 8578, 10128); called alone it runs serially."""
    N = iters.shape[0]
    # a parallel region takes flat tuples only (numba issue 9098): the
    # model goes in as its parts and is put together again inside
    cl, cp, so, ep = m
    if s[S_EQUILIBRIUM] != 0.0:
        rl = row_length(N)
        s1 = np.empty((2, rl))
        s2 = np.empty((2, rl))
        s3 = np.empty(rl)
        s4 = np.empty((2, rl))
        nblk = (N + BLOCK - 1) // BLOCK
        # prange hands each thread one contiguous range of j; j -> b = j P mod nblk
        # (P coprime to nblk, near nblk/golden ratio) spreads every such range
        # over the bed, so the threads share the active region behind the wave
        P = _spread_step(nblk)
        for j in prange(nblk):
            b = (j * P) % nblk
            lo = b * BLOCK
            hi = min(lo + BLOCK, N)
            _relax_block_eq(lo, hi, q, h, (cl, cp, so, ep), s, iters, s1, s2, s3, s4)
    else:
        Vq = q[V]
        phi = q[PHI]
        phi_t = q[PHI_TILDE]
        diss = q[DE_STEP]
        for i in prange(N):
            p2, q2, d, it, ok = relax_cell(Vq[i], phi[i], phi_t[i], h, (cl, cp, so, ep), s)
            phi[i] = p2
            phi_t[i] = q2
            diss[i] += d
            iters[i] = it if ok else -1.0
    it_max = 0
    it_sum = 0
    fails = 0
    first = -1
    for i in range(N):
        if iters[i] < 0.0:
            fails += 1
            if first < 0:
                first = i
        else:
            it_sum += int(iters[i])
            if iters[i] > it_max:
                it_max = int(iters[i])
    return it_max, it_sum, fails, first


@njit(cache=True, inline="always")
def source_step(q, h, t, m, s, iters, acc):
    """One compaction source step of length h (s) at time t (s) (Eqs. 2-3,
    5) with its Newton accounts in ``acc`` (the first failure's cell and
    time kept)."""
    it, its, nf, first = relax_all(q, h, m, s, iters)
    acc[ACC_NEWTON_MAX] = max(acc[ACC_NEWTON_MAX], it)
    acc[ACC_NEWTON_SUM] += its
    if nf > 0 and acc[ACC_NEWTON_FAIL] == 0.0:
        acc[ACC_FAIL_CELL] = first
        acc[ACC_FAIL_TIME] = t
    acc[ACC_NEWTON_FAIL] += nf
