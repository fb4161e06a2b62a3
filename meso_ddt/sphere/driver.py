"""The one sub-stepping driver of a sphere step, for every solver
(docs/model.md): the steady path (one attempt, its own step control),
the transient chunk and the batched kernel.

:func:`sphere_step` advances one sphere over ``[t0, t0 + h]`` in place:
deposits of the step (:mod:`.deposit`), a TR-BDF2 step (:mod:`.stage`),
and, where Newton fails (a thermal runaway inside the step) or the step
breaks the maximum principle (:func:`~meso_ddt.sphere.stage.within_bounds`),
the rest of the step halved (down to ``h / 2^SP_MAXLEVEL``) and grown
again after successes, with the cumulative dissipation and ``sigma``
interpolated quadratically through the step's three given points. It
stops early once the sphere ignites (docs/model.md), and tracks the peak
centre temperature from the quadratic through each (sub-)step's centre
values at t, t + GAMMA h', t + h'.
"""
from __future__ import annotations

import numpy as np

from .._numba import njit, prange
from .deposit import quad_interp, step_deposits
from .layout import (B_LN, B_TN, G_W, MELT_CAP, N_BUF, N_RES, N_STP, N_WORK, RES_DONE, RES_HELD, RES_IGNITED,
                     RES_ITERS, RES_LAVG, RES_PEAK, RES_PEAK_T, RES_SPLIT, RES_TAVG, RES_TMAX, SP_CV, SP_LC,
                     SP_MAXLEVEL, SP_MELT, SP_TCUT, SP_TM, SP_Z, STP_DE, STP_DE1, STP_H, STP_SHIFT, STP_SIG0, STP_SIG1,
                     STP_SIG2, STP_T0, WK_CF, WK_QF, WK_TS)
from .linalg import FAST, factor_conduction, value_range, weighted_sums
from .melt import T_of_H, cap_deposits, melt_twin
from .stage import C_STAGE, GAMMA, ignited, melt_or_fast, trbdf2_step_f, within_bounds

MELT_ON = False     # True in the melting twins (melt_twin), a compile-time constant


@njit(cache=True, fastmath=FAST)
def _centre_peak(v0, vg, v1, t0, th0, th1, h, pk, pkt):
    """Peak of the quadratic through (0, v0), (GAMMA, vg), (1, v1) on a
    (sub-)step ``[th0, th1]`` of the step ``[t0, t0 + h]``: the running
    peak ``(pk, pkt)`` (K, s) updated."""
    if v1 > pk:
        pk = v1
        pkt = t0 + th1 * h
    e1 = vg - v0
    e2 = v1 - v0
    B = (e1 - GAMMA * e2) / (GAMMA * GAMMA - GAMMA)
    A = e2 - B
    if B < 0.0:
        th = -A / (2.0 * B)
        if 0.0 < th < 1.0:
            p = v0 + A * th + B * th * th
            if p > pk:
                pk = p
                pkt = t0 + (th0 + th * (th1 - th0)) * h
    return pk, pkt


