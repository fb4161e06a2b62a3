"""One TR-BDF2 step of the implicit bulk scheme (the method is in
:mod:`meso_ddt.transient.implicit`, its coefficients in
:mod:`meso_ddt.tableau`): one loop over the method's implicit stages, each
a Newton solve (:func:`.newton.solve_stage`), then the conservative update
from the weighted stage fluxes, the Eq. 5 quadrature, the error estimate
and the energy check.

``y = (V, u, E, phi, phi_t, x_f)`` are the state's rows and faces, updated in
place (restored if the step fails); ``rates`` the stages' rates
(:mod:`.layout`, ``rates[0] = F(y^n)``); ``out = (de_step, eth, stages)``
receive the step's Eq. 5 dissipation (J/kg), the thermal energy (J/kg) and
the stage record; ``cst`` the step's constants (:data:`.newton.CONSTANTS`);
``drive = (s, piston_table)`` the settings vector and the drive table.
"""
from __future__ import annotations

import math

from ..._numba import njit
from ...material import psi_max
from ...tableau import N_STAGES, TR_BDF2
from ..boundaries import piston_velocity
from ..bulk import thermal_energy_of
from .cells import eval_cells, frozen_impedance
from .faces import eval_faces
from .layout import (DENSE_F0, FS_G, FS_H, FS_PF, FS_UF, FS_W, OPT_ATOL_PHI, OPT_EPS_E, OPT_RTOL_W,
                     OPT_W_FLOOR, R_APHI, R_APT, R_AU, R_AV, R_E0, R_ETH0, R_G, R_H, R_PF, R_PHI0, R_PT0, R_PUW, R_PW,
                     R_U0, R_UF, R_UW, R_V0, R_W, R_XF0, REP_CELL, REP_DISS, REP_ENERGY, REP_ERR, REP_EXCH,
                     REP_ITERS, REP_W_REF, SREC_DE, SREC_RS, STEP_ENERGY, STEP_ERR, STEP_NEWTON, STEP_OK)
from .newton import solve_stage

C = TR_BDF2.c
A_EXP = TR_BDF2.a_exp
D = TR_BDF2.d
E_EST = TR_BDF2.e
LAST = N_STAGES - 1


@njit(cache=True)
def thermal_energy(V, u, E, phi, phi_t, m, out):
    """Bulk thermal energy (J/kg) per cell
    (:func:`~meso_ddt.transient.bulk.thermal_energy_of`)."""
    for i in range(V.shape[0]):
        out[i] = thermal_energy_of(m, V[i], u[i], E[i], phi[i], phi_t[i])


@njit(cache=True)
def keep_rates(F, wk, r_g, r_h):
    """A stage's rates into ``F`` (rows FS_*): the face states and the Eq. 5
    rate from their scratch rows, the Eq. 2 and Eq. 3 rates from rows
    ``r_g``, ``r_h``."""
    N = F.shape[1] - 1
    for j in range(N + 1):
        F[FS_PF, j] = wk[R_PF, j]
        F[FS_UF, j] = wk[R_UF, j]
    for i in range(N):
        F[FS_G, i] = wk[r_g, i]
        F[FS_H, i] = wk[r_h, i]
        F[FS_W, i] = wk[R_W, i]


@njit(cache=True)
def keep_f0(rates):
    """The accepted step's F(y^n) into ``rates[DENSE_F0]`` before FSAL
    overwrites ``rates[0]`` (the dense output's, :mod:`.dense`)."""
    N = rates.shape[2] - 1
    for r in range(rates.shape[1]):
        for j in range(N + 1):
            rates[DENSE_F0, r, j] = rates[0, r, j]


@njit(cache=True)
def fsal(rates):
    """The last stage's rates become the next step's F(y^n) (FSAL)."""
    N = rates.shape[2] - 1
    for r in (FS_PF, FS_UF):
        for j in range(N + 1):
            rates[0, r, j] = rates[LAST, r, j]
    for r in (FS_G, FS_H, FS_W):
        for i in range(N):
            rates[0, r, i] = rates[LAST, r, i]


