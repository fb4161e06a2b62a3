"""The TR-BDF2 step of one hot-spot sphere (paper Eqs. 13-14; docs/model.md).

Equations (Eq. 13 with the missing ``rho_s`` restored, Eq. 14)::

    rho_s0 c_v dT_hat/dt = k/r^2 d/dr(r^2 dT_hat/dr) + rho_s0 q w + S_hat
    dlam_hat/dt          = w,      w = z (1 - lam_hat) exp(-T_a / T_hat)

with zero flux at r = 0 and r = r_o, on the grid of :mod:`.grid`.
TR-BDF2 (gamma = 2 - sqrt 2), L-stable and stiffly accurate: both stages
solve ``U - c h F(U) = rhs`` with the same ``c = 1 - 1/sqrt 2``.
``lam_hat`` is eliminated exactly per cell, so each Newton iteration is one
tridiagonal solve (:mod:`.linalg`). The deposits (K) of the step come from
:mod:`.deposit` in ``bufs``; the error estimate is in :mod:`.errest`;
with melting on, :func:`melt_or_fast` takes the enthalpy form of
:mod:`.melt` where the sphere reaches ``T_m``. Arrays and floats only;
named rows in :mod:`.layout`.
"""
from __future__ import annotations

import math

import numpy as np

from .._numba import njit
from ..tableau import TR_BDF2
from .layout import (B_DEP1, B_DEPT, B_LN, B_TN, F_CF, G_L, G_U, SP_MAXIT, SP_MELT, SP_MRATE, SP_QC, SP_TA,
                     SP_TM, SP_TOL, SP_Z, WK_CF, WK_CFH, WK_JAC, WK_LS, WK_QF, WK_RES, WK_RL, WK_RT, WK_TS)
from .linalg import FAST, factor_conduction, hot_sweep, solve_partial, value_range
from .melt import clip_lam as _clip_lam
from .melt import melt_step

# the coefficients (meso_ddt.tableau.TR_BDF2)
GAMMA = TR_BDF2.gamma          # stage fraction
C_STAGE = TR_BDF2.d            # diagonal coefficient of both stages, GAMMA/2
W_STAR = TR_BDF2.w_star        # BDF2 weight of the stage value
W_N = TR_BDF2.w_n              # BDF2 weight of U_n (subtracted)
# embedded error estimate (Hosea & Shampine 1996): h (E1 f_n + E2 f_g + E3 f_n+1)
E1, E2, E3 = TR_BDF2.e
# reaction heating (K per stage) below which a node is treated as inert:
# 30x below the Newton tolerance at 300 K (1e-10 (1 + T)), so that over a
# run of ~1e4 stages the neglected heating stays below 1e-5 K
EPS_REACT = 1e-9
# Newton corrections below TAIL * tolerance are not carried outwards
TAIL = 1e-3


@njit(cache=True, fastmath=FAST)
def linear_limit(ch, qc, z, T_a):
    """Temperature (K) at or below which the reaction is negligible in a
    stage of coefficient ``ch`` (s): there ``ch qc k <= EPS_REACT`` (K), with
    ``k = z exp(-T_a/T)``, below the Newton tolerance (~3e-8 K at 300 K), so such
    nodes are treated as inert (no ``exp``, no Jacobian term; their
    ``lam_hat`` moves by less than ``EPS_REACT / qc``). ``inf`` when no
    temperature makes the reaction count (``z = 0``, or ``ch qc z`` itself
    negligible)."""
    x = z * ch * qc / EPS_REACT
    if not (x > 1.0):
        return math.inf
    return T_a / math.log(x)


@njit(cache=True)
def ignited(T_max, lam_avg, T_cut, z):
    """(docs/model.md) A reactive sphere has ignited once its volume-averaged
    ``lam`` reaches 0.5 or ``T_hat`` passes ``T_cut`` (K)."""
    return z != 0.0 and (T_max > T_cut or lam_avg >= 0.5)


