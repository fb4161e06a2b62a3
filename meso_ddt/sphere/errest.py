"""Embedded error estimate of the sphere's TR-BDF2 step and the full
right-hand side it needs (paper Eqs. 13-14; docs/model.md), for the steady
path's step-size control.
"""
from __future__ import annotations

import math

from .._numba import njit
from .layout import (B_LN, B_TN, G_L, G_U, SP_ATOL, SP_MELT, SP_QC, SP_RTOL, SP_TA, SP_Z, WK_CFH, WK_DI,
                     WK_ERR, WK_FGT, WK_JAC, WK_LO, WK_LS, WK_RES, WK_RHS, WK_RL, WK_RT, WK_TS)
from .linalg import thomas
from .melt import full_rate_melt
from .stage import C_STAGE, E1, E2, E3


@njit(cache=True)
def full_rate(T, lam, srate, grid, sp, outT, outL):
    """Full right-hand side f = A T + qc w + srate (K/s), and w (the lam
    rate, 1/s), w = z (1 - lam) exp(-T_a/T) (Eq. 14); with melting on, of
    the enthalpy form (:func:`~meso_ddt.sphere.melt.full_rate_melt`)."""
    if sp[SP_MELT] != 0.0:
        full_rate_melt(T, lam, srate, grid, sp, outT, outL)
        return
    L = grid[G_L]
    U = grid[G_U]
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    n = T.shape[0]
    for i in range(n):
        acc = 0.0
        if i > 0:
            acc += L[i] * (T[i - 1] - T[i])
        if i < n - 1:
            acc += U[i] * (T[i + 1] - T[i])
        outT[i] = acc
    for i in range(n):
        w = 0.0 if z == 0.0 else z * (1.0 - lam[i]) * math.exp(-T_a / T[i])
        outT[i] += qc * w + srate[i]
        outL[i] = w


@njit(cache=True)
def error_norm(T, lam, h, sr, grid, sp, wk, bufs, est):
    """Scaled max-norm of the embedded TR-BDF2 error estimate of the step
    from (T, lam) to ``bufs[B_TN]``, ``bufs[B_LN]``.

    ``sr[0:3]``: point deposition rates (K/s) at t, t + GAMMA h, t + h.
    The temperature estimate is filtered by ``(I - C_STAGE h A)^-1``
    (Shampine) so that stiff conduction does not inflate it; ``lam`` errors
    are weighted by ``qc = q/c_v``; tolerances ``sp[SP_RTOL]``,
    ``sp[SP_ATOL]`` (K). ``est`` receives f(t+h) of T (K/s) for Hermite
    interpolation; ``wk[WK_JAC]`` f(t). Non-finite values give ``inf``.
    """
    L = grid[G_L]
    U = grid[G_U]
    qc = sp[SP_QC]
    rtol, atol = sp[SP_RTOL], sp[SP_ATOL]
    T1 = bufs[B_TN]
    lam1 = bufs[B_LN]
    n = T.shape[0]
    f0T = wk[WK_JAC]
    f0L = wk[WK_CFH]
    fgT = wk[WK_FGT]
    fgL = wk[WK_RES]
    Ts = wk[WK_TS]
    Ls = wk[WK_LS]
    f1L = wk[WK_RL]
    full_rate(T, lam, sr[0], grid, sp, f0T, f0L)
    full_rate(Ts, Ls, sr[1], grid, sp, fgT, fgL)
    full_rate(T1, lam1, sr[2], grid, sp, est, f1L)
    lo = wk[WK_LO]
    di = wk[WK_DI]
    up = wk[WK_RT]
    rhs = wk[WK_RHS]
    e = wk[WK_ERR]
    ch = C_STAGE * h
    errL = 0.0
    for i in range(n):
        rhs[i] = h * (E1 * f0T[i] + E2 * fgT[i] + E3 * est[i])
        lo[i] = -ch * L[i]
        up[i] = -ch * U[i]
        di[i] = 1.0 + ch * (L[i] + U[i])
        el = h * (E1 * f0L[i] + E2 * fgL[i] + E3 * f1L[i]) * qc
        d = abs(el) / (atol + rtol * qc * max(lam[i], lam1[i]))
        if not (d <= errL):
            errL = d
    thomas(lo, di, up, rhs, e, f0L)
    err = errL
    for i in range(n):
        d = abs(e[i]) / (atol + rtol * max(abs(T[i]), abs(T1[i])))
        if not (d <= err):
            err = d
    if not (err < 1e300):
        return math.inf
    return err