@njit(cache=True)
def init_rates(y, rates, t, wk, cst, drive):
    """F(y) at the state ``y`` at time t into ``rates[0]`` (faces P*, u*;
    cells G, H, w), for the first step (or a restart without them).
    Equilibrium: the branch test at phi_t = f(phi) is inclusive."""
    V, u, phi, phi_t = y
    dm, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes, u_wall, max_it, tol_u, tol_phi = cst
    s, piston_table = drive
    N = V.shape[0]
    frozen_impedance(V, phi, wk, m)
    for i in range(N):
        wk[R_PT0, i] = phi_t[i]
    eval_cells(V, phi, phi_t, wk, m, mu_c, mu_t, equilibrium, compaction)
    eval_faces(u, wk, piston_velocity(t, s, piston_table), u_wall, limiter, slopes)
    keep_rates(rates[0], wk, R_G, R_H)


@njit(cache=True)
def _restore(y, wk):
    V, u, E, phi, phi_t, xf = y
    N = V.shape[0]
    for i in range(N):
        V[i] = wk[R_V0, i]
        u[i] = wk[R_U0, i]
        E[i] = wk[R_E0, i]
        phi[i] = wk[R_PHI0, i]
        phi_t[i] = wk[R_PT0, i]
    for j in range(N + 1):
        xf[j] = wk[R_XF0, j]


@njit(cache=True, error_model="numpy")
def _stage_start(k, y, rates, h, wk, cst):
    """The explicit part ``a`` of stage k (rows R_AV.., ``Y_k = a + g
    F(Y_k)``: the start plus ``a_exp[k] h`` times the sum of the earlier
    stages' rates) and the Newton guess in ``y``: for the first stage
    explicit Euler over it (``y^n + 2 (a - y^n)``, as ``c_1 = 2 d``),
    later the previous stage's rates held (``a + g F_{k-1}``); a guess
    outside the valid range keeps the current value."""
    V, u, E, phi, phi_t, xf = y
    dm, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes, u_wall, max_it, tol_u, tol_phi = cst
    N = V.shape[0]
    pmax = psi_max(m)
    g = D * h
    g_dm = g / dm
    ca = A_EXP[k] * h
    c = ca / dm
    F0 = rates[0]
    Fp = rates[k - 1]
    for i in range(N):
        sV = F0[FS_UF, i + 1] - F0[FS_UF, i]
        sP = F0[FS_PF, i + 1] - F0[FS_PF, i]
        sG = F0[FS_G, i]
        sH = F0[FS_H, i]
        for j in range(1, k):
            Fj = rates[j]
            sV += Fj[FS_UF, i + 1] - Fj[FS_UF, i]
            sP += Fj[FS_PF, i + 1] - Fj[FS_PF, i]
            sG += Fj[FS_G, i]
            sH += Fj[FS_H, i]
        inc_V = c * sV
        inc_u = -(c * sP)
        inc_phi = ca * sG
        inc_pt = ca * sH
        wk[R_AV, i] = wk[R_V0, i] + inc_V
        wk[R_AU, i] = wk[R_U0, i] + inc_u
        wk[R_APHI, i] = wk[R_PHI0, i] + inc_phi
        wk[R_APT, i] = wk[R_PT0, i] + inc_pt
        if k == 1:
            V[i] = wk[R_V0, i] + 2.0 * inc_V
            u[i] = wk[R_U0, i] + 2.0 * inc_u
            pg = wk[R_PHI0, i] + 2.0 * inc_phi
            qg = wk[R_PT0, i] + 2.0 * inc_pt
        else:
            V[i] = wk[R_AV, i] + g_dm * (Fp[FS_UF, i + 1] - Fp[FS_UF, i])
            u[i] = wk[R_AU, i] + g_dm * (-(Fp[FS_PF, i + 1] - Fp[FS_PF, i]))
            pg = wk[R_APHI, i] + g * Fp[FS_G, i]
            qg = wk[R_APT, i] + g * Fp[FS_H, i]
        if pg > 0.0 and pg < 1.0:
            phi[i] = pg
        if not equilibrium:
            if qg > 0.0 and phi[i] - qg < pmax:
                phi_t[i] = qg
        if not (V[i] > 0.0):
            V[i] = wk[R_V0, i]