@njit(cache=True, fastmath=FAST)
def _residual(T, rhs_T, rhs_L, ch, grid, sp, T_lin, jac, res, top):
    """Newton residual ``-(T - ch (A T + qc k (1 - rhs_L)/(1 + ch k)) - rhs_T)``
    and reaction Jacobian ``jac`` of rows ``0..top``; returns the highest
    row above ``T_lin`` (-1 if none)."""
    L = grid[G_L]
    U = grid[G_U]
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    n = T.shape[0]
    ih = -1
    for i in range(top + 1):
        acc = 0.0
        if i > 0:
            acc += L[i] * (T[i - 1] - T[i])
        if i < n - 1:
            acc += U[i] * (T[i + 1] - T[i])
        jac[i] = 0.0
        if T[i] > T_lin:
            u = 1.0 / T[i]
            kk = z * math.exp(-T_a * u)
            den = 1.0 / (1.0 + ch * kk)
            gk = qc * kk * (1.0 - rhs_L[i]) * den
            acc += gk
            # d/dT of qc k (1-rhs_L)/(1+ch k), k' = k T_a/T^2
            jac[i] = gk * T_a * u * u * den
            ih = i
        res[i] = -(T[i] - ch * acc - rhs_T[i])
    return ih


@njit(cache=True, fastmath=FAST)
def _hottest(T, T_lin, top):
    """Highest node in ``0..top`` above ``T_lin`` (-1 if none)."""
    i = top
    while i >= 0 and not (T[i] > T_lin):
        i -= 1
    return i


@njit(cache=True, fastmath=FAST)
def _finish(T, lam, rhs_L, ch, z, T_a, T_lin, iters):
    """``lam`` from the converged ``T`` (exact elimination); returns
    ``iters``, or -1 if some ``T <= 0`` (or NaN)."""
    n = T.shape[0]
    ok = True
    for i in range(n):
        lam[i] = rhs_L[i]
        ok = ok and T[i] > 0.0
    if not ok:
        return -1
    for i in range(_hottest(T, T_lin, n - 1) + 1):
        if T[i] > T_lin:
            kk = ch * z * math.exp(-T_a / T[i])
            lam[i] = (rhs_L[i] + kk) / (1.0 + kk)
    return iters


