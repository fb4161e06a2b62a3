"""Melting in the hot-spot sphere: the enthalpy form of Eq. 13 and its
TR-BDF2 step (beyond the paper; docs/melting.md).

With melting on, the temperature row of a sphere holds the enthalpy per
unit heat capacity ``H = h/c_v = T + Lc f`` (K), ``Lc = L_melt/c_v``, ``f``
the melt fraction. The temperature is the piecewise-linear function::

    T(H) = H               H <= T_m            (solid, f = 0)
         = T_m             T_m < H < T_m + Lc  (melting, f = (H - T_m)/Lc)
         = H - Lc          H >= T_m + Lc       (molten, f = 1)

and Eq. 13-14 read (the conduction acts on ``T(H)``)::

    dH/dt   = k/(rho_s0 c_v r^2) d/dr(r^2 dT(H)/dr) + (q/c_v) w + S_hat/(rho_s0 c_v)
    dlam/dt = w,   w = z (1 + (melt_rate - 1) f) (1 - lam) exp(-T_a / T(H))

so the sphere's energy ``c_v <H> - q <lam>`` (J/kg, ``<.>`` the volume
average) changes only by the deposit, to round-off, melting and
refreezing alike. Each implicit stage is solved by a semismooth Newton
method: the Jacobian ``I - ch (A diag(T') + diag(R'))`` (``T'`` in {0, 1},
the solid side at a kink) is tridiagonal, one solve per iteration (the
factors of ``I - ch A`` beyond the melting and reacting cells);
an iterate that crosses a kink of ``T(H)`` stops on it, so that the next
linearization is the one of the piece it moves into. Arrays and floats
only; the TR-BDF2 tableau comes in as a tuple from :mod:`.stage`.
"""
from __future__ import annotations

import math
import types

from .._numba import njit
from .layout import (B_DEP1, B_DEPT, B_LN, B_TN, F_CF, F_IM, F_QF, G_L, G_U, SP_LC, SP_MAXIT, SP_MRATE,
                     SP_QC, SP_TA, SP_TM, SP_TOL, SP_Z, WK_CFH, WK_DI, WK_ERR, WK_JAC, WK_LS, WK_RES,
                     WK_RHS, WK_RL, WK_RT, WK_TS)
from .linalg import FAST


@njit(cache=True, inline="always")
def T_of_H(H, T_m, Lc):
    """Temperature (K) of enthalpy ``H = T + Lc f`` (K): piecewise linear,
    slopes 1, 0, 1 (module docstring)."""
    if H <= T_m:
        return H
    if H >= T_m + Lc:
        return H - Lc
    return T_m


@njit(cache=True, inline="always")
def melt_fraction(H, T_m, Lc):
    """Melt fraction f in [0, 1] of enthalpy ``H`` (K); with ``Lc = 0`` a
    step at ``T_m`` (molten above it)."""
    if H <= T_m:
        return 0.0
    if H >= T_m + Lc:
        return 1.0
    return (H - T_m) / Lc


@njit(cache=True, inline="always")
def _slope(H, T_m, Lc):
    """dT/dH (0 or 1), the solid (and molten) side at the kinks."""
    return 0.0 if T_m < H < T_m + Lc else 1.0


@njit(cache=True, inline="always")
def _piece(H, T_m, Lc):
    """0 solid (H <= T_m), 1 melting, 2 molten (H >= T_m + Lc): the linear
    pieces of T(H)."""
    return 0 if H <= T_m else (2 if H >= T_m + Lc else 1)


@njit(cache=True, inline="always")
def _rate_k(H, T, sp, T_lin):
    """(k, dk/dH) of ``k = z (1 + (m - 1) f) exp(-T_a/T)`` (1/s), zero at or
    below ``T_lin`` (the reaction is negligible there, :func:`.stage.linear_limit`)."""
    if not (T > T_lin):
        return 0.0, 0.0
    z, T_a, T_m, Lc, m = sp[SP_Z], sp[SP_TA], sp[SP_TM], sp[SP_LC], sp[SP_MRATE]
    f = melt_fraction(H, T_m, Lc)
    g = 1.0 + (m - 1.0) * f
    e = z * math.exp(-T_a / T)
    dk = e * g * T_a / (T * T) * _slope(H, T_m, Lc)
    if T_m < H < T_m + Lc:
        dk += e * (m - 1.0) / Lc
    return e * g, dk


