"""The implicit scheme's run of steps (:func:`advance`): the caps on the
step size, the step controller (:mod:`meso_ddt.stepsize`), the accounts
and the stage record of each accepted step (the method is in
:mod:`meso_ddt.transient.implicit`).

A step starts from the explicit CFL step and its cap grows linearly to
``grow_multiple`` CFL steps over ``t_grow``; a ramp drive's corner ``t =
t_ramp`` and ``t_stop`` are landed on. A step is rejected (and ``h`` cut)
if Newton fails or leaves the valid range (h/4), the error norm is > 1, or
the step creates energy (h/2). A step size below 1e-6 CFL steps is a hard
failure (``acc[ACC_NEWTON_FAIL]``, the cell in ``acc[ACC_FAIL_CELL]``).
"""
from __future__ import annotations

from ..._numba import njit
from ...stepsize import accept_factor, reject_factor
from ...tableau import N_STAGES, TR_BDF2
from .. import state as st
from ..state import (ACC_DISS, ACC_ENERGY_RES, ACC_ENERGY_RES_MIN, ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_H_MAX,
                     ACC_H_MIN, ACC_NEWTON_FAIL, ACC_NEWTON_MAX, ACC_NEWTON_SUM, ACC_PISTON_IMPULSE,
                     ACC_PISTON_WORK, ACC_REJECT_ENERGY, ACC_REJECT_ERR, ACC_REJECT_NEWTON, ACC_STAGES,
                     ACC_STEPS, ACC_WALL_IMPULSE, ACC_WALL_WORK, S_CFL, S_COMPACTION, S_DM, S_DRIVE,
                     S_EQUILIBRIUM, S_LIMITER, S_MU_C, S_MU_TILDE, S_ORDER, S_P_Y, S_T_RAMP, S_U_WALL)
from .cells import frozen_impedance
from .faces import face_coefficients
from .layout import (CTL_ERR_OLD, CTL_H, CTL_H_OLD, CTL_NACC, CTL_VALID, CTL_WMAX, FS_PF, FS_UF, OPT_CFL_MAX,
                     OPT_GROW_MULT, OPT_H_MAX, OPT_MAX_IT, OPT_SLOPES, OPT_T_GROW, OPT_TOL_PHI, OPT_TOL_U,
                     R_ETH, R_ETH0, REP_CELL, REP_DISS, REP_ENERGY, REP_ERR, REP_EXCH, REP_ITERS, REP_W_REF,
                     SREC_DE, SREC_RS, SREC_SIG, STEP_ERR, STEP_NEWTON, STEP_OK)
from .trbdf2 import fsal, init_rates, keep_f0, thermal_energy, try_step

A_EXP = TR_BDF2.a_exp
D = TR_BDF2.d
LAST = N_STAGES - 1


@njit(cache=True)
def _cap(h, t, h_cfl, drive, t_ramp, t_stop, opt):
    """Step size (s) after the caps: h_max, cfl_max CFL steps, the start-up
    growth (linear from one CFL step at t = 0 to grow_multiple CFL steps at
    t_grow), landing on the ramp's corner and on t_stop. Returns (h, last,
    cut): ``cut`` where the landing shortened the step."""
    h = min(h, opt[OPT_H_MAX], opt[OPT_CFL_MAX] * h_cfl)
    tg = opt[OPT_T_GROW]
    if t < tg:
        h = min(h, h_cfl * (1.0 + (opt[OPT_GROW_MULT] - 1.0) * t / tg))
    cut = False
    # the ramp's corner, unless it is (to rounding) t or t_stop itself
    if drive == 1 and t + 1e-9 * h < t_ramp and t + h > t_ramp and t_stop - t_ramp > 1e-9 * h:
        h = t_ramp - t
        cut = True
    if t + h >= t_stop or t_stop - (t + h) < 1e-9 * h:
        return t_stop - t, True, True
    return h, False, cut