@njit(cache=True)
def _stage_end(k, y, rates, h, wk, equilibrium, stages):
    """Stage k's rates into ``rates[k]``: the face states and Eq. 5 rate of
    the solution, the Eq. 2 and Eq. 3 rates from the stage relation
    ``F = (Y - a)/g`` (no amplification of Newton errors); rho_s at the
    stage into the stage record."""
    V, u, E, phi, phi_t, xf = y
    N = V.shape[0]
    g = D * h
    F = rates[k]
    for j in range(N + 1):
        F[FS_PF, j] = wk[R_PF, j]
        F[FS_UF, j] = wk[R_UF, j]
    for i in range(N):
        F[FS_G, i] = (phi[i] - wk[R_APHI, i]) / g
        F[FS_H, i] = (phi_t[i] - wk[R_APT, i]) / g if not equilibrium else wk[R_H, i]
        F[FS_W, i] = wk[R_W, i]
        stages[SREC_RS, k, i] = 1.0 / (phi[i] * V[i])


@njit(cache=True, error_model="numpy")
def _error_norm(rates, h, opt, w_run, report):
    """Embedded error estimate of phi (absolute, atol_phi) and of the Eq. 5
    integral (relative to h w_ref; ``w_ref`` the largest rate of the step
    and of the run so far, ``w_run``, floored at w_floor)."""
    N = rates.shape[2] - 1
    w_ref = max(opt[OPT_W_FLOOR], w_run)
    for i in range(N):
        for k in range(N_STAGES):
            w_ref = max(w_ref, rates[k, FS_W, i])
    err = 0.0
    iatol = h / opt[OPT_ATOL_PHI]
    irw = 1.0 / (opt[OPT_RTOL_W] * w_ref)
    i_err = -1
    for i in range(N):
        eg = E_EST[0] * rates[0, FS_G, i]
        ew = E_EST[0] * rates[0, FS_W, i]
        for k in range(1, N_STAGES):
            eg += E_EST[k] * rates[k, FS_G, i]
            ew += E_EST[k] * rates[k, FS_W, i]
        ep_ = abs(eg * iatol)
        ew = abs(ew * irw)
        e = max(ep_, ew)
        if not (e <= err):
            err = e
            i_err = i if ep_ >= ew else -2 - i
    report[REP_CELL] = i_err
    if not (err < 1e300):
        err = math.inf
    report[REP_ERR] = err
    report[REP_W_REF] = w_ref
    return err


@njit(cache=True)
def _update(y, rates, h, wk, dm):
    """The conservative update: V, u, E and the faces from the weighted
    stage fluxes (``a_exp`` of the last stage times the sum of the earlier
    stages', plus ``d`` times the last), so that mass, momentum and energy
    change only by the boundary fluxes, to round-off."""
    V, u, E, phi, phi_t, xf = y
    N = V.shape[0]
    a = A_EXP[LAST]
    Uw, Pw, PUw = wk[R_UW], wk[R_PW], wk[R_PUW]
    FL = rates[LAST]
    for j in range(N + 1):
        su = rates[0, FS_UF, j]
        sp = rates[0, FS_PF, j]
        spu = rates[0, FS_PF, j] * rates[0, FS_UF, j]
        for k in range(1, LAST):
            su += rates[k, FS_UF, j]
            sp += rates[k, FS_PF, j]
            spu += rates[k, FS_PF, j] * rates[k, FS_UF, j]
        Uw[j] = a * su + D * FL[FS_UF, j]
        Pw[j] = a * sp + D * FL[FS_PF, j]
        PUw[j] = a * spu + D * FL[FS_PF, j] * FL[FS_UF, j]
        xf[j] = wk[R_XF0, j] + h * Uw[j]
    hm = h / dm
    for i in range(N):
        V[i] = wk[R_V0, i] + hm * (Uw[i + 1] - Uw[i])
        u[i] = wk[R_U0, i] - hm * (Pw[i + 1] - Pw[i])
        E[i] = wk[R_E0, i] - hm * (PUw[i + 1] - PUw[i])