@njit(cache=True, fastmath=FAST)
def stage_solve(T, lam, ch, grid, F, sp, T_lin, wk):
    """Solve one implicit stage ``X - ch F(X) = rhs`` in place by Newton;
    ``rhs`` is ``wk[WK_RT]`` (T) and ``wk[WK_RL]`` (lam).

    On entry ``T`` holds the guess; on exit ``T``, ``lam`` hold the
    solution. ``lam`` is eliminated exactly per cell:
    ``lam = (rhs_L + ch k) / (1 + ch k)``, ``k = z exp(-T_a/T)``, which stays
    in [0, 1] for ``rhs_L`` in [0, 1] (the caller clips, :func:`_clip_lam`).
    Nodes at or below ``T_lin`` (:func:`linear_limit`) are inert, so their
    rows are linear: the first Newton step satisfies them exactly, and a
    sphere with no hot node is done after it. Later steps only have
    residuals in the hot rows ``0..ih``; their correction decays outwards by
    ``|cf| < 1`` per node and is carried until it is below ``TAIL`` of the
    tolerance. ``F``: the factors of ``I - ch A``
    (:func:`~meso_ddt.sphere.linalg.factor_conduction`). Convergence: the
    correction within ``tol (1 + max |T|)``. Past the fold of a thermal
    runaway (``ch jac >= 1``) a stage may have only the burnt root; if
    Newton stops contracting it restarts once with such nodes at
    ``rhs_T + qc (1 - rhs_L)``. Returns the number of Newton iterations, or
    -1 if Newton did not converge (or went non-finite) within ``maxit``
    iterations.
    """
    n = T.shape[0]
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    maxit = int(sp[SP_MAXIT])
    tol = sp[SP_TOL]
    cf = F[F_CF]
    rhs_T = wk[WK_RT]
    rhs_L = wk[WK_RL]
    jac = wk[WK_JAC]
    cfh = wk[WK_CFH]
    res = wk[WK_RES]
    # first Newton step in direct form, (M - ch J) T1 = rhs_T + ch (R - J T)
    # (R, J: reaction term and its derivative, on the hot rows only)
    ih = _hottest(T, T_lin, n - 1)
    for i in range(n):
        res[i] = rhs_T[i]
    for i in range(ih + 1):
        jac[i] = 0.0
        if T[i] > T_lin:
            u = 1.0 / T[i]
            kk = z * math.exp(-T_a * u)
            den = 1.0 / (1.0 + ch * kk)
            gk = qc * kk * (1.0 - rhs_L[i]) * den
            jac[i] = gk * T_a * u * u * den
            res[i] += ch * (gk - jac[i] * T[i])
    solve_partial(res, res, ch, grid, F, jac, ih, cfh)
    d_max = 0.0
    t_hi = 0.0
    # np.int64(...): an int constant passed to a kernel would compile a
    # second specialization for its literal type
    fresh = np.int64(-1)  # highest row hot now but left out of the linearization
    for i in range(n):
        d = res[i] - T[i]
        d_max = max(d_max, abs(d))
        T[i] = res[i]
        res[i] = d
        t_hi = max(t_hi, abs(T[i]))
        if T[i] > T_lin and (i > ih or jac[i] == 0.0):
            fresh = i
    big = d_max / (tol * (1.0 + t_hi))
    if not (big <= 1e30):
        return -1
    if ih < 0 and fresh < 0:                     # linear: the step was exact
        return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, np.int64(1))
    cut = TAIL * tol * (1.0 + t_hi)
    fresh = _fresh_top(T, rhs_L, jac, ih, fresh, ch, sp, T_lin, cut)
    top = max(_nonlinear_top(T, res, jac, ih, ch, T_a, cut), fresh)
    if big <= 1.0 or top < 0:
        return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, np.int64(1))
    big_prev = big
    full = False
    retried = False
    for it in range(1, maxit):
        if full:
            top = n - 1
        ih = _residual(T, rhs_T, rhs_L, ch, grid, sp, T_lin, jac, res, top)
        if full:
            solve_partial(res, res, ch, grid, F, jac, ih, cfh)
            end = n - 1
        else:
            # rows above `top` are linear, or nearly so, and were satisfied
            # by the last step
            hot_sweep(res, res, ch, grid, cf, jac, top, 0.0, cfh)
            end = top
            while end < n - 1 and abs(res[end]) > cut:
                end += 1
                res[end] = -cf[end] * res[end - 1]
        d_max = 0.0
        fresh = np.int64(-1)
        for i in range(end + 1):
            T[i] += res[i]
            d_max = max(d_max, abs(res[i]))
            t_hi = max(t_hi, abs(T[i]))
            if T[i] > T_lin and (i > top or jac[i] == 0.0):
                fresh = i
        big = d_max / (tol * (1.0 + t_hi))       # correction / tolerance
        if not (big <= 1e30):                      # NaN or divergence
            return -1
        cut = TAIL * tol * (1.0 + t_hi)
        fresh = _fresh_top(T, rhs_L, jac, top, fresh, ch, sp, T_lin, cut)
        top = max(_nonlinear_top(T, res, jac, min(ih, end), ch, T_a, cut), fresh)
        if big <= 1.0 or top < 0:
            return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, it + 1)
        full = False
        if not retried and it >= 2 and big >= big_prev:
            # no contraction: past the fold of a thermal runaway the stage has
            # only the burnt root (T + q/c_v (1 - lam)); restart there
            retried = True
            for i in range(ih + 1):
                if ch * jac[i] >= 1.0:
                    T[i] = rhs_T[i] + qc * (1.0 - rhs_L[i])
                    full = True
        big_prev = big
    return -1


@njit(cache=True, fastmath=FAST)
def _fresh_top(T, rhs_L, jac, top, fresh, ch, sp, T_lin, cut):
    """Highest row in ``0..fresh`` that is above ``T_lin`` but was left out
    of the last linearization (above row ``top``, or cold there) and whose
    reaction term, now its whole residual, exceeds ``cut`` (K); -1 if none."""
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    out = -1
    for i in range(fresh + 1):
        if T[i] > T_lin and (i > top or jac[i] == 0.0):
            if ch * qc * z * (1.0 - rhs_L[i]) * math.exp(-T_a / T[i]) > cut:
                out = i
    return out