@njit(cache=True)
def _boundary_accounts(rates, h, acc):
    """Piston and wall impulse (Pa s) and work (J m-2) of an accepted step,
    with the stage weights of the step (``a_exp`` of the last stage for the
    earlier stages, ``d`` for the last)."""
    N = rates.shape[2] - 1
    for j in (0, N):
        Pw = A_EXP[LAST] * rates[0, FS_PF, j]
        Ww = A_EXP[LAST] * rates[0, FS_PF, j] * rates[0, FS_UF, j]
        for k in range(1, N_STAGES):
            b = A_EXP[LAST] if k < LAST else D
            Pw += b * rates[k, FS_PF, j]
            Ww += b * rates[k, FS_PF, j] * rates[k, FS_UF, j]
        if j == 0:
            acc[ACC_PISTON_IMPULSE] += h * Pw
            acc[ACC_PISTON_WORK] += h * Ww
        else:
            acc[ACC_WALL_IMPULSE] += h * Pw
            acc[ACC_WALL_WORK] += h * Ww


@njit(cache=True)
def _accept(q, wk, stages, P_Y):
    """The cells' accounts of an accepted step: ``e_diss``, ``e_num``
    (gains ``Delta e_th - de_step``) and ``sigma`` grown by Eq. 12,
    ``dsigma = rho_s de/P_Y``, over each stage with the stage's mean
    ``rho_s``; sigma at the stage ends into the stage record."""
    N = stages.shape[2]
    e_diss, e_num, de_step, sig = q[st.E_DISS, :N], q[st.E_NUM, :N], q[st.DE_STEP, :N], q[st.SIGMA, :N]
    for i in range(N):
        e_diss[i] += de_step[i]
        e_num[i] += (wk[R_ETH, i] - wk[R_ETH0, i]) - de_step[i]
        s_k = sig[i]
        stages[SREC_SIG, 0, i] = s_k
        for k in range(1, N_STAGES):
            rs_mean = 0.5 * (stages[SREC_RS, k - 1, i] + stages[SREC_RS, k, i])
            s_k = s_k + rs_mean * (stages[SREC_DE, k, i] - stages[SREC_DE, k - 1, i]) / P_Y
            stages[SREC_SIG, k, i] = s_k
        sig[i] = s_k


@njit(cache=True)
def _statistics(acc, ctl, report, h):
    """Accounts of an accepted step: energy residual, Newton statistics,
    step sizes."""
    acc[ACC_STEPS] += 1
    acc[ACC_ENERGY_RES] += report[REP_ENERGY]
    acc[ACC_DISS] += report[REP_DISS]
    if report[REP_DISS] + report[REP_EXCH] > 0.0:
        acc[ACC_ENERGY_RES_MIN] = min(acc[ACC_ENERGY_RES_MIN],
                                      report[REP_ENERGY] / (report[REP_DISS] + report[REP_EXCH]))
    it = report[REP_ITERS]
    it_sum = report[REP_ITERS]
    for k in range(1, N_STAGES - 1):
        it = max(it, report[REP_ITERS + k])
        it_sum += report[REP_ITERS + k]
    acc[ACC_NEWTON_MAX] = max(acc[ACC_NEWTON_MAX], it)
    acc[ACC_NEWTON_SUM] += it_sum
    acc[ACC_H_MIN] = h if acc[ACC_H_MIN] == 0.0 else min(acc[ACC_H_MIN], h)
    acc[ACC_H_MAX] = max(acc[ACC_H_MAX], h)
    ctl[CTL_WMAX] = max(ctl[CTL_WMAX], report[REP_W_REF])


@njit(cache=True)
def _rejected(outcome, h, h_cfl, t, ctl, acc, report):
    """Cut the step after a rejection; returns True on a hard failure (the
    step size below 1e-6 CFL steps: the caller stops the run)."""
    if outcome == STEP_NEWTON:
        acc[ACC_REJECT_NEWTON] += 1
        ctl[CTL_H] = 0.25 * h
    elif outcome == STEP_ERR:
        acc[ACC_REJECT_ERR] += 1
        ctl[CTL_H] = h * reject_factor(report[REP_ERR], 0.2)
    else:
        acc[ACC_REJECT_ENERGY] += 1
        ctl[CTL_H] = 0.5 * h
    if ctl[CTL_H] < 1e-6 * h_cfl:
        if acc[ACC_NEWTON_FAIL] == 0.0:
            c = report[REP_CELL]
            acc[ACC_FAIL_CELL] = c if c >= -1.0 else -2.0 - c
            acc[ACC_FAIL_TIME] = t
        acc[ACC_NEWTON_FAIL] += 1
        return True
    return False


