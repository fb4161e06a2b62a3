"""Numba kernels of the steady wave-frame solver (paper Eqs. 22-25, docs/model.md, section 7).

A particle is followed through the steady wave in its own time ``t``
(``dxi = v dt``, ``v = u - D``). The bulk reduces to one ODE for ``phi``
(Eq. 22 in particle time) on the Rayleigh line, with the cumulative Eq. 5
dissipation ``E`` and ``sigma = (r_c/r_o)^3`` (Eq. 12 integrated exactly,
``dsigma = rho_s dE / P_Y``) carried alongside::

    dphi/dt   = phi (1 - phi)/mu_c (P_s - beta_eq(phi, rho_s))
    dE/dt     = [(P_s - beta) + beta f'(phi)] / (rho_s phi) * dphi/dt
    dsigma/dt = rho_s / P_Y * dE/dt
    dxi/dt    = v = -rho_0 D / (rho_s phi)

(Eq. 25 is the same growth law written per unit xi.) The bulk is advanced
by RK4 sub-steps with ``|J| h <= 0.1``; the sphere by adaptive TR-BDF2 from
:mod:`meso_ddt.sphere` with the deposition integrated exactly over each stage.
"""
from __future__ import annotations

import math

import numpy as np
from .._numba import njit

from ..material import beta_eq, compaction_rate, compressible, fprime, solid_state_of
from ..sphere.deposit import point_weights
from ..sphere.driver import sphere_step, sphere_step_melt
from ..sphere.layout import (B_LN, B_TN, G_A, G_B, G_W, N_BUF, N_RES, N_STP, N_WORK, RES_HELD, RES_ITERS, SP_CV,
                             SP_LC, SP_TCUT, SP_TM, SP_Z, STP_DE, STP_DE1, STP_H, STP_SHIFT, STP_SIG0,
                             STP_SIG1, STP_SIG2, STP_T0, WK_CF, WK_JAC, WK_QF)
from ..sphere.melt import T_of_H, melt_state, melt_twin
from ..sphere.linalg import factor_conduction, value_range
from ..sphere.errest import error_norm
from ..sphere.stage import C_STAGE, GAMMA, ignited
from ..stepsize import accept_factor, reject_factor

MELT_ON = False     # True in march_melt (melt_twin), a compile-time constant

# status codes of march()
ST_DONE = 0         # reached t_front + t_obs without ignition
ST_IGNITED_LAM = 1  # volume-averaged lam reached 0.5
ST_IGNITED_TCUT = 2  # T_hat passed T_cut
ST_STEP_FAIL = -1   # step size fell below h_min (Newton or error test)
ST_MAX_STEPS = -2   # too many steps
ST_NO_FRONT = -3    # the particle never reached the mid-level of phi

# bulk-state layout
Y_PHI, Y_E, Y_SIG, Y_XI = range(4)
# bulk constants vector layout; BC_SHARE: the size class's share a_k of the
# cell's specific dissipation (meso_ddt.classes; 1: monodisperse, partition = mass)
BC_D, BC_RHO0, BC_MU_C, BC_P_Y, BC_RHO_S0, BC_SIG0, BC_PHI_F, BC_PHI0, BC_SHARE = range(9)
N_BC = 9
# control vector of march()
(CT_T_INIT,     # initial sphere temperature (K)
 CT_PHI_START,  # phi where the path starts
 CT_PHI_MID,    # phi that marks the front
 CT_T_OBS,      # particle time followed after the front (s)
 CT_H0, CT_H_MIN, CT_H_MAX,   # sphere steps (s)
 CT_MAX_STEPS,  # steps (accepted + rejected)
 CT_RECORD,     # 1: record every accepted step
 CT_JH,         # bulk RK4 sub-steps keep |J| h <= this
 ) = range(10)
N_CT = 10


@njit(cache=True)
def rayleigh_rho_s(m, phi, D, rho0, rho_s0, guess):
    """Solid density on the Rayleigh line ``phi P_s = rho0 D^2 (1 - rho0/(rho_s phi))``
    (``rho_s0`` for an incompressible solid)."""
    if not compressible(m):
        return rho_s0
    r = guess
    m2 = rho0 * D * D
    for _ in range(50):
        P_s, c2 = solid_state_of(m, r)
        F = phi * P_s - m2 * (1.0 - rho0 / (r * phi))
        dF = phi * c2 - m2 * rho0 / (r * r * phi)
        dr = F / dF
        r -= dr
        if abs(dr) <= 1e-15 * r:
            break
    return r