@njit(cache=True)
def _quadrature(y, rates, h, wk, m, out, dm, report):
    """Eq. 5 integrated with the method's weights over each stage (the
    stage record, cumulative from the step's start) and over the step
    (``de_step``); the new thermal energy; the energy residual ``R = sum
    dm (Delta e_th - de_step)`` and the energy exchanged between kinetic and
    stored forms, into ``report``. Returns (R, dissipated, exchanged) per
    unit mass sums."""
    V, u, E, phi, phi_t, xf = y
    de_step, eth, stages = out
    N = V.shape[0]
    thermal_energy(V, u, E, phi, phi_t, m, eth)
    R = 0.0
    Dsum = 0.0
    Xsum = 0.0
    for i in range(N):
        stages[SREC_DE, 0, i] = 0.0
        stages[SREC_RS, LAST, i] = 1.0 / (phi[i] * V[i])
        S = rates[0, FS_W, i]
        d = 0.0
        for k in range(1, N_STAGES):
            a = A_EXP[k]
            if a == D:      # a trapezoid: all its weights are d
                d = (D * h) * (S + rates[k, FS_W, i])
            else:
                d = h * (a * S + D * rates[k, FS_W, i])
            stages[SREC_DE, k, i] = d
            S += rates[k, FS_W, i]
        de_step[i] = d
        R += eth[i] - wk[R_ETH0, i] - d
        Dsum += d
        k0 = 0.5 * wk[R_U0, i] * wk[R_U0, i]
        k1 = 0.5 * u[i] * u[i]
        Xsum += abs(k1 - k0) + abs((E[i] - k1 - eth[i]) - (wk[R_E0, i] - k0 - wk[R_ETH0, i]))
    report[REP_ENERGY] = R * dm
    report[REP_DISS] = Dsum * dm
    report[REP_EXCH] = Xsum * dm
    return R, Dsum, Xsum


@njit(cache=True, error_model="numpy")
def try_step(y, rates, out, t, h, wk, cst, drive, opt, w_run, report):
    """One TR-BDF2 step of length h (s) from t with R_Z (frozen impedances)
    and the face coefficients already in ``wk``. On success ``y`` holds
    y^{n+1}, ``out`` the step's Eq. 5 dissipation, thermal energy and stage
    record (Eq. 5 and rho_s at the stage ends; ``w_run``: the largest Eq. 5
    rate of the run so far, W/kg, a floor of w_ref) and ``rates`` the
    stages' rates. Otherwise ``y`` (and ``eth``) are restored. ``report``
    receives the entries REP_*. A step "creates energy" if R < -eps_E
    (dissipated + exchanged): a standing acoustic wave exchanges energy
    with no dissipation, and its time-integration error is not an Eq. 5
    error. Returns STEP_OK, STEP_NEWTON, STEP_ERR or STEP_ENERGY."""
    V, u, E, phi, phi_t, xf = y
    de_step, eth, stages = out
    s, piston_table = drive
    dm, m, equilibrium = cst[0], cst[1], cst[4]
    N = V.shape[0]
    for i in range(N):
        wk[R_V0, i] = V[i]
        wk[R_U0, i] = u[i]
        wk[R_E0, i] = E[i]
        wk[R_PHI0, i] = phi[i]
        wk[R_PT0, i] = phi_t[i]       # phi_t^n of the equilibrium branch test, in every stage
        wk[R_ETH0, i] = eth[i]
        stages[SREC_RS, 0, i] = 1.0 / (phi[i] * V[i])
    for j in range(N + 1):
        wk[R_XF0, j] = xf[j]
    yn = (V, u, phi, phi_t)
    for k in range(1, N_STAGES):
        _stage_start(k, y, rates, h, wk, cst)
        it, bad = solve_stage(yn, D * h, piston_velocity(t + C[k] * h, s, piston_table), wk, cst)
        report[REP_ITERS + k - 1] = it
        if it < 0:
            report[REP_CELL] = bad
            _restore(y, wk)
            return STEP_NEWTON
        _stage_end(k, y, rates, h, wk, equilibrium, stages)
    err = _error_norm(rates, h, opt, w_run, report)
    _update(y, rates, h, wk, dm)
    R, Dsum, Xsum = _quadrature(y, rates, h, wk, m, out, dm, report)
    outcome = STEP_OK
    if not (err <= 1.0):
        outcome = STEP_ERR
    elif R < -opt[OPT_EPS_E] * (Dsum + Xsum):
        outcome = STEP_ENERGY
    if outcome != STEP_OK:
        _restore(y, wk)
        for i in range(N):
            eth[i] = wk[R_ETH0, i]
    return outcome