@njit(cache=True, fastmath=FAST)
def clip_lam(rhs_T, rhs_L, qc, i):
    """A stage right-hand side may ask for lam > 1 (the BDF2 extrapolation,
    or a burning node): take the excess back out of T too, so that
    c_v T - q lam (the energy) is unchanged and lam <= 1."""
    if rhs_L[i] > 1.0:
        rhs_T[i] -= qc * (rhs_L[i] - 1.0)
        rhs_L[i] = 1.0


@njit(cache=True)
def full_rate_melt(H, lam, srate, grid, sp, outT, outL):
    """Full right-hand side of the enthalpy form, dH/dt = A T(H) + qc w +
    srate (K/s), and w (1/s) (module docstring)."""
    L = grid[G_L]
    U = grid[G_U]
    qc, T_m, Lc = sp[SP_QC], sp[SP_TM], sp[SP_LC]
    n = H.shape[0]
    for i in range(n):
        outL[i] = T_of_H(H[i], T_m, Lc)          # T, for the moment
    for i in range(n):
        acc = 0.0
        if i > 0:
            acc += L[i] * (outL[i - 1] - outL[i])
        if i < n - 1:
            acc += U[i] * (outL[i + 1] - outL[i])
        outT[i] = acc
    for i in range(n):
        k = _rate_k(H[i], outL[i], sp, -1.0)[0] if sp[SP_Z] != 0.0 else 0.0
        w = k * (1.0 - lam[i])
        outT[i] += qc * w + srate[i]
        outL[i] = w


@njit(cache=True, fastmath=FAST)
def _newton_solve(res, dx, ch, grid, F, Tp, dR, top, cp):
    """Solve ``J dx = res`` for the stage Jacobian
    ``J = I - ch (A diag(Tp) + diag(dR))``: rows above ``top`` are those of
    ``I - ch A`` (``Tp = 1`` there and on row ``top``'s neighbour, no
    reaction), eliminated with the shared factors ``F``
    (:func:`~meso_ddt.sphere.linalg.factor_conduction`); rows ``0..top``
    afresh (``cp`` scratch)."""
    L = grid[G_L]
    U = grid[G_U]
    cf = F[F_CF]
    im = F[F_IM]
    qf = F[F_QF]
    n = res.shape[0]
    y_next = 0.0
    for i in range(n - 1, top, -1):
        y_next = res[i] * im[i] + qf[i] * y_next
        dx[i] = y_next
    c_next = cf[top + 1] if top + 1 < n else 0.0
    for i in range(top, -1, -1):
        up = ch * U[i] * Tp[i + 1] if i < n - 1 else 0.0          # -(upper entry)
        lo = ch * L[i] * Tp[i - 1] if i > 0 else 0.0              # -(lower entry)
        inv = 1.0 / (1.0 + ch * (L[i] + U[i]) * Tp[i] - ch * dR[i] + up * c_next)
        y_next = (res[i] + up * y_next) * inv
        dx[i] = y_next
        c_next = -lo * inv
        cp[i] = c_next
    for i in range(1, n):
        dx[i] -= (cp[i] if i <= top else cf[i]) * dx[i - 1]