@njit(cache=True)
def advance(q, xf, t, t_stop, max_steps, run, ws):
    """Adaptive implicit steps of the bulk state ``q`` and faces ``xf``
    (rows and settings of :mod:`~meso_ddt.transient.state`) from t (s)
    toward t_stop, at most max_steps accepted steps, or until a hard
    failure (the call returns with the last accepted state). ``run = (s,
    piston_table, m, opt)``: settings, drive table, model, options; ``ws = (rates,
    stages, ctl, acc, wk, report)`` (:mod:`.layout`): the stage rates and
    the controller carry over between calls (restart state); the stage
    record, the accounts (``ACC_*``: boundary impulse and work, Newton
    statistics, rejections, energy residual), the scratch and the report of
    the last step tried. Per accepted step: ``q[DE_STEP]``, ``q[E_DISS]``,
    ``q[E_NUM]``, ``q[SIGMA]``, the stage record, the thermal energy
    ``wk[R_ETH]`` and the step's F(y^n) in ``rates[DENSE_F0]`` (the dense
    output's). Returns (t, accepted steps, last h)."""
    s, piston_table, m, opt = run
    rates, stages, ctl, acc, wk, report = ws
    N = xf.shape[0] - 1
    V, u, E = q[st.V, :N], q[st.U, :N], q[st.E, :N]
    phi, phi_t = q[st.PHI, :N], q[st.PHI_TILDE, :N]
    y = (V, u, E, phi, phi_t, xf)
    dm = s[S_DM]
    cfl = s[S_CFL]
    drive = int(s[S_DRIVE])
    slopes = opt[OPT_SLOPES] if s[S_ORDER] >= 2.0 else 0.0
    cst = (dm, m, s[S_MU_C], s[S_MU_TILDE], s[S_EQUILIBRIUM] != 0.0, s[S_COMPACTION] != 0.0,
           int(s[S_LIMITER]), slopes, s[S_U_WALL], int(opt[OPT_MAX_IT]), opt[OPT_TOL_U], opt[OPT_TOL_PHI])
    # e_th of the state as the call finds it (a caller may have changed the
    # state: a restart, a test); each accepted step then updates it once
    eth = wk[R_ETH, :N]
    out = (q[st.DE_STEP, :N], eth, stages)
    thermal_energy(V, u, E, phi, phi_t, m, eth)
    if ctl[CTL_VALID] == 0.0:
        init_rates((V, u, phi, phi_t), rates, t, wk, cst, (s, piston_table))
        ctl[CTL_H] = cfl * dm / frozen_impedance(V, phi, wk, m)
        ctl[CTL_H_OLD] = ctl[CTL_H]
        ctl[CTL_ERR_OLD] = 1.0
        ctl[CTL_VALID] = 1.0
    steps = 0
    h = 0.0
    while t < t_stop and steps < max_steps:
        zmax = frozen_impedance(V, phi, wk, m)
        face_coefficients(wk, N)
        h_cfl = cfl * dm / zmax
        if t_stop - t <= 1e-9 * h_cfl:
            t = t_stop      # a rounding remnant (t_stop from another sum of times): no step
            break
        h_prop = ctl[CTL_H]
        h, last, cut = _cap(h_prop, t, h_cfl, drive, s[S_T_RAMP], t_stop, opt)
        report[REP_CELL] = -1.0
        outcome = try_step(y, rates, out, t, h, wk, cst, (s, piston_table), opt, ctl[CTL_WMAX], report)
        acc[ACC_STAGES] += N_STAGES - 1
        if outcome != STEP_OK:
            if _rejected(outcome, h, h_cfl, t, ctl, acc, report):
                break
            continue
        _boundary_accounts(rates, h, acc)
        keep_f0(rates)
        fsal(rates)
        _accept(q, wk, stages, s[S_P_Y])
        t = t_stop if last else t + h
        steps += 1
        _statistics(acc, ctl, report, h)
        fac = accept_factor(report[REP_ERR], h, ctl[CTL_H_OLD], ctl[CTL_ERR_OLD], ctl[CTL_NACC] == 0)
        ctl[CTL_NACC] += 1
        ctl[CTL_H_OLD] = h
        ctl[CTL_ERR_OLD] = max(report[REP_ERR], 1e-10)
        if cut and h < h_prop and fac >= 1.0:
            ctl[CTL_H] = h_prop        # a landing step does not shrink the next one
        else:
            ctl[CTL_H] = h * fac
    return t, steps, h