@njit(cache=True, fastmath=FAST)
def _nonlinear_top(T, dx, jac, ih, ch, T_a, cut):
    """Highest row in ``0..ih`` whose residual after the Newton correction
    ``dx`` may exceed ``cut`` (K): the step solved the linearized rows
    exactly, so what is left is the reaction's Taylor remainder,
    ``~ ch jac (T_a/T^2) dx^2 / 2`` (taken twice, and trusted only while
    ``T_a |dx| / T^2 <= 0.1``). -1 if none: the stage has converged to
    within ~cut."""
    top = -1
    for i in range(ih + 1):
        if jac[i] > 0.0:
            a = T_a * abs(dx[i]) / (T[i] * T[i])
            if a > 0.1 or ch * jac[i] * a * abs(dx[i]) > cut:
                top = i
    return top


@njit(cache=True, fastmath=FAST)
def trbdf2_step(T, lam, h, bufs, grid, sp, wk):
    """One TR-BDF2 step of one sphere with its own factors of
    ``I - C_STAGE h A`` (into ``wk[WK_CF:WK_QF+1]``), then
    :func:`trbdf2_step_f`."""
    F = wk[WK_CF:WK_QF + 1]
    factor_conduction(C_STAGE * h, grid, F)
    return trbdf2_step_f(T, lam, h, bufs, grid, F, sp, wk)


@njit(cache=True, fastmath=FAST)
def _trapezoid_rhs(T, ch, grid, dep1, rT):
    """Explicit half of the trapezoidal stage, conduction only:
    ``rT = T + ch A T + dep1`` (the end nodes apart, so the loop
    vectorizes)."""
    L = grid[G_L]
    U = grid[G_U]
    n = T.shape[0]
    rT[0] = T[0] + ch * U[0] * (T[1] - T[0]) + dep1[0]
    for i in range(1, n - 1):
        rT[i] = T[i] + ch * (L[i] * (T[i - 1] - T[i]) + U[i] * (T[i + 1] - T[i])) + dep1[i]
    rT[n - 1] = T[n - 1] + ch * L[n - 1] * (T[n - 2] - T[n - 1]) + dep1[n - 1]


@njit(cache=True, fastmath=FAST)
def _linear_step(T, lam, ch, bufs, grid, F, T_lin, wk):
    """TR-BDF2 step of a sphere with no node above ``T_lin``: both stages
    are linear (conduction and deposit; :func:`linear_limit`), one solve
    each with the shared factors, ``lam`` unchanged. Returns False (the
    caller takes the Newton path) if a stage value rises above ``T_lin``."""
    n = T.shape[0]
    dep1 = bufs[B_DEP1]
    dep_tot = bufs[B_DEPT]
    T_out = bufs[B_TN]
    lam_out = bufs[B_LN]
    Ts = wk[WK_TS]
    Ls = wk[WK_LS]
    rT = wk[WK_RT]
    scratch = wk[WK_JAC]
    _trapezoid_rhs(T, ch, grid, dep1, rT)
    t_lo, t_hi = solve_partial(rT, Ts, ch, grid, F, scratch, np.int64(-1), scratch)
    if not (t_hi <= T_lin and t_lo > 0.0):
        return False
    for i in range(n):
        rT[i] = W_STAR * Ts[i] - W_N * T[i] + (dep_tot[i] - W_STAR * dep1[i])
    t_lo, t_hi = solve_partial(rT, T_out, ch, grid, F, scratch, np.int64(-1), scratch)
    if not (t_hi <= T_lin and t_lo > 0.0):
        return False
    for i in range(n):
        Ls[i] = lam[i]
        lam_out[i] = lam[i]
    return True