@njit(cache=True)
def bulk_rates(y, bc, m, rho_s_guess, out):
    """Right-hand side of the particle-path bulk ODE; returns rho_s.

    ``out`` = (dphi/dt, dE/dt, dsigma/dt, dxi/dt); ``E`` and ``sigma`` are
    the size class's: its dissipation ``a_k dE`` (J/kg, ``a_k =
    bc[BC_SHARE]``, docs/size_classes.md) grows its own centre (Eq. 12). Also returns through the
    tuple: rho_s, P_s, beta (Pa).
    """
    phi = y[Y_PHI]
    D = bc[BC_D]
    rho0 = bc[BC_RHO0]
    rho_s = rayleigh_rho_s(m, phi, D, rho0, bc[BC_RHO_S0], rho_s_guess)
    P_s = rho0 * D * D * (1.0 - rho0 / (rho_s * phi)) / phi
    beta = beta_eq(m, phi, rho_s)
    dphi = compaction_rate(phi, P_s, beta, bc[BC_MU_C])
    # a_k = 1 multiplies exactly: the monodisperse path bit for bit
    dE = bc[BC_SHARE] * (((P_s - beta) + beta * fprime(m, phi)) / (rho_s * phi) * dphi)
    out[0] = dphi
    out[1] = dE
    out[2] = rho_s / bc[BC_P_Y] * dE
    out[3] = -rho0 * D / (rho_s * phi)
    return rho_s, P_s, beta


@njit(cache=True)
def _jac_phi(y, f0, bc, m, rho_s, yy, k):
    """|d(dphi/dt)/dphi| (1/s) by a forward difference from ``f0 = dphi/dt``
    at ``y``; ``yy``, ``k`` are scratch of length 4."""
    eps = 1e-7 * max(y[Y_PHI] - bc[BC_PHI0], 1e-6)
    for i in range(4):
        yy[i] = y[i]
    yy[Y_PHI] = y[Y_PHI] + eps
    bulk_rates(yy, bc, m, rho_s, k)
    return abs(k[0] - f0) / eps


@njit(cache=True)
def bulk_advance(y, rho_s, dt, bc, m, jh):
    """Advance the bulk state ``y`` in place over ``dt`` (s) by RK4 sub-steps
    with ``|J| h <= jh``. Returns (rho_s at the end, peak centre-deposit rate
    dE/dt/sigma seen at the sub-step ends, phi there)."""
    k1 = np.empty(4)
    k2 = np.empty(4)
    k3 = np.empty(4)
    k4 = np.empty(4)
    yt = np.empty(4)
    done = 0.0
    peak = 0.0
    phi_peak = y[Y_PHI]
    n_sub = 0
    if abs(bc[BC_PHI_F] - y[Y_PHI]) <= 1e-12 * bc[BC_PHI_F]:
        # at the end state to 1e-12: what dissipation is left (~1e-8 J/kg) is
        # below round-off of the sphere energy; only the particle moves on
        y[Y_XI] += -bc[BC_RHO0] * bc[BC_D] / (rho_s * y[Y_PHI]) * dt
        return rho_s, peak, phi_peak
    while done < dt:
        n_sub += 1
        if n_sub > 100000:      # the bulk ODE has become unresolvable: fail the step
            y[:] = math.nan
            break
        rho_s = bulk_rates(y, bc, m, rho_s, k1)[0]
        J = _jac_phi(y, k1[0], bc, m, rho_s, yt, k2)
        h = dt - done
        if J * h > jh:
            h = jh / J
            if dt - done - h < 1e-3 * h:
                h = dt - done
        for i in range(4):
            yt[i] = y[i] + 0.5 * h * k1[i]
        bulk_rates(yt, bc, m, rho_s, k2)
        for i in range(4):
            yt[i] = y[i] + 0.5 * h * k2[i]
        bulk_rates(yt, bc, m, rho_s, k3)
        for i in range(4):
            yt[i] = y[i] + h * k3[i]
        bulk_rates(yt, bc, m, rho_s, k4)
        for i in range(4):
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        done += h
        rate = k4[1] / y[Y_SIG]
        if rate > peak:
            peak = rate
            phi_peak = y[Y_PHI]
    return rho_s, peak, phi_peak