@njit(cache=True, fastmath=FAST)
def sphere_step(T, lam, stp, grid, F, sp, wk, bufs, res):
    """One step of one sphere in place (see the module docstring).

    ``stp`` (``STP_*``): step length and start (s), a uniform shift added
    first (K), the Eq. 5 dissipation over the first stage and the step
    (J/kg) and ``sigma`` at t, t + GAMMA h, t + h. ``F``: the factors of
    ``I - C_STAGE h A`` for the whole step (sub-steps factor their own into
    ``wk``). ``res`` (``RES_*``) receives the Newton iterations, the
    fraction of the step done (1, or less where it ignited), the ignited
    flag, max, and volume-averaged ``T_hat`` and ``lam_hat``, whether the
    step was split into sub-steps (``RES_SPLIT``); it carries the
    running centre peak (K, s) in and out. Returns False if the step failed
    (``T``, ``lam`` then hold where it got). With melting on ``T`` holds the
    enthalpy ``H`` (:mod:`.melt`): the peak, the maximum and the ignition
    test use ``T(H)`` (monotone, so ``max T = T(max H)``); the averages are
    of ``H`` (the energy); ``melt = cap`` scales the deposits
    (:func:`~meso_ddt.sphere.melt.cap_deposits`) and reports what it withheld
    in ``res[RES_HELD]`` (K)."""
    N = T.shape[0]
    w = grid[G_W]
    c_v = sp[SP_CV]
    z = sp[SP_Z]
    T_cut = sp[SP_TCUT]
    min_frac = 1.0 / (1 << int(sp[SP_MAXLEVEL])) if sp[SP_MAXLEVEL] < 62 else 0.0
    h = stp[STP_H]
    t0 = stp[STP_T0]
    sh = stp[STP_SHIFT]
    dE1 = stp[STP_DE1]
    dE = stp[STP_DE]
    sig0 = stp[STP_SIG0]
    sig1 = stp[STP_SIG1]
    sig2 = stp[STP_SIG2]
    Tn = bufs[B_TN]
    Ln = bufs[B_LN]
    Fs = wk[WK_CF:WK_QF + 1]
    ta = 0.0
    la = 0.0
    for i in range(N):
        T[i] += sh
    t_lo, t_hi = value_range(T)
    pk = res[RES_PEAK]
    pkt = res[RES_PEAK_T]
    T_m = sp[SP_TM]
    Lc = sp[SP_LC]
    held = 0.0
    total = 0
    th0 = 0.0
    dth = 1.0
    ign = False
    split = False
    while th0 < 1.0:
        th1 = min(th0 + dth, 1.0)
        if 1.0 - th1 < 1e-12:
            th1 = 1.0
        thg = th0 + GAMMA * (th1 - th0)
        whole = th0 == 0.0 and th1 == 1.0
        if whole:
            E0, Eg, Ef = 0.0, dE1, dE
            s0, sg, sf = sig0, sig1, sig2
        else:
            E0 = quad_interp(th0, 0.0, dE1, dE)
            Eg = quad_interp(thg, 0.0, dE1, dE)
            Ef = quad_interp(th1, 0.0, dE1, dE)
            s0 = quad_interp(th0, sig0, sig1, sig2)
            sg = quad_interp(thg, sig0, sig1, sig2)
            sf = quad_interp(th1, sig0, sig1, sig2)
        d_lo, d_hi = step_deposits(Eg - E0, Ef - E0, s0, sg, sf, grid, c_v, bufs)
        held_s = 0.0
        if MELT_ON and sp[SP_MELT] == MELT_CAP:
            held_s = cap_deposits(T, bufs, w, sp)
        hs = (th1 - th0) * h
        if whole:
            it = trbdf2_step_f(T, lam, hs, bufs, grid, F, sp, wk)
        else:
            factor_conduction(C_STAGE * hs, grid, Fs)
            it = trbdf2_step_f(T, lam, hs, bufs, grid, Fs, sp, wk)
        if it < 0 or not within_bounds(t_lo, t_hi, Tn, d_lo, d_hi, z):
            dth = 0.5 * (th1 - th0)
            split = True
            if dth < min_frac:
                res[RES_ITERS] = total
                res[RES_DONE] = th0
                return False
            continue
        total += it
        held += held_s
        if MELT_ON:
            pk, pkt = _centre_peak(T_of_H(T[0], T_m, Lc), T_of_H(wk[WK_TS, 0], T_m, Lc),
                                   T_of_H(Tn[0], T_m, Lc), t0, th0, th1, h, pk, pkt)
        else:
            pk, pkt = _centre_peak(T[0], wk[WK_TS, 0], Tn[0], t0, th0, th1, h, pk, pkt)
        for i in range(N):
            T[i] = Tn[i]
            lam[i] = Ln[i]
        ta, la = weighted_sums(w, T, lam)
        t_lo, t_hi = value_range(T)
        th0 = th1
        if ignited(T_of_H(t_hi, T_m, Lc) if MELT_ON else t_hi, la, T_cut, z):
            ign = True
            break
        dth = min(2.0 * dth, 1.0)
    res[RES_PEAK] = pk
    res[RES_PEAK_T] = pkt
    res[RES_ITERS] = total
    res[RES_DONE] = th0
    res[RES_IGNITED] = 1.0 if ign else 0.0
    res[RES_TMAX] = T_of_H(t_hi, T_m, Lc) if MELT_ON else t_hi
    res[RES_HELD] = held
    res[RES_SPLIT] = 1.0 if split else 0.0
    res[RES_TAVG] = ta
    res[RES_LAVG] = la
    return True


@njit(cache=True, parallel=True)
def advance_spheres(T, lam, stage, h, grid, sp, active, status):
    """Advance many spheres one step of size ``h`` (s) from t = 0, in
    parallel, each with :func:`sphere_step`.

    ``T``, ``lam``: (n_cells, N), updated in place. ``stage`` (5, n_cells):
    Eq. 5 dissipation (J/kg) over the first stage and the whole step, and
    ``sigma`` at t, t + GAMMA h and t + h. Cells with ``active[c] == 0``
    are skipped. ``status[c]`` receives the Newton iteration count, or -1
    where the step failed (down to ``h / 2^SP_MAXLEVEL``)."""
    n_cells, N = T.shape
    F = np.empty((3, N))
    factor_conduction(C_STAGE * h, grid, F)
    for c in prange(n_cells):
        if active[c] == 0:
            status[c] = 0
            continue
        wk = np.empty((N_WORK, N))
        bufs = np.empty((N_BUF, N))
        res = np.zeros(N_RES)
        stp = np.empty(N_STP)
        stp[STP_H] = h
        stp[STP_T0] = 0.0
        stp[STP_SHIFT] = 0.0
        stp[STP_DE1] = stage[0, c]
        stp[STP_DE] = stage[1, c]
        stp[STP_SIG0] = stage[2, c]
        stp[STP_SIG1] = stage[3, c]
        stp[STP_SIG2] = stage[4, c]
        res[RES_PEAK] = -np.inf
        ok = sphere_step(T[c], lam[c], stp, grid, F, sp, wk, bufs, res)
        status[c] = int(res[RES_ITERS]) if ok else -1


# the melting twins (meso_ddt.sphere.melt.melt_twin): T holds the enthalpy H
sphere_step_melt = melt_twin(sphere_step, "sphere_step_melt", trbdf2_step_f=melt_or_fast)
advance_spheres_melt = melt_twin(advance_spheres, "advance_spheres_melt", sphere_step=sphere_step_melt)