@njit(cache=True, fastmath=FAST)
def trbdf2_step_f(T, lam, h, bufs, grid, F, sp, wk):
    """One TR-BDF2 step of one sphere with the factors ``F`` of
    ``I - C_STAGE h A`` (:func:`~meso_ddt.sphere.linalg.factor_conduction`;
    many spheres stepping with the same ``h`` share them).

    ``bufs[B_DEP1]``: temperature increments (K) deposited over the first
    stage ``[t, t + GAMMA h]``; ``bufs[B_DEPT]``: over the whole step. The
    result goes to ``bufs[B_TN]``, ``bufs[B_LN]``; stage values are left in
    ``wk[WK_TS]``, ``wk[WK_LS]``. A sphere with no node above the reaction's
    linear limit takes :func:`_linear_step`. Returns the total Newton
    iterations (2 for a linear step), or -1 on failure. Without melting;
    with melting on, :func:`melt_or_fast`.
    """
    n = T.shape[0]
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    dep1 = bufs[B_DEP1]
    dep_tot = bufs[B_DEPT]
    T_out = bufs[B_TN]
    lam_out = bufs[B_LN]
    Ts = wk[WK_TS]
    Ls = wk[WK_LS]
    rT = wk[WK_RT]
    rL = wk[WK_RL]
    ch = C_STAGE * h
    T_lin = linear_limit(ch, qc, z, T_a)
    ih = _hottest(T, T_lin, n - 1)
    if ih < 0 and _linear_step(T, lam, ch, bufs, grid, F, T_lin, wk):
        return 2
    # stage 1: trapezoid (explicit half; the reaction only where it counts)
    _trapezoid_rhs(T, ch, grid, dep1, rT)
    for i in range(n):
        rL[i] = lam[i]
        Ts[i] = T[i] + dep1[i]
    for i in range(ih + 1):
        if T[i] > T_lin:
            w = z * (1.0 - lam[i]) * math.exp(-T_a / T[i])
            rT[i] += ch * qc * w
            rL[i] += ch * w
            _clip_lam(rT, rL, qc, i)
    it1 = stage_solve(Ts, Ls, ch, grid, F, sp, T_lin, wk)
    if it1 < 0:
        return -1
    # stage 2: BDF2 through t, t + GAMMA h, t + h
    for i in range(n):
        rT[i] = W_STAR * Ts[i] - W_N * T[i] + (dep_tot[i] - W_STAR * dep1[i])
        rL[i] = W_STAR * Ls[i] - W_N * lam[i]
        T_out[i] = Ts[i] + (Ts[i] - T[i]) * (1.0 - GAMMA) / GAMMA
        _clip_lam(rT, rL, qc, i)
    it2 = stage_solve(T_out, lam_out, ch, grid, F, sp, T_lin, wk)
    if it2 < 0:
        return -1
    return it1 + it2


@njit(cache=True, fastmath=FAST)
def melt_or_fast(T, lam, h, bufs, grid, F, sp, wk):
    """The step with melting on (``sp[SP_MELT]``; ``T`` holds the enthalpy
    ``H``, K, :mod:`~meso_ddt.sphere.melt`): :func:`trbdf2_step_f` while
    every value (start, stage, end) stays below ``T_m``, where ``T(H) = H``
    and that step is exact for the enthalpy form too; else (redone by)
    :func:`~meso_ddt.sphere.melt.melt_step`, whose reaction is negligible
    below the linear limit of ``z max(1, melt_rate)``. The melting twins of
    the drivers (:func:`~meso_ddt.sphere.melt.melt_twin`) call it in place
    of :func:`trbdf2_step_f`."""
    T_m = sp[SP_TM]
    if value_range(T)[1] < T_m:
        it = trbdf2_step_f(T, lam, h, bufs, grid, F, sp, wk)
        if it < 0 or (value_range(bufs[B_TN])[1] < T_m and value_range(wk[WK_TS])[1] < T_m):
            return it
    ch = C_STAGE * h
    T_lin = linear_limit(ch, sp[SP_QC], sp[SP_Z] * max(1.0, sp[SP_MRATE]), sp[SP_TA])
    return melt_step(T, lam, h, bufs, grid, F, sp, wk, (C_STAGE, GAMMA, W_STAR, W_N), T_lin)


@njit(cache=True, fastmath=FAST)
def within_bounds(lo_old, hi_old, T_new, d_lo, d_hi, z):
    """Maximum principle of one step: heating and reaction never cool, so no
    node may fall below the old minimum ``lo_old`` (less the most negative
    deposit ``d_lo``); without reaction none may rise above the old maximum
    ``hi_old`` plus the largest deposit ``d_hi``. TR-BDF2 can break this
    for stiff modes with h |lambda| > ~2.3 (its stability function turns
    negative there); such a step is redone in sub-steps."""
    t_lo, t_hi = value_range(T_new)
    lo = lo_old + min(d_lo, 0.0)     # interpolated sub-step deposits may be < 0
    if not (t_lo >= lo - 1e-9 * abs(lo)):     # also refuses NaN
        return False
    if z == 0.0:
        hi = hi_old + max(d_hi, 0.0)
        if t_hi > hi + 1e-9 * abs(hi):
            return False
    return True