@njit(cache=True)
def _hermite_max(T0, f0, T1, f1, h):
    """Max of the cubic Hermite interpolant on one step; returns (Tmax, theta)."""
    best = T0
    th_best = 0.0
    if T1 > best:
        best = T1
        th_best = 1.0
    # p(th) = T0 + th h f0 + th^2 (3 d - h(2 f0 + f1)) + th^3 (h (f0 + f1) - 2 d)
    d = T1 - T0
    c1 = h * f0
    c2 = 3.0 * d - h * (2.0 * f0 + f1)
    c3 = h * (f0 + f1) - 2.0 * d
    # p' = c1 + 2 c2 th + 3 c3 th^2
    A = 3.0 * c3
    B = 2.0 * c2
    C = c1
    roots = np.empty(2)
    nr = 0
    if abs(A) < 1e-300:
        if B != 0.0:
            roots[0] = -C / B
            nr = 1
    else:
        disc = B * B - 4.0 * A * C
        if disc >= 0.0:
            sq = math.sqrt(disc)
            roots[0] = (-B + sq) / (2.0 * A)
            roots[1] = (-B - sq) / (2.0 * A)
            nr = 2
    for j in range(nr):
        th = roots[j]
        if 0.0 < th < 1.0:
            p = T0 + th * (c1 + th * (c2 + th * c3))
            if p > best:
                best = p
                th_best = th
    return best, th_best


@njit(cache=True)
def _grow(arr, n):
    """``arr`` (2-D) in the first rows of a new ``(n, ...)`` array. Loops,
    not slice assignment: that compiles Numba's shape-mismatch message
    (string formatting, ~2 s of a cold compile)."""
    out = np.empty((n, arr.shape[1]))
    for i in range(arr.shape[0]):
        for j in range(arr.shape[1]):
            out[i, j] = arr[i, j]
    return out


@njit(cache=True)
def _dot(x, w):
    """sum x w in index order (as ``(x * w).sum()``, without the temporary)."""
    s = 0.0
    for i in range(x.shape[0]):
        s += x[i] * w[i]
    return s


@njit(cache=True)
def _temperatures(H, T_m, Lc, out):
    """T(H) of every cell into ``out`` (K, :mod:`meso_ddt.sphere.melt`)."""
    for i in range(H.shape[0]):
        out[i] = T_of_H(H[i], T_m, Lc)