@njit(cache=True, fastmath=FAST)
def melt_stage_solve(X, lam, ch, grid, F, sp, T_lin, wk):
    """Solve one implicit stage ``X - ch (A T(X) + qc w(X)) = rhs`` in place
    by semismooth Newton; ``rhs`` in ``wk[WK_RT]`` (H) and ``wk[WK_RL]``
    (lam). ``lam`` is eliminated exactly per cell,
    ``lam = (rhs_L + ch k)/(1 + ch k)``. On entry ``X`` holds the guess.
    ``F``: the factors of ``I - ch A``, which serve the rows beyond the
    outermost melting or reacting cell (:func:`_newton_solve`).
    Converged when the correction is within ``tol (1 + max |X|)`` and no
    iterate was stopped at a kink, or at once when the stage is linear where
    it was linearized (no reaction, every cell on the piece of ``T(H)`` it
    started the iteration on: the Newton step was then exact). Returns the
    iterations, or -1 (no convergence within ``maxit``, or a temperature
    <= 0 or NaN)."""
    L = grid[G_L]
    U = grid[G_U]
    qc, T_m, Lc = sp[SP_QC], sp[SP_TM], sp[SP_LC]
    maxit = int(sp[SP_MAXIT])
    tol = sp[SP_TOL]
    rT = wk[WK_RT]
    rL = wk[WK_RL]
    T = wk[WK_JAC]
    Tp = wk[WK_RHS]
    dR = wk[WK_DI]
    res = wk[WK_RES]
    dx = wk[WK_ERR]
    cp = wk[WK_CFH]
    n = X.shape[0]
    for it in range(1, maxit + 1):
        top = -1
        for i in range(n):
            T[i] = T_of_H(X[i], T_m, Lc)
            Tp[i] = _slope(X[i], T_m, Lc)
            if Tp[i] == 0.0 or T[i] > T_lin:
                top = i
        top = min(top + 1, n - 1) if top >= 0 else -1
        react = False
        for i in range(n):
            acc = 0.0
            if i > 0:
                acc += L[i] * (T[i - 1] - T[i])
            if i < n - 1:
                acc += U[i] * (T[i + 1] - T[i])
            dR[i] = 0.0
            k, dk = _rate_k(X[i], T[i], sp, T_lin)
            if k != 0.0 or dk != 0.0:
                react = True
                den = 1.0 / (1.0 + ch * k)
                acc += qc * k * (1.0 - rL[i]) * den
                dR[i] = qc * (1.0 - rL[i]) * dk * den * den
            res[i] = rT[i] + ch * acc - X[i]
        _newton_solve(res, dx, ch, grid, F, Tp, dR, top, cp)
        d_max = 0.0
        x_hi = 0.0
        stopped = False
        same = True
        for i in range(n):
            x_old = X[i]
            x_new = x_old + dx[i]
            # stop on a kink of T(H) that the iterate crosses
            for kink in (T_m, T_m + Lc):
                if (x_old < kink < x_new) or (x_new < kink < x_old):
                    x_new = kink
                    stopped = True
            X[i] = x_new
            same = same and _piece(x_new, T_m, Lc) == _piece(x_old, T_m, Lc)
            d_max = max(d_max, abs(x_new - x_old))
            x_hi = max(x_hi, abs(x_new))
        if not (d_max <= 1e30 * tol * (1.0 + x_hi)):
            return -1
        if not stopped and (d_max <= tol * (1.0 + x_hi) or (same and not react)):
            for i in range(n):
                Ti = T_of_H(X[i], T_m, Lc)
                if not (Ti > 0.0):
                    return -1
                kk = ch * _rate_k(X[i], Ti, sp, T_lin)[0]
                lam[i] = (rL[i] + kk) / (1.0 + kk)
            return it
    return -1


@njit(cache=True, fastmath=FAST)
def melt_step(H, lam, h, bufs, grid, F, sp, wk, tab, T_lin):
    """One TR-BDF2 step of the enthalpy form (as
    :func:`~meso_ddt.sphere.stage.trbdf2_step_f`: deposits ``bufs[B_DEP1]``,
    ``bufs[B_DEPT]`` (K), result in ``bufs[B_TN]``, ``bufs[B_LN]``, stage
    values in ``wk[WK_TS]``, ``wk[WK_LS]``). ``tab`` = (C_STAGE, GAMMA,
    W_STAR, W_N), the tableau of :mod:`.stage`; ``F`` the factors of
    ``I - C_STAGE h A``; ``T_lin`` (K): the reaction is negligible at or
    below it. Returns the Newton iterations, or -1."""
    c_stage, gam, w_star, w_n = tab
    L = grid[G_L]
    U = grid[G_U]
    qc, T_m, Lc = sp[SP_QC], sp[SP_TM], sp[SP_LC]
    n = H.shape[0]
    dep1 = bufs[B_DEP1]
    dep_tot = bufs[B_DEPT]
    H_out = bufs[B_TN]
    lam_out = bufs[B_LN]
    Hs = wk[WK_TS]
    Ls = wk[WK_LS]
    rT = wk[WK_RT]
    rL = wk[WK_RL]
    T = wk[WK_RES]
    ch = c_stage * h
    # stage 1: trapezoid, explicit half
    for i in range(n):
        T[i] = T_of_H(H[i], T_m, Lc)
    for i in range(n):
        acc = 0.0
        if i > 0:
            acc += L[i] * (T[i - 1] - T[i])
        if i < n - 1:
            acc += U[i] * (T[i + 1] - T[i])
        rT[i] = H[i] + ch * acc + dep1[i]
        rL[i] = lam[i]
        Hs[i] = H[i] + dep1[i]
    for i in range(n):
        k = _rate_k(H[i], T[i], sp, T_lin)[0]
        if k != 0.0:
            w = k * (1.0 - lam[i])
            rT[i] += ch * qc * w
            rL[i] += ch * w
            clip_lam(rT, rL, qc, i)
    it1 = melt_stage_solve(Hs, Ls, ch, grid, F, sp, T_lin, wk)
    if it1 < 0:
        return -1
    # stage 2: BDF2 through t, t + GAMMA h, t + h
    for i in range(n):
        rT[i] = w_star * Hs[i] - w_n * H[i] + (dep_tot[i] - w_star * dep1[i])
        rL[i] = w_star * Ls[i] - w_n * lam[i]
        H_out[i] = Hs[i] + (Hs[i] - H[i]) * (1.0 - gam) / gam
        clip_lam(rT, rL, qc, i)
    it2 = melt_stage_solve(H_out, lam_out, ch, grid, F, sp, T_lin, wk)
    if it2 < 0:
        return -1
    return it1 + it2