@njit(cache=True)
def march(grid, sp, bc, m, ct):
    """Follow one particle through the steady wave, bulk + sphere.

    ``grid`` the packed sphere grid, ``sp`` the sphere settings
    (:mod:`meso_ddt.sphere.layout`; ``SP_Z = 0`` gives the inert sphere),
    ``bc`` the bulk constants (``BC_*``), ``m`` the model
    (:mod:`meso_ddt.material`), ``ct`` the controls (``CT_*``). Runs until
    ``t_front + t_obs`` (``t_front``: phi passes the mid-level), ignition
    (volume-averaged lam >= 0.5, or T_hat > T_cut), or failure. Each sphere
    step is one attempt of :func:`meso_ddt.sphere.driver.sphere_step`
    (no sub-steps: this step controller shrinks a failed step).

    Returns (status, scalars, rec_bulk, rec_T, rec_lam) where ``scalars`` is
    [t_end, t_front, T_peak, t_peak, xi_peak, S_rate_peak, phi_S_peak,
    t_ign, xi_ign, n_steps, n_reject, n_newton, h_fail, f_melt_peak,
    r_melt_peak/r_o, held] and ``rec_bulk`` columns are [t, xi, phi, E,
    sigma, rho_s, P_s, dEdt, T_centre, T_max, lam_avg, T_avg, f_melt_avg,
    r_melt/r_o, held]. With melting on (:mod:`meso_ddt.sphere.melt`) the
    sphere's state row is the enthalpy H; temperatures (records, peak,
    ignition) are T(H), ``f_melt`` the melt fraction, ``r_melt`` the molten
    radius, ``held`` the cumulative deposit withheld by ``melt = cap`` (K).
    """
    a = grid[G_A]
    b = grid[G_B]
    w = grid[G_W]
    c_v = sp[SP_CV]
    z = sp[SP_Z]
    T_cut = sp[SP_TCUT]
    T_init = ct[CT_T_INIT]
    phi_start = ct[CT_PHI_START]
    phi_mid = ct[CT_PHI_MID]
    t_obs = ct[CT_T_OBS]
    h0, h_min, h_max = ct[CT_H0], ct[CT_H_MIN], ct[CT_H_MAX]
    max_steps = int(ct[CT_MAX_STEPS])
    record = ct[CT_RECORD] != 0.0
    jh = ct[CT_JH]
    T_m = sp[SP_TM]
    Lc = sp[SP_LC]
    N = a.shape[0]
    Tt = np.empty(N)
    f_pk = 0.0
    rm_pk = 0.0
    held = 0.0
    T = np.empty(N)
    for i in range(N):
        T[i] = T_init
    lam = np.zeros(N)
    T_old = np.empty(N)
    L_old = np.empty(N)
    sr = np.empty((3, N))
    f1 = np.empty(N)
    wk = np.empty((N_WORK, N))
    bufs = np.empty((N_BUF, N))
    stp = np.zeros(N_STP)
    res = np.zeros(N_RES)
    F = wk[WK_CF:WK_QF + 1]
    kb = np.empty(4)
    y = np.zeros(4)
    y[Y_PHI] = phi_start
    y[Y_SIG] = bc[BC_SIG0]
    yg = np.empty(4)
    y1 = np.empty(4)
    rho_s = bc[BC_RHO_S0]
    cap = 1024 if record else 1
    rec_b = np.empty((cap, 15))
    rec_T = np.empty((cap, N if record else 1))
    rec_L = np.empty((cap, N if record else 1))
    n_rec = 0
    t = 0.0
    t_front = -1.0
    t_end = math.inf
    T_peak = T_init
    t_peak = 0.0
    xi_peak = 0.0
    S_peak = 0.0
    phi_S = phi_start
    t_ign = math.nan
    xi_ign = math.nan
    n_steps = 0
    n_rej = 0
    n_newt = 0
    h = h0
    err_old = 1.0
    h_old = h0
    status = ST_DONE
    t_limit = 1.0
    # rates at the start
    rho_s = bulk_rates(y, bc, m, rho_s, kb)[0]
    dEdt0 = kb[1]
    first = True
    while True:
        if first or record:
            if record:
                if n_rec >= rec_b.shape[0]:
                    rec_b = _grow(rec_b, 2 * n_rec)
                    rec_T = _grow(rec_T, 2 * n_rec)
                    rec_L = _grow(rec_L, 2 * n_rec)
                r = rec_b[n_rec]
                r[0] = t; r[1] = y[Y_XI]; r[2] = y[Y_PHI]; r[3] = y[Y_E]; r[4] = y[Y_SIG]
                r[5] = rho_s
                r[6] = bc[BC_RHO0] * bc[BC_D] ** 2 * (1.0 - bc[BC_RHO0] / (rho_s * y[Y_PHI])) / y[Y_PHI]
                r[7] = dEdt0
                if MELT_ON:
                    _temperatures(T, T_m, Lc, Tt)
                    r[12], r[13] = melt_state(T, a, b, T_m, Lc)
                else:
                    for i in range(N):
                        Tt[i] = T[i]
                    r[12] = r[13] = 0.0
                r[14] = held
                r[8] = Tt[0]
                r[9] = value_range(Tt)[1]        # max (NaN if any is NaN, as T.max())
                r[10] = _dot(lam, w)
                r[11] = _dot(Tt, w)
                for i in range(N):
                    rec_T[n_rec, i] = Tt[i]
                    rec_L[n_rec, i] = lam[i]
                n_rec += 1
            first = False
        if status != ST_DONE or t >= t_end:
            break
        if n_steps + n_rej >= max_steps:
            status = ST_MAX_STEPS
            break
        if t > t_limit:
            status = ST_NO_FRONT
            break
        h = min(h, h_max, t_end - t)
        # bulk over the step
        for i in range(4):
            yg[i] = y[i]
        rho_g, sp1, ph1 = bulk_advance(yg, rho_s, GAMMA * h, bc, m, jh)
        for i in range(4):
            y1[i] = yg[i]
        rho_1, sp2, ph2 = bulk_advance(y1, rho_g, (1.0 - GAMMA) * h, bc, m, jh)
        stp[STP_H] = h
        stp[STP_T0] = t
        stp[STP_SHIFT] = 0.0
        stp[STP_DE1] = yg[Y_E] - y[Y_E]
        stp[STP_DE] = y1[Y_E] - y[Y_E]
        stp[STP_SIG0] = y[Y_SIG]
        stp[STP_SIG1] = yg[Y_SIG]
        stp[STP_SIG2] = y1[Y_SIG]
        for i in range(N):
            T_old[i] = T[i]
            L_old[i] = lam[i]
        factor_conduction(C_STAGE * h, grid, F)
        ok = sphere_step(T, lam, stp, grid, F, sp, wk, bufs, res)
        for i in range(N):
            T[i] = T_old[i]
            lam[i] = L_old[i]
        if not ok:
            n_rej += 1
            h *= 0.25
            if h < h_min:
                status = ST_STEP_FAIL
                break
            continue
        n_newt += int(res[RES_ITERS])
        # point deposition rates for the error estimate
        bulk_rates(yg, bc, m, rho_g, kb)
        dEdt_g = kb[1]
        bulk_rates(y1, bc, m, rho_1, kb)
        dEdt_1 = kb[1]
        point_weights(y[Y_SIG], a, b, sr[0])
        point_weights(yg[Y_SIG], a, b, sr[1])
        point_weights(y1[Y_SIG], a, b, sr[2])
        for i in range(N):
            sr[0, i] *= dEdt0 / c_v
            sr[1, i] *= dEdt_g / c_v
            sr[2, i] *= dEdt_1 / c_v
        err = error_norm(T, lam, h, sr, grid, sp, wk, bufs, f1)
        if not (err <= 1.0):
            n_rej += 1
            h *= reject_factor(err, 0.25)
            if h < h_min:
                status = ST_STEP_FAIL
                break
            continue
        # accepted: peak of the centre temperature on this step
        Tn = bufs[B_TN]
        Ln = bufs[B_LN]
        f0c = wk[WK_JAC, 0]
        Tp, th = _hermite_max(T[0], f0c, Tn[0], f1[0], h)
        if MELT_ON:         # T(H) is monotone: the peak of T is T of the peak of H
            Tp = T_of_H(Tp, T_m, Lc)
        if Tp > T_peak:
            T_peak = Tp
            t_peak = t + th * h
            xi_peak = y[Y_XI] + th * (y1[Y_XI] - y[Y_XI])
        if sp1 > S_peak:
            S_peak = sp1
            phi_S = ph1
        if sp2 > S_peak:
            S_peak = sp2
            phi_S = ph2
        t += h
        for i in range(4):
            y[i] = y1[i]
        rho_s = rho_1
        dEdt0 = dEdt_1
        for i in range(N):
            T[i] = Tn[i]
            lam[i] = Ln[i]
        n_steps += 1
        if MELT_ON:
            held += res[RES_HELD]
            fm, rm = melt_state(T, a, b, T_m, Lc)
            f_pk = max(f_pk, fm)
            rm_pk = max(rm_pk, rm)
        if t_front < 0.0 and y[Y_PHI] >= phi_mid:
            t_front = t
            t_end = t + t_obs
        lam_avg = _dot(lam, w)
        T_hi = value_range(T)[1]
        if ignited(T_of_H(T_hi, T_m, Lc) if MELT_ON else T_hi, lam_avg, T_cut, z):
            status = ST_IGNITED_LAM if lam_avg >= 0.5 else ST_IGNITED_TCUT
            t_ign = t
            xi_ign = y[Y_XI]
        # the predictive (Gustafsson) controller of meso_ddt.stepsize
        fac = accept_factor(err, h, h_old, err_old, n_steps <= 1)
        h_old = h
        err_old = max(err, 1e-10)
        h = h * fac
    scal = np.array([t, t_front, T_peak, t_peak, xi_peak, S_peak, phi_S, t_ign, xi_ign,
                     float(n_steps), float(n_rej), float(n_newt), h, f_pk, rm_pk, held])
    return status, scal, rec_b[:n_rec], rec_T[:n_rec], rec_L[:n_rec]


# march with melting on (meso_ddt.sphere.melt.melt_twin): the sphere's row holds H
march_melt = melt_twin(march, "march_melt", sphere_step=sphere_step_melt)