@njit(cache=True)
def cap_deposits(H, bufs, w, sp):
    """``melt = cap``: molten material carries no plastic work, so each
    cell's deposits of the step (``bufs[B_DEP1]``, ``bufs[B_DEPT]``, K) are
    scaled by its solid fraction ``1 - f`` at the start of the step (the
    factor is explicit, first order in time). Returns the volume-averaged
    deposit withheld (K)."""
    T_m, Lc = sp[SP_TM], sp[SP_LC]
    dep1 = bufs[B_DEP1]
    dept = bufs[B_DEPT]
    held = 0.0
    for i in range(H.shape[0]):
        c = 1.0 - melt_fraction(H[i], T_m, Lc)
        held += w[i] * (1.0 - c) * dept[i]
        dep1[i] *= c
        dept[i] *= c
    return held


@njit(cache=True)
def solid_deposit(H, d, w, sp):
    """``melt = cap`` in the transient spheres (docs/melting.md): add the
    deposit ``d`` (K, volume-weighted: ``sum_i w_i a_i = d``) to the solid
    material, per node ``a_i = d (1 - f_i) / sum_j w_j (1 - f_j)`` with
    ``f`` the melt fraction before the deposit (uniform per unit mass of
    solid), uniformly (``a_i = d / sum_j w_j``) where no solid is left. The
    sphere's energy ``c_v sum w H - q sum w lam`` gains exactly ``c_v d``
    (J/kg): the energy the bulk dissipated stays in the sphere."""
    T_m, Lc = sp[SP_TM], sp[SP_LC]
    n = H.shape[0]
    s = 0.0
    for i in range(n):
        s += w[i] * (1.0 - melt_fraction(H[i], T_m, Lc))
    if s > 0.0:
        g = d / s
        for i in range(n):
            H[i] += g * (1.0 - melt_fraction(H[i], T_m, Lc))
    else:
        ws = 0.0
        for i in range(n):
            ws += w[i]
        for i in range(n):
            H[i] += d / ws


@njit(cache=True)
def melt_state(H, a, b, T_m, Lc):
    """(volume-averaged melt fraction, normalized molten radius r_m/r_o) of
    one sphere: ``r_m`` is the outer edge of the melt, placed inside the
    outermost cell with ``f > 0`` by volume, ``r_m^3 = r_o^3 (a_j + f_j
    (b_j - a_j))`` (a_j, b_j the cell's normalized inner/outer r^3)."""
    avg = 0.0
    edge = 0.0
    for i in range(H.shape[0]):
        f = melt_fraction(H[i], T_m, Lc)
        avg += (b[i] - a[i]) * f
        if f > 0.0:
            edge = a[i] + f * (b[i] - a[i])
    return avg, edge ** (1.0 / 3.0)


def melt_twin(kernel, name, **names):
    """A second kernel compiled from the source of ``kernel`` (a driver)
    with the module global ``MELT_ON = True`` and the globals ``names``
    replaced (the melting kernels in place of the others). The drivers keep
    the melting code under ``if MELT_ON:``, a compile-time constant (False
    in their own module), so the kernels without melting compile exactly as
    they would without it; ``name`` is the twin's qualified name (its cache
    entry)."""
    f = kernel.__dict__["_py_function"]
    glb = dict(f.__globals__)
    glb.update(MELT_ON=True, **names)
    g = types.FunctionType(f.__code__, glb, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__ = name
    g.__module__ = f.__module__
    g.__doc__ = f.__doc__
    opts = {k: v for k, v in kernel.targetoptions.items() if k in ("fastmath", "parallel")}
    return njit(cache=True, **opts)(g)
