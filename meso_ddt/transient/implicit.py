"""Implicit large-time-step bulk scheme (issue 13; DESIGN 3, 3.1):
``[run] scheme = "implicit"``.

The same Lagrangian finite-volume Godunov discretization in the mass
coordinate as :mod:`~meso_ddt.transient.stepper` (cell ``i`` of mass ``dm``,
kg m-2; faces ``j = 0..N``), written as a method of lines and integrated in
time by TR-BDF2 with the compaction relaxation (Eq. 2, and Eq. 3 for finite
``mu_tilde``) in the same Newton solve ("monolithic"), so that the step is
limited by the accuracy of the slow compaction wave, not by the solid sound
speed.

Semi-discrete system (Eq. 1 in the mass coordinate, ``P = phi P_s(rho_s)``,
``rho_s = 1/(phi V)``)::

    dV_i/dt   =  (u*_{i+1} - u*_i)/dm                               [m3 kg-1 s-1]
    du_i/dt   = -(P*_{i+1} - P*_i)/dm                               [m s-2]
    dE_i/dt   = -(P*u*_{i+1} - P*u*_i)/dm                           [W/kg]
    dphi_i/dt =  G = phi(1-phi)/mu_c (P_s - beta)                   (Eq. 2) [1/s]
    dpt_i/dt  =  H = max(f(phi) - pt, 0)/mu_tilde                   (Eq. 3) [1/s]
                 (equilibrium limit: pt = max(pt^n, f(phi)), H = f' G)
    dx_j/dt   =  u*_j

Face states ``(P*, u*)`` from the acoustic Riemann solver
(:func:`~meso_ddt.transient.riemann.acoustic_flux`) between the
reconstructed edge values ``P_i +- dP_i/2``, ``u_i +- du_i/2`` (limited
slopes, :func:`~meso_ddt.transient.muscl.slope_d`, mirror ghosts at the
piston and the wall as in the explicit scheme); impedances ``Z = rho c_s``
frozen at the start of each step (:func:`~meso_ddt.transient.hydro.cell_state`).
There is no Hancock predictor: the time integrator supplies the second
order in time. The piston and the wall are the half Riemann problems of
:mod:`~meso_ddt.transient.boundaries`.

Time integration: TR-BDF2 (``GAMMA = 2 - sqrt 2``; L-stable, stiffly
accurate, the method and stage fraction of the sphere and of the steady
solver), in Butcher form with ``D = GAMMA/2``, ``W = sqrt(2)/4``::

    Y1      = y^n + D h (F(y^n) + F(Y1))               trapezoid to t + GAMMA h
    y^{n+1} = y^n + h (W F(y^n) + W F(Y1) + D F(y^{n+1}))          BDF2 to t + h

``F(y^n)`` is the last stage of the previous step (FSAL, kept in ``fs``).
The conservative variables (``V, u, E``, faces ``x``) are updated from the
weighted stage fluxes, so mass, momentum and energy change only by the
boundary fluxes, to round-off, whatever the Newton tolerance; ``phi`` and
``pt`` take the stage values (stiffly accurate).

Newton (per stage ``Y = a + g F(Y)``, ``g = D h``): the unknowns are ``(V,
u, phi[, pt])`` per cell; ``E`` and ``x`` follow. With ``Z`` held fixed
over the step the face states are functions of the cell ``(P, u)`` only.
Per cell the compaction rows are eliminated::

    dphi = (-r_phi + g G_V dV)/(1 - g G_phi)   (= q + m dV)
    dP   = P_V dV + P_phi dphi = -S dV + P_phi q,
    S    = -(P_V + P_phi g G_V/(1 - g G_phi))   [Pa kg m-3]

(the frozen stiffness ``Z^2 = -P_V`` for small ``g``, the relaxed stiffness
of the equilibrium compaction curve for large ``g``), which leaves one 2x2
block system in ``(dP_i, du_i)``. The limited slopes are differentiated,
so a face state depends on cells ``j-2..j+1`` and the system is
block-pentadiagonal, solved by block LU; Newton converges quadratically
(about 2 increments per stage). First order (``run.order = 1``) gives a
block-tridiagonal system (block Thomas). With finite ``mu_tilde`` the
2x2 per-cell system (phi, pt) is eliminated the same way.

Material: the closure and the solid enter through :mod:`meso_ddt.material`
(the plug-ins' ``psi_eq``, ``dB``, ``psi_max`` and ``state``; ``e_cold`` and
``B`` through :func:`~meso_ddt.transient.relaxation.stored_energy`). At fixed
``V`` every closure has ``beta = rho B'(psi)`` (Eq. 6), so::

    dbeta/dphi = rho B''(psi) dpsi/dphi,  dbeta/dpt = -rho B''(psi),  dbeta/dV = -rho beta

Eq. 5 (W/kg), ``w = V [(P_s - beta) G + beta H]`` (both terms >= 0), is
integrated with the method's own weights at its stage states:
``de_step = h (W w^n + W w_1 + D w^{n+1})`` per cell (J/kg, ``q[DE_STEP]``),
and ``de_stage = D h (w^n + w_1)`` over ``[t, t + GAMMA h]`` (the sphere's
TR-BDF2 stage; scratch row ``R_DE1``). ``e_num`` gains ``Delta e_th -
de_step``, ``e_th = E - u^2/2 - e_cold - B``, so bulk and sphere energies
agree to round-off in every cell. ``sigma = (r_c/r_o)^3`` grows by Eq. 12,
``dsigma = rho_s de/P_Y``, over each stage with the stage's mean ``rho_s``
(its stage value in ``R_SIG1``, the step's start in ``R_SIG0``).

Step control: the embedded TR-BDF2 error estimate ``h (E1 F^n + E2 F_1 +
E3 F^{n+1})`` (third-order reference) of ``phi`` (absolute, ``atol_phi``)
and of the Eq. 5 integral (relative to ``h w_ref``, ``w_ref`` the largest
rate in the bed so far in the run, ``rtol_w``), predictive (Gustafsson)
controller as the steady solver. The step starts from the explicit CFL
step and its cap grows linearly to ``grow_multiple`` CFL steps over
``t_grow``. A ramp drive's corner ``t = t_ramp`` and ``t_stop`` are landed
on. A step is rejected (and ``h`` cut) if Newton fails or leaves the valid
range (h/4), the error norm is > 1, or the step creates energy (h/2): the
total-energy residual ``R = sum dm (Delta e_th - de_step)`` (piston work -
kinetic - stored - dissipated) below ``-eps_E`` times the energy the step
dissipated and exchanged between kinetic and stored forms. A step size
below 1e-6 CFL steps is a hard failure (``acc[ACC_NEWTON_FAIL]``, the cell
in ``acc[ACC_FAIL_CELL]``); :meth:`ImplicitBulk.check` raises
:class:`~meso_ddt.transient.stepper.SolverFailure`.

All kernels are serial (no prange) and cached.
"""
from __future__ import annotations

import math

import numpy as np

from .._numba import njit
from ..material import dB, psi_eq, psi_max, solid_state_of
from . import state as st
from .boundaries import piston_face, piston_velocity, wall_face
from .hydro import cell_state
from .muscl import slope_d
from .relaxation import stored_energy
from .riemann import acoustic_flux
from .state import (ACC_DISS, ACC_ENERGY_RES, ACC_ENERGY_RES_MIN, ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_H_MAX,
                    ACC_H_MIN, ACC_NEWTON_FAIL, ACC_NEWTON_MAX, ACC_NEWTON_SUM, ACC_PISTON_IMPULSE,
                    ACC_PISTON_WORK, ACC_REJECT_ENERGY, ACC_REJECT_ERR, ACC_REJECT_NEWTON, ACC_STAGES,
                    ACC_STEPS, ACC_WALL_IMPULSE, ACC_WALL_WORK, N_ACC_IMPLICIT, S_CFL, S_COMPACTION, S_DM,
                    S_DRIVE, S_EQUILIBRIUM, S_LIMITER, S_MU_C, S_MU_TILDE, S_ORDER, S_P_Y, S_T_RAMP,
                    S_U_WALL)
from .stepper import Bulk, SolverFailure

# ----------------------------------------------------------------------
# TR-BDF2 constants
SQRT2 = math.sqrt(2.0)
GAMMA = 2.0 - SQRT2               # stage time fraction
D_IMP = 1.0 - 1.0 / SQRT2         # implicit coefficient of both stages (= GAMMA/2)
W_EXP = SQRT2 / 4.0               # weight of F(y^n) and F(Y1) in the second stage
E1 = (SQRT2 - 1.0) / 3.0          # embedded error estimate h (E1 F^n + E2 F_1 + E3 F^{n+1})
E2 = -1.0 / 3.0
E3 = (2.0 - SQRT2) / 3.0

# controller state ``ctl`` (part of the restart state)
CTL_H, CTL_H_OLD, CTL_ERR_OLD, CTL_VALID, CTL_NACC, CTL_WMAX = range(6)
N_CTL = 6
# FSAL rows of ``fs`` (shape (N_FS, N + 1)): F(y^n) of the next step
FS_PF, FS_UF, FS_G, FS_H, FS_W = range(5)
N_FS = 5
# options ``opt`` (the [implicit] section of a run file, meso_ddt.transient.config.Implicit)
(OPT_RTOL_W, OPT_ATOL_PHI, OPT_H_MAX, OPT_T_GROW, OPT_GROW_MULT, OPT_CFL_MAX, OPT_TOL_U,
 OPT_TOL_PHI, OPT_MAX_IT, OPT_EPS_E, OPT_W_FLOOR, OPT_SLOPES) = range(12)
N_OPT = 12
DEFAULTS = {"rtol_w": 3e-3, "atol_phi": 3e-7, "h_max": 1e-6, "t_grow": 1e-6, "grow_multiple": 20.0,
            "cfl_max": math.inf, "tol_u": 1e-5, "tol_phi": 1e-9, "max_it": 8, "eps_E": 1e-3,
            "w_floor": 1e3, "slopes": 1.0}
OPT_NAMES = ("rtol_w", "atol_phi", "h_max", "t_grow", "grow_multiple", "cfl_max", "tol_u", "tol_phi",
             "max_it", "eps_E", "w_floor", "slopes")

N_RES = 8          # entries of the per-step report ``res`` of try_step (advance leaves the
                   # last step tried in the caller's array)
BRANCH_TOL = 1e-13  # phi: f(phi) >= pt^n - BRANCH_TOL is the equilibrium branch (eval_cells)
# step outcomes
ST_OK, ST_NEWTON, ST_ERR, ST_ENERGY = 0, 1, 2, 3


# ----------------------------------------------------------------------
# scratch rows of ``wk`` (shape (N_WK, N + 1); cell rows use [0, N))
(R_P, R_PV, R_PPHI, R_G, R_GPHI, R_GV, R_GPT, R_H, R_HPHI, R_HPT, R_W, R_PTV,
 R_DP, R_DU, R_PF, R_UF, R_FA, R_FB, R_FC, R_FE, R_Z,
 R_S, R_PC, R_M, R_Q, R_MT, R_QT, R_I00, R_I01, R_I10, R_I11, R_D0, R_D1,
 R_DV, R_DUU, R_DPHI, R_DPT,
 R_AV, R_AU, R_APHI, R_APT,
 R_V0, R_U0, R_E0, R_PHI0, R_PT0, R_XF0, R_ETH0,
 R_PF1, R_UF1, R_G1, R_H1, R_W1, R_G2, R_H2, R_ETH,
 R_SPM, R_SP0, R_SPP, R_SUM, R_SU0, R_SUP, R_RS1) = range(63)
R_MF = 63          # 16 rows: face Jacobian blocks M[j, kk, r, c] at R_MF + 4 kk + 2 r + c
R_LU = 79          # 14 rows: block LU of the pentadiagonal system
R_DE1 = 93         # Eq. 5 dissipation of the last accepted step's first stage (J/kg)
R_SIG0 = 94        # sigma at the start of the last accepted step
R_SIG1 = 95        # sigma at its first stage, t + GAMMA h
N_WK = 96


def scratch(n_cells):
    """Scratch array ``wk`` of :func:`advance` for n_cells cells."""
    return np.zeros((N_WK, n_cells + 1))


@njit(cache=True, error_model="numpy")
def eval_cells(V, phi, pt, wk, m, mu_c, mu_t, equilibrium, compaction):
    """Per cell at the iterate (V, phi, pt): P = phi P_s (Pa) and its
    partials P_V, P_phi; Eq. 2 rate G (1/s) and partials at fixed V (G_phi,
    G_V, G_pt); Eq. 3 rate H and partials; Eq. 5 rate w (W/kg); and
    (equilibrium) the no-load value pt = max(pt^n, f(phi)) in R_PTV (pt^n in
    R_PT0). The branch test is inclusive, with a few hundred ulps to spare:
    pt^n = f(phi) is the equilibrium branch (else beta f' drops out of
    dB/dphi and of Eq. 5, -13 % dissipation), also when pt^n came from a
    differently rounded f (a restart). Model ``m`` (:mod:`meso_ddt.material`).
    Returns False if a state is outside the valid range."""
    N = V.shape[0]
    imu = 1.0 / mu_c
    imt = 1.0 / mu_t
    ok = True
    for i in range(N):
        Vi = V[i]
        ph = phi[i]
        rho = 1.0 / Vi
        iph = 1.0 / ph
        rho_s = rho * iph
        P_s, c2 = solid_state_of(m, rho_s)
        c2r = c2 * rho_s
        wk[R_P, i] = ph * P_s
        wk[R_PV, i] = -c2r * rho * ph               # = -(rho c_s)^2
        wk[R_PPHI, i] = P_s - c2r
        if not compaction:
            wk[R_G, i] = 0.0
            wk[R_GPHI, i] = 0.0
            wk[R_GV, i] = 0.0
            wk[R_GPT, i] = 0.0
            wk[R_H, i] = 0.0
            wk[R_HPHI, i] = 0.0
            wk[R_HPT, i] = 0.0
            wk[R_W, i] = 0.0
            wk[R_PTV, i] = pt[i]
            if not (ph > 0.0 and ph < 1.0 and Vi > 0.0):
                ok = False
            continue
        pe, dpe = psi_eq(m, ph)
        f = ph - pe
        fp = 1.0 - dpe
        if equilibrium:
            ptn = wk[R_PT0, i]
            on = f >= ptn - BRANCH_TOL
            ptv = max(f, ptn)
            psi = pe if f >= ptn else ph - ptn
        else:
            on = f > pt[i]
            ptv = pt[i]
            psi = ph - ptv
        # beta = rho B'(psi) at fixed V (Eq. 6) and its partials
        if psi > 0.0:
            b1, b2 = dB(m, psi)
        else:
            b1 = 0.0
            b2 = 0.0
        beta = rho * b1
        b_phi = rho * b2
        b_pt = -rho * b2
        b_V = -rho * beta
        k = ph * (1.0 - ph) * imu
        G = k * (P_s - beta)
        if equilibrium:
            b_tot = b_phi + b_pt * fp if on else b_phi
            Gpt = 0.0
            H = fp * G if (on and G > 0.0) else 0.0
            Hphi = 0.0
            Hpt = 0.0
        else:
            b_tot = b_phi
            Gpt = -k * b_pt
            if on:
                H = (f - ptv) * imt
                Hphi = fp * imt
                Hpt = -imt
            else:
                H = 0.0
                Hphi = 0.0
                Hpt = 0.0
        wk[R_G, i] = G
        wk[R_GPHI, i] = (1.0 - 2.0 * ph) * imu * (P_s - beta) + k * (-c2r * iph - b_tot)
        wk[R_GV, i] = k * (-c2r * rho - b_V)
        wk[R_GPT, i] = Gpt
        wk[R_H, i] = H
        wk[R_HPHI, i] = Hphi
        wk[R_HPT, i] = Hpt
        wk[R_W, i] = Vi * ((P_s - beta) * G + beta * H)
        wk[R_PTV, i] = ptv
        if not (ph > 0.0 and ph < 1.0 and Vi > 0.0 and beta < math.inf and G == G):
            ok = False
    return ok


@njit(cache=True, error_model="numpy")
def eval_faces(u, wk, u_pist, u_wall, limiter, slopes):
    """Limited slopes (mirror ghosts at the piston and the wall, as the
    explicit scheme: P_0 and 2 u_pist - u_0, likewise at the wall) of P
    (R_P) and u, and the face states P* (Pa), u* (m/s) from the acoustic
    solver with the frozen impedances R_Z; the slopes' partials (rows
    R_SPM..R_SUP) for the Newton Jacobian. ``slopes`` 0 gives first order."""
    N = u.shape[0]
    P = wk[R_P]
    Z = wk[R_Z]
    dP = wk[R_DP]
    du = wk[R_DU]
    if slopes:
        for i in range(N):
            gl = 0.0
            gr = 0.0
            if i > 0:
                Pm, um = P[i - 1], u[i - 1]
            else:
                Pm, um = P[0], 2.0 * u_pist - u[0]
                gl = 1.0
            if i < N - 1:
                Pp, up = P[i + 1], u[i + 1]
            else:
                Pp, up = P[N - 1], 2.0 * u_wall - u[N - 1]
                gr = 1.0
            L, La, Lb = slope_d(P[i] - Pm, Pp - P[i], limiter)
            dP[i] = L
            wk[R_SPM, i] = -La if gl == 0.0 else 0.0
            wk[R_SP0, i] = La * (1.0 - gl) + Lb * (gr - 1.0)
            wk[R_SPP, i] = Lb if gr == 0.0 else 0.0
            L, La, Lb = slope_d(u[i] - um, up - u[i], limiter)
            du[i] = L
            wk[R_SUM, i] = -La if gl == 0.0 else 0.0
            wk[R_SU0, i] = La * (1.0 + gl) + Lb * (-gr - 1.0)
            wk[R_SUP, i] = Lb if gr == 0.0 else 0.0
    else:
        for i in range(N):
            dP[i] = 0.0
            du[i] = 0.0
            wk[R_SPM, i] = 0.0
            wk[R_SP0, i] = 0.0
            wk[R_SPP, i] = 0.0
            wk[R_SUM, i] = 0.0
            wk[R_SU0, i] = 0.0
            wk[R_SUP, i] = 0.0
    Pf = wk[R_PF]
    uf = wk[R_UF]
    for j in range(1, N):
        L = j - 1
        Pf[j], uf[j] = acoustic_flux(P[L] + 0.5 * dP[L], u[L] + 0.5 * du[L], Z[L],
                                     P[j] - 0.5 * dP[j], u[j] - 0.5 * du[j], Z[j])
    uf[0] = u_pist
    Pf[0] = piston_face(u_pist, P[0] - 0.5 * dP[0], u[0] - 0.5 * du[0], Z[0])
    k = N - 1
    uf[N] = u_wall
    Pf[N] = wall_face(u_wall, P[k] + 0.5 * dP[k], u[k] + 0.5 * du[k], Z[k])


@njit(cache=True)
def face_coefficients(wk, N):
    """Linearization of the face states in the cell increments (dP, du):
    ``[dP*; du*]_j = [[a, b], [c, e]] X_{j-1} + [[e, -b], [-c, a]] X_j``,
    ``a = Z_R/s, b = Z_L Z_R/s, c = 1/s, e = Z_L/s``, ``s = Z_L + Z_R``
    (acoustic solver, Z frozen); piston face (j = 0): dP* = dP_0 - Z_0 du_0,
    du* = 0; wall face (j = N): dP* = dP_{N-1} + Z_{N-1} du_{N-1}, du* = 0."""
    Z = wk[R_Z]
    for j in range(1, N):
        ZL, ZR = Z[j - 1], Z[j]
        s = ZL + ZR
        wk[R_FA, j] = ZR / s
        wk[R_FB, j] = ZL * ZR / s
        wk[R_FC, j] = 1.0 / s
        wk[R_FE, j] = ZL / s
    wk[R_FA, 0] = 0.0
    wk[R_FB, 0] = Z[0]
    wk[R_FC, 0] = 0.0
    wk[R_FE, 0] = 1.0
    wk[R_FA, N] = 1.0
    wk[R_FB, N] = Z[N - 1]
    wk[R_FC, N] = 0.0
    wk[R_FE, N] = 0.0


@njit(cache=True, error_model="numpy")
def eliminate_cells(V, u, phi, pt, g, dm, wk, equilibrium, compaction, tol_u, tol_phi):
    """Residuals of the stage ``Y = a + g F(Y)`` (a in R_AV, R_AU, R_APHI,
    R_APT) at the iterate in ``wk``, and the per-cell elimination of the
    compaction rows: ``dphi = q + m dV``, ``dpt = qt + mt dV``, so that
    ``dP = -S dV + pc`` with the relaxation-aware stiffness ``S`` (Pa kg m-3).
    Right-hand sides of the (dP, du) system in R_D0 (V row times S) and
    R_D1. Returns the largest residuals (max |r_u|, max Z |r_V| (m/s),
    max |r_phi|, max |r_pt|) for the convergence test, and the cell with
    the largest residual relative to its tolerance (``tol_u``, ``tol_phi``)."""
    N = V.shape[0]
    lam = g / dm
    Pf = wk[R_PF]
    uf = wk[R_UF]
    nu = 0.0
    nphi = 0.0
    npt = 0.0
    worst = 0.0
    i_worst = -1
    for i in range(N):
        rV = V[i] - wk[R_AV, i] - lam * (uf[i + 1] - uf[i])
        ru = u[i] - wk[R_AU, i] + lam * (Pf[i + 1] - Pf[i])
        a = max(abs(ru), wk[R_Z, i] * abs(rV))
        if not (a <= nu):
            nu = a
        m = 0.0
        q = 0.0
        mt = 0.0
        qt = 0.0
        rphi = 0.0
        rpt = 0.0
        if compaction:
            rphi = phi[i] - wk[R_APHI, i] - g * wk[R_G, i]
            if not (abs(rphi) <= nphi):
                nphi = abs(rphi)
            j11 = 1.0 - g * wk[R_GPHI, i]
            if equilibrium:
                m = g * wk[R_GV, i] / j11
                q = -rphi / j11
            else:
                rpt = pt[i] - wk[R_APT, i] - g * wk[R_H, i]
                if not (abs(rpt) <= npt):
                    npt = abs(rpt)
                j12 = -g * wk[R_GPT, i]
                j21 = -g * wk[R_HPHI, i]
                j22 = 1.0 - g * wk[R_HPT, i]
                det = j11 * j22 - j12 * j21
                gv = g * wk[R_GV, i]
                q = (-rphi * j22 + j12 * rpt) / det
                qt = (-j11 * rpt + j21 * rphi) / det
                m = gv * j22 / det
                mt = -j21 * gv / det
        S = -(wk[R_PV, i] + wk[R_PPHI, i] * m)
        wk[R_S, i] = S
        wk[R_PC, i] = wk[R_PPHI, i] * q
        wk[R_M, i] = m
        wk[R_Q, i] = q
        wk[R_MT, i] = mt
        wk[R_QT, i] = qt
        wk[R_D0, i] = -S * rV - wk[R_PC, i]
        wk[R_D1, i] = -ru
        rel = a / tol_u
        if compaction:
            rel = max(rel, abs(rphi) / tol_phi)
            if not equilibrium:
                rel = max(rel, abs(rpt) / tol_phi)
        if not (rel <= worst):
            worst = rel
            i_worst = i
    return nu, nphi, npt, i_worst


@njit(cache=True)
def _back_to_cells(wk, i, x0, x1):
    """(dP_i, du_i) -> dV, du, dphi, dpt of cell i."""
    dV = (wk[R_PC, i] - x0) / wk[R_S, i]
    wk[R_DV, i] = dV
    wk[R_DUU, i] = x1
    wk[R_DPHI, i] = wk[R_Q, i] + wk[R_M, i] * dV
    wk[R_DPT, i] = wk[R_QT, i] + wk[R_MT, i] * dV


@njit(cache=True, error_model="numpy")
def solve_tridiagonal(N, lam, wk):
    """First-order (no slopes) system: 2x2 block-tridiagonal in (dP_i, du_i),
    block Thomas. Cell rows: ``-dP_i - S_i lam (du*_{i+1} - du*_i)`` (the V
    row times S) and ``du_i + lam (dP*_{i+1} - dP*_i)``, with the face
    states linear in the cell increments (:func:`face_coefficients`).
    Returns False on a singular pivot."""
    fa = wk[R_FA]
    fb = wk[R_FB]
    fc = wk[R_FC]
    fe = wk[R_FE]
    c00 = 0.0
    c01 = 0.0
    c10 = 0.0
    c11 = 0.0
    for i in range(N):
        S = wk[R_S, i]
        sl = S * lam
        jl = i          # left face
        jr = i + 1      # right face
        b00 = -1.0 - sl * (fc[jr] + fc[jl])
        b01 = -sl * fe[jr] + sl * fa[jl]
        b10 = lam * (fa[jr] - fe[jl])
        b11 = 1.0 + lam * (fb[jr] + fb[jl])
        d0 = wk[R_D0, i]
        d1 = wk[R_D1, i]
        if i > 0:
            a00 = sl * fc[jl]
            a01 = sl * fe[jl]
            a10 = -lam * fa[jl]
            a11 = -lam * fb[jl]
            i00, i01, i10, i11 = wk[R_I00, i - 1], wk[R_I01, i - 1], wk[R_I10, i - 1], wk[R_I11, i - 1]
            w00 = a00 * i00 + a01 * i10
            w01 = a00 * i01 + a01 * i11
            w10 = a10 * i00 + a11 * i10
            w11 = a10 * i01 + a11 * i11
            b00 -= w00 * c00 + w01 * c10
            b01 -= w00 * c01 + w01 * c11
            b10 -= w10 * c00 + w11 * c10
            b11 -= w10 * c01 + w11 * c11
            d0 -= w00 * wk[R_D0, i - 1] + w01 * wk[R_D1, i - 1]
            d1 -= w10 * wk[R_D0, i - 1] + w11 * wk[R_D1, i - 1]
        det = b00 * b11 - b01 * b10
        if not (det != 0.0 and abs(det) < math.inf):
            return False
        wk[R_I00, i] = b11 / det
        wk[R_I01, i] = -b01 / det
        wk[R_I10, i] = -b10 / det
        wk[R_I11, i] = b00 / det
        wk[R_D0, i] = d0
        wk[R_D1, i] = d1
        c00 = sl * fc[jr]
        c01 = -sl * fa[jr]
        c10 = lam * fe[jr]
        c11 = -lam * fb[jr]
    x0 = 0.0
    x1 = 0.0
    for i in range(N - 1, -1, -1):
        d0 = wk[R_D0, i]
        d1 = wk[R_D1, i]
        if i < N - 1:
            sl = wk[R_S, i] * lam
            jr = i + 1
            d0 -= sl * fc[jr] * x0 - sl * fa[jr] * x1
            d1 -= lam * fe[jr] * x0 - lam * fb[jr] * x1
        x0 = wk[R_I00, i] * d0 + wk[R_I01, i] * d1
        x1 = wk[R_I10, i] * d0 + wk[R_I11, i] * d1
        _back_to_cells(wk, i, x0, x1)
    return True


@njit(cache=True)
def face_jacobian(N, wk):
    """Blocks ``M[j, kk]`` (2x2, rows dP*, du*; columns dP_k, du_k) of the
    face states of face j in the increments of cells ``k = j - 2 + kk``
    (kk = 0..3), with the slopes differentiated (rows R_SPM.. of
    :func:`eval_faces`): left edge ``Q_L = Q_{j-1} + dQ_{j-1}/2``, right
    edge ``Q_R = Q_j - dQ_j/2``, acoustic solver linear in (Q_L, Q_R)."""
    for j in range(N + 1):
        a, b, c, e = wk[R_FA, j], wk[R_FB, j], wk[R_FC, j], wk[R_FE, j]
        for kk in range(4):
            lLP = 0.0
            lLu = 0.0
            lRP = 0.0
            lRu = 0.0
            if j >= 1:
                i = j - 1
                if kk == 0:
                    lLP = 0.5 * wk[R_SPM, i]
                    lLu = 0.5 * wk[R_SUM, i]
                elif kk == 1:
                    lLP = 1.0 + 0.5 * wk[R_SP0, i]
                    lLu = 1.0 + 0.5 * wk[R_SU0, i]
                elif kk == 2:
                    lLP = 0.5 * wk[R_SPP, i]
                    lLu = 0.5 * wk[R_SUP, i]
            if j <= N - 1:
                if kk == 1:
                    lRP = -0.5 * wk[R_SPM, j]
                    lRu = -0.5 * wk[R_SUM, j]
                elif kk == 2:
                    lRP = 1.0 - 0.5 * wk[R_SP0, j]
                    lRu = 1.0 - 0.5 * wk[R_SU0, j]
                elif kk == 3:
                    lRP = -0.5 * wk[R_SPP, j]
                    lRu = -0.5 * wk[R_SUP, j]
            r = R_MF + 4 * kk
            wk[r, j] = a * lLP + e * lRP
            wk[r + 1, j] = b * (lLu - lRu)
            wk[r + 2, j] = c * (lLP - lRP)
            wk[r + 3, j] = e * lLu + a * lRu


@njit(cache=True, inline="always")
def _cell_block(wk, i, o, lam, N):
    """Block (offset o = k - i, -2..2) of cell i's rows in (dP_k, du_k):
    ``D delta_o0 + Q_i (M[i+1, o+1] - M[i, o+2])``, ``D = diag(-1, 1)``,
    ``Q_i = [[0, -S_i lam], [lam, 0]]``."""
    m00 = 0.0
    m01 = 0.0
    m10 = 0.0
    m11 = 0.0
    kr = o + 1
    if 0 <= kr <= 3:
        r = R_MF + 4 * kr
        m00 += wk[r, i + 1]
        m01 += wk[r + 1, i + 1]
        m10 += wk[r + 2, i + 1]
        m11 += wk[r + 3, i + 1]
    kl = o + 2
    if 0 <= kl <= 3:
        r = R_MF + 4 * kl
        m00 -= wk[r, i]
        m01 -= wk[r + 1, i]
        m10 -= wk[r + 2, i]
        m11 -= wk[r + 3, i]
    sl = wk[R_S, i] * lam
    b00 = -sl * m10
    b01 = -sl * m11
    b10 = lam * m00
    b11 = lam * m01
    if o == 0:
        b00 -= 1.0
        b11 += 1.0
    return b00, b01, b10, b11


@njit(cache=True, inline="always")
def _mm(a, b):
    return (a[0] * b[0] + a[1] * b[2], a[0] * b[1] + a[1] * b[3],
            a[2] * b[0] + a[3] * b[2], a[2] * b[1] + a[3] * b[3])


@njit(cache=True, inline="always")
def _ms(a, b):
    return a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]


@njit(cache=True, inline="always")
def _row(wk, k, i):
    return wk[k, i], wk[k + 1, i], wk[k + 2, i], wk[k + 3, i]


@njit(cache=True, inline="always")
def _put(wk, k, i, a):
    wk[k, i] = a[0]
    wk[k + 1, i] = a[1]
    wk[k + 2, i] = a[2]
    wk[k + 3, i] = a[3]


@njit(cache=True, error_model="numpy")
def solve_pentadiagonal(N, lam, wk):
    """Second-order system (slopes differentiated): 2x2 block-pentadiagonal
    in (dP_i, du_i) (a face state depends on cells j-2..j+1 through the
    slopes), block LU without pivoting: ``U_ii^-1`` at R_LU, ``U_i,i+1`` at
    R_LU + 4, ``U_i,i+2`` at R_LU + 8, the reduced right-hand side at
    R_LU + 12. Returns False on a singular pivot."""
    face_jacobian(N, wk)
    UI = R_LU
    U1 = R_LU + 4
    U2 = R_LU + 8
    RH = R_LU + 12
    for i in range(N):
        A1 = _cell_block(wk, i, -1, lam, N)
        B = _cell_block(wk, i, 0, lam, N)
        C1 = _cell_block(wk, i, 1, lam, N) if i + 1 < N else (0.0, 0.0, 0.0, 0.0)
        C2 = _cell_block(wk, i, 2, lam, N) if i + 2 < N else (0.0, 0.0, 0.0, 0.0)
        r0 = wk[R_D0, i]
        r1 = wk[R_D1, i]
        if i >= 2:
            A2 = _cell_block(wk, i, -2, lam, N)
            L = _mm(A2, _row(wk, UI, i - 2))
            A1 = _ms(A1, _mm(L, _row(wk, U1, i - 2)))
            B = _ms(B, _mm(L, _row(wk, U2, i - 2)))
            r0 -= L[0] * wk[RH, i - 2] + L[1] * wk[RH + 1, i - 2]
            r1 -= L[2] * wk[RH, i - 2] + L[3] * wk[RH + 1, i - 2]
        if i >= 1:
            L = _mm(A1, _row(wk, UI, i - 1))
            B = _ms(B, _mm(L, _row(wk, U1, i - 1)))
            C1 = _ms(C1, _mm(L, _row(wk, U2, i - 1)))
            r0 -= L[0] * wk[RH, i - 1] + L[1] * wk[RH + 1, i - 1]
            r1 -= L[2] * wk[RH, i - 1] + L[3] * wk[RH + 1, i - 1]
        det = B[0] * B[3] - B[1] * B[2]
        if not (det != 0.0 and abs(det) < math.inf):
            return False
        _put(wk, UI, i, (B[3] / det, -B[1] / det, -B[2] / det, B[0] / det))
        _put(wk, U1, i, C1)
        _put(wk, U2, i, C2)
        wk[RH, i] = r0
        wk[RH + 1, i] = r1
    x0 = 0.0       # X_{i+1}
    x1 = 0.0
    y0 = 0.0       # X_{i+2}
    y1 = 0.0
    for i in range(N - 1, -1, -1):
        r0 = wk[RH, i] - (wk[U1, i] * x0 + wk[U1 + 1, i] * x1) - (wk[U2, i] * y0 + wk[U2 + 1, i] * y1)
        r1 = wk[RH + 1, i] - (wk[U1 + 2, i] * x0 + wk[U1 + 3, i] * x1) - (wk[U2 + 2, i] * y0 + wk[U2 + 3, i] * y1)
        z0 = wk[UI, i] * r0 + wk[UI + 1, i] * r1
        z1 = wk[UI + 2, i] * r0 + wk[UI + 3, i] * r1
        _back_to_cells(wk, i, z0, z1)
        y0, y1 = x0, x1
        x0, x1 = z0, z1
    return True


@njit(cache=True, error_model="numpy")
def newton_increment(N, lam, wk, penta):
    """The (dP, du) system of one Newton increment after
    :func:`eliminate_cells` -- pentadiagonal with the slopes differentiated
    (``penta``) or tridiagonal (first order) -- and back substitution to
    (dV, du, dphi, dpt) in R_DV, R_DUU, R_DPHI, R_DPT. Returns False on a
    singular pivot."""
    if penta:
        return solve_pentadiagonal(N, lam, wk)
    return solve_tridiagonal(N, lam, wk)


@njit(cache=True)
def _apply(V, u, phi, pt, wk, m, equilibrium):
    """Add the Newton increment, halving it (up to 30 times) until V > 0,
    0 < phi < 1 and (finite mu_tilde) 0 < pt, phi - pt < psi_max.
    Returns (ok, max |du| (m/s), max |dphi|, max |dpt|)."""
    N = V.shape[0]
    pmax = psi_max(m)
    s = 1.0
    good = False
    for _ in range(31):
        good = True
        for i in range(N):
            Vn = V[i] + s * wk[R_DV, i]
            pn = phi[i] + s * wk[R_DPHI, i]
            if not (Vn > 0.0 and pn > 0.0 and pn < 1.0):
                good = False
                break
            if not equilibrium:
                qn = pt[i] + s * wk[R_DPT, i]
                if not (qn > 0.0 and pn - qn < pmax):
                    good = False
                    break
        if good:
            break
        s *= 0.5
    if not good:
        return False, 0.0, 0.0, 0.0
    mu = 0.0
    mp = 0.0
    mq = 0.0
    for i in range(N):
        a = s * wk[R_DV, i]
        V[i] += a
        b = s * wk[R_DUU, i]
        u[i] += b
        c = s * wk[R_DPHI, i]
        phi[i] += c
        mu = max(mu, abs(b))
        mp = max(mp, abs(c))
        if not equilibrium:
            d = s * wk[R_DPT, i]
            pt[i] += d
            mq = max(mq, abs(d))
    if s < 1.0:
        mu = math.inf      # a damped step is never the last one
    return True, mu, mp, mq


@njit(cache=True)
def solve_stage(V, u, phi, pt, g, dm, wk, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes,
                u_pist, u_wall, max_it, tol_u, tol_phi):
    """Newton solve of the stage ``Y = a + g F(Y)`` (``a`` in R_AV.., g in s),
    from the guess in (V, u, phi, pt), which receive the solution; the
    piston moves at ``u_pist`` (m/s) at the stage's time. Converged when
    the residual at an iterate has max |r_u|, max Z |r_V| <= tol_u (m/s) and
    max |r_phi|, |r_pt| <= tol_phi (about the size of the increment that
    would follow: the Newton matrix ``I - g J`` of this dissipative system
    does not amplify); the face and cell values of ``wk`` (R_PF, R_UF, R_G,
    R_H, R_W, R_PTV) are then those of the solution (its F, FSAL). Returns
    (increments taken, or -1: no convergence in max_it increments or an
    invalid state; the cell with the largest residual, -1 if unknown)."""
    N = V.shape[0]
    lam = g / dm
    worst = -1
    for it in range(max_it + 1):
        if not eval_cells(V, phi, pt, wk, m, mu_c, mu_t, equilibrium, compaction):
            return -1, worst
        eval_faces(u, wk, u_pist, u_wall, limiter, slopes)
        nu, nphi, npt, worst = eliminate_cells(V, u, phi, pt, g, dm, wk, equilibrium, compaction, tol_u,
                                               tol_phi)
        if nu <= tol_u and nphi <= tol_phi and npt <= tol_phi:
            if equilibrium:
                for i in range(N):
                    pt[i] = wk[R_PTV, i]
            return it, -1
        if it == max_it:
            return -1, worst
        if not newton_increment(N, lam, wk, slopes != 0.0):
            return -1, worst
        ok, _, _, _ = _apply(V, u, phi, pt, wk, m, equilibrium)
        if not ok:
            return -1, worst
    return -1, worst


@njit(cache=True)
def frozen_impedance(V, phi, wk, m):
    """Z = rho c_s (kg m-2 s-1) per cell into R_Z (and P into R_P), the
    explicit scheme's :func:`~meso_ddt.transient.hydro.cell_state`; returns max Z."""
    N = V.shape[0]
    return cell_state(V, phi, m, wk[R_P, :N], wk[R_Z, :N])


@njit(cache=True)
def thermal_energy(V, u, E, phi, pt, m, out):
    """e_th = E - u^2/2 - e_cold(rho_s) - B(phi - pt) (J/kg) per cell."""
    for i in range(V.shape[0]):
        out[i] = E[i] - 0.5 * u[i] * u[i] - stored_energy(m, V[i], phi[i], pt[i])


@njit(cache=True)
def store_fsal(fs, wk, r_g, r_h):
    """Keep the last stage's rates as the next step's F(y^n) (FSAL): the
    face states and the Eq. 5 rate from their scratch rows, the Eq. 2 and
    Eq. 3 rates from rows ``r_g``, ``r_h``."""
    N = fs.shape[1] - 1
    for j in range(N + 1):
        fs[FS_PF, j] = wk[R_PF, j]
        fs[FS_UF, j] = wk[R_UF, j]
    for i in range(N):
        fs[FS_G, i] = wk[r_g, i]
        fs[FS_H, i] = wk[r_h, i]
        fs[FS_W, i] = wk[R_W, i]


@njit(cache=True)
def init_fsal(V, u, phi, pt, fs, t, wk, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes, s, tab,
              u_wall):
    """F(y) at the state (t, V, u, phi, pt) into ``fs`` (faces P*, u*; cells
    G, H, w), for the first step (or a restart without FSAL rows).
    Equilibrium: the branch test at pt = f(phi) is inclusive."""
    N = V.shape[0]
    frozen_impedance(V, phi, wk, m)
    for i in range(N):
        wk[R_PT0, i] = pt[i]
    eval_cells(V, phi, pt, wk, m, mu_c, mu_t, equilibrium, compaction)
    eval_faces(u, wk, piston_velocity(t, s, tab), u_wall, limiter, slopes)
    store_fsal(fs, wk, R_G, R_H)


@njit(cache=True)
def _restore(V, u, E, phi, pt, xf, wk):
    N = V.shape[0]
    for i in range(N):
        V[i] = wk[R_V0, i]
        u[i] = wk[R_U0, i]
        E[i] = wk[R_E0, i]
        phi[i] = wk[R_PHI0, i]
        pt[i] = wk[R_PT0, i]
    for j in range(N + 1):
        xf[j] = wk[R_XF0, j]


@njit(cache=True, error_model="numpy")
def try_step(V, u, E, phi, pt, xf, fs, de_step, eth, t, h, dm, wk, m, mu_c, mu_t, equilibrium,
             compaction, limiter, slopes, s, tab, u_wall, opt, w_run, res):
    """One TR-BDF2 step of length h (s) from t with R_Z (frozen impedances)
    and the face coefficients already in ``wk``. On success the state holds
    y^{n+1}, ``de_step`` and ``wk[R_DE1]`` the Eq. 5 dissipation of the step and
    of its first stage (J/kg), ``eth`` the new thermal energy (``w_run``: the
    largest Eq. 5 rate of the run so far, W/kg, a floor of w_ref), and
    ``wk`` rows R_PF/R_UF/R_G2/R_H2/R_W the new F (for ``fs``). Otherwise
    the state is restored. ``res`` receives [error norm, energy residual
    R (J/m2), step dissipation (J/m2), Newton increments stage 1, stage 2,
    w_ref (W/kg), the cell that sets the error norm (i for phi, -2 - i for
    the Eq. 5 integral), energy exchanged between kinetic and stored forms
    (J/m2)]. A step "creates energy" if R < -eps_E (dissipated +
    exchanged): a standing acoustic wave exchanges energy with no
    dissipation, and its time-integration error is not an Eq. 5 error. Returns ST_OK, ST_NEWTON, ST_ERR or ST_ENERGY."""
    N = V.shape[0]
    g = D_IMP * h
    lam = g / dm
    max_it = int(opt[OPT_MAX_IT])
    pmax = psi_max(m)
    tol_u = opt[OPT_TOL_U]
    tol_phi = opt[OPT_TOL_PHI]
    for i in range(N):
        wk[R_V0, i] = V[i]
        wk[R_U0, i] = u[i]
        wk[R_E0, i] = E[i]
        wk[R_PHI0, i] = phi[i]
        wk[R_PT0, i] = pt[i]
        wk[R_ETH0, i] = eth[i]
    for j in range(N + 1):
        wk[R_XF0, j] = xf[j]
    Pfn = fs[FS_PF]
    ufn = fs[FS_UF]
    # ---- stage 1: trapezoid to t + GAMMA h
    for i in range(N):
        dV = lam * (ufn[i + 1] - ufn[i])
        du = -lam * (Pfn[i + 1] - Pfn[i])
        wk[R_AV, i] = V[i] + dV
        wk[R_AU, i] = u[i] + du
        wk[R_APHI, i] = phi[i] + g * fs[FS_G, i]
        wk[R_APT, i] = pt[i] + g * fs[FS_H, i]
        # guess: explicit Euler over GAMMA h
        V[i] += 2.0 * dV
        u[i] += 2.0 * du
        pg = phi[i] + 2.0 * g * fs[FS_G, i]
        if pg > 0.0 and pg < 1.0:
            phi[i] = pg
        if not equilibrium:
            qg = pt[i] + 2.0 * g * fs[FS_H, i]
            if qg > 0.0 and phi[i] - qg < pmax:
                pt[i] = qg
        if not (V[i] > 0.0):
            V[i] = wk[R_V0, i]
    u_pist = piston_velocity(t + GAMMA * h, s, tab)
    it1, bad = solve_stage(V, u, phi, pt, g, dm, wk, m, mu_c, mu_t, equilibrium, compaction, limiter,
                           slopes, u_pist, u_wall, max_it, tol_u, tol_phi)
    res[3] = it1
    if it1 < 0:
        res[6] = bad
        _restore(V, u, E, phi, pt, xf, wk)
        return ST_NEWTON
    for j in range(N + 1):
        wk[R_PF1, j] = wk[R_PF, j]
        wk[R_UF1, j] = wk[R_UF, j]
    for i in range(N):
        # stage rates from the stage relation (no amplification of Newton errors)
        wk[R_G1, i] = (phi[i] - wk[R_APHI, i]) / g
        wk[R_H1, i] = (pt[i] - wk[R_APT, i]) / g if not equilibrium else 0.0
        wk[R_W1, i] = wk[R_W, i]
        wk[R_RS1, i] = 1.0 / (phi[i] * V[i])
    # ---- stage 2: BDF2 to t + h
    c = W_EXP * h / dm
    for i in range(N):
        dVn = ufn[i + 1] - ufn[i]
        dV1 = wk[R_UF1, i + 1] - wk[R_UF1, i]
        dun = -(Pfn[i + 1] - Pfn[i])
        du1 = -(wk[R_PF1, i + 1] - wk[R_PF1, i])
        wk[R_AV, i] = wk[R_V0, i] + c * (dVn + dV1)
        wk[R_AU, i] = wk[R_U0, i] + c * (dun + du1)
        wk[R_APHI, i] = wk[R_PHI0, i] + W_EXP * h * (fs[FS_G, i] + wk[R_G1, i])
        wk[R_APT, i] = wk[R_PT0, i] + W_EXP * h * (fs[FS_H, i] + wk[R_H1, i])
        # guess: the stage-1 rates held to t + h
        V[i] = wk[R_AV, i] + lam * dV1
        u[i] = wk[R_AU, i] + lam * du1
        pg = wk[R_APHI, i] + g * wk[R_G1, i]
        if pg > 0.0 and pg < 1.0:
            phi[i] = pg
        if not equilibrium:
            qg = wk[R_APT, i] + g * wk[R_H1, i]
            if qg > 0.0 and phi[i] - qg < pmax:
                pt[i] = qg
        if not (V[i] > 0.0):
            V[i] = wk[R_V0, i]
    # pt^n of the equilibrium branch test is the step's start value
    u_pist = piston_velocity(t + h, s, tab)
    it2, bad = solve_stage(V, u, phi, pt, g, dm, wk, m, mu_c, mu_t, equilibrium, compaction, limiter,
                           slopes, u_pist, u_wall, max_it, tol_u, tol_phi)
    res[4] = it2
    if it2 < 0:
        res[6] = bad
        _restore(V, u, E, phi, pt, xf, wk)
        return ST_NEWTON
    for i in range(N):
        wk[R_G2, i] = (phi[i] - wk[R_APHI, i]) / g
        wk[R_H2, i] = (pt[i] - wk[R_APT, i]) / g if not equilibrium else wk[R_H, i]
    # ---- error estimate (phi absolute, Eq. 5 integral relative to h w_ref)
    w_ref = max(opt[OPT_W_FLOOR], w_run)
    for i in range(N):
        w_ref = max(w_ref, fs[FS_W, i], wk[R_W1, i], wk[R_W, i])
    err = 0.0
    iatol = h / opt[OPT_ATOL_PHI]
    irw = 1.0 / (opt[OPT_RTOL_W] * w_ref)
    i_err = -1
    for i in range(N):
        ep_ = abs((E1 * fs[FS_G, i] + E2 * wk[R_G1, i] + E3 * wk[R_G2, i]) * iatol)
        ew = abs((E1 * fs[FS_W, i] + E2 * wk[R_W1, i] + E3 * wk[R_W, i]) * irw)
        e = max(ep_, ew)
        if not (e <= err):
            err = e
            i_err = i if ep_ >= ew else -2 - i
    res[6] = i_err
    if not (err < 1e300):
        err = math.inf
    res[0] = err
    res[5] = w_ref
    # ---- conservative update from the weighted stage fluxes (face sums in
    # rows no longer needed in this step: slopes R_DP, R_DU, R_SPM)
    Uw = wk[R_DP]
    Pw = wk[R_DU]
    PUw = wk[R_SPM]
    Pf2 = wk[R_PF]
    uf2 = wk[R_UF]
    for j in range(N + 1):
        Uw[j] = W_EXP * (ufn[j] + wk[R_UF1, j]) + D_IMP * uf2[j]
        Pw[j] = W_EXP * (Pfn[j] + wk[R_PF1, j]) + D_IMP * Pf2[j]
        PUw[j] = W_EXP * (Pfn[j] * ufn[j] + wk[R_PF1, j] * wk[R_UF1, j]) + D_IMP * Pf2[j] * uf2[j]
        xf[j] = wk[R_XF0, j] + h * Uw[j]
    hm = h / dm
    for i in range(N):
        V[i] = wk[R_V0, i] + hm * (Uw[i + 1] - Uw[i])
        u[i] = wk[R_U0, i] - hm * (Pw[i + 1] - Pw[i])
        E[i] = wk[R_E0, i] - hm * (PUw[i + 1] - PUw[i])
    # ---- Eq. 5 quadrature and the energy residual
    thermal_energy(V, u, E, phi, pt, m, eth)
    R = 0.0
    Dsum = 0.0
    Xsum = 0.0
    for i in range(N):
        d = h * (W_EXP * (fs[FS_W, i] + wk[R_W1, i]) + D_IMP * wk[R_W, i])
        de_step[i] = d
        wk[R_DE1, i] = g * (fs[FS_W, i] + wk[R_W1, i])
        R += eth[i] - wk[R_ETH0, i] - d
        Dsum += d
        # energy exchanged between kinetic and stored (e_cold + B) forms
        k0 = 0.5 * wk[R_U0, i] * wk[R_U0, i]
        k1 = 0.5 * u[i] * u[i]
        Xsum += abs(k1 - k0) + abs((E[i] - k1 - eth[i]) - (wk[R_E0, i] - k0 - wk[R_ETH0, i]))
    res[1] = R * dm
    res[2] = Dsum * dm
    res[7] = Xsum * dm
    outcome = ST_OK
    if not (err <= 1.0):
        outcome = ST_ERR
    elif R < -opt[OPT_EPS_E] * (Dsum + Xsum):
        outcome = ST_ENERGY
    if outcome != ST_OK:
        _restore(V, u, E, phi, pt, xf, wk)
        for i in range(N):
            eth[i] = wk[R_ETH0, i]
    return outcome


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
def advance(q, xf, fs, ctl, acc, wk, res, t, t_stop, max_steps, s, tab, m, opt):
    """Adaptive implicit steps of the bulk state ``q`` and faces ``xf``
    (rows and settings ``s`` of :mod:`~meso_ddt.transient.state`; ``tab``
    the drive table, ``m`` the model) from t (s) toward t_stop, at most
    max_steps accepted steps, or until a hard failure (the step size falls
    below 1e-6 CFL steps: acc[ACC_NEWTON_FAIL] += 1, the first failure's
    cell and time in acc[ACC_FAIL_CELL], acc[ACC_FAIL_TIME]; the call
    returns with the last accepted state). Per accepted step:
    ``q[DE_STEP]`` (Eq. 5 dissipation of the step, J/kg), ``wk[R_DE1]``
    (of its first stage, [t, t + GAMMA h]), ``q[E_DISS] += de_step``,
    ``q[E_NUM] += Delta e_th - de_step``, ``q[SIGMA]`` by Eq. 12 (start and
    stage values in ``wk[R_SIG0]``, ``wk[R_SIG1]``), ``acc`` (boundary
    impulse and work, Newton statistics, rejections, energy residual;
    ``ACC_*``, length N_ACC_IMPLICIT). ``fs``/``ctl`` carry F(y^n) and the
    controller between calls (restart state); ``wk`` is scratch
    (:func:`scratch`; after an accepted step its row R_RS1 holds rho_s at
    the first stage); ``res`` (N_RES) receives the report of the last step
    tried (:func:`try_step`). Returns (t, accepted steps, last h)."""
    N = xf.shape[0] - 1
    V, u, E = q[st.V, :N], q[st.U, :N], q[st.E, :N]
    phi, pt = q[st.PHI, :N], q[st.PHI_TILDE, :N]
    e_diss, e_num, de_step, sig = q[st.E_DISS, :N], q[st.E_NUM, :N], q[st.DE_STEP, :N], q[st.SIGMA, :N]
    dm = s[S_DM]
    cfl = s[S_CFL]
    limiter = int(s[S_LIMITER])
    drive = int(s[S_DRIVE])
    t_ramp = s[S_T_RAMP]
    u_wall = s[S_U_WALL]
    mu_c = s[S_MU_C]
    mu_t = s[S_MU_TILDE]
    equilibrium = s[S_EQUILIBRIUM] != 0.0
    compaction = s[S_COMPACTION] != 0.0
    P_Y = s[S_P_Y]
    slopes = opt[OPT_SLOPES] if s[S_ORDER] >= 2.0 else 0.0
    eth = wk[R_ETH, :N]
    thermal_energy(V, u, E, phi, pt, m, eth)
    if ctl[CTL_VALID] == 0.0:
        init_fsal(V, u, phi, pt, fs, t, wk, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes, s, tab,
                  u_wall)
        zmax = frozen_impedance(V, phi, wk, m)
        ctl[CTL_H] = cfl * dm / zmax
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
        h, last, cut = _cap(h_prop, t, h_cfl, drive, t_ramp, t_stop, opt)
        res[6] = -1.0
        outcome = try_step(V, u, E, phi, pt, xf, fs, de_step, eth, t, h, dm, wk, m, mu_c, mu_t, equilibrium,
                           compaction, limiter, slopes, s, tab, u_wall, opt, ctl[CTL_WMAX], res)
        acc[ACC_STAGES] += 2
        if outcome != ST_OK:
            if outcome == ST_NEWTON:
                acc[ACC_REJECT_NEWTON] += 1
                ctl[CTL_H] = 0.25 * h
            elif outcome == ST_ERR:
                acc[ACC_REJECT_ERR] += 1
                e = res[0]
                ctl[CTL_H] = h * (0.2 if not (e < math.inf) else max(0.2, 0.9 * e ** (-1.0 / 3.0)))
            else:
                acc[ACC_REJECT_ENERGY] += 1
                ctl[CTL_H] = 0.5 * h
            if ctl[CTL_H] < 1e-6 * h_cfl:
                # hard failure: the caller stops the run
                if acc[ACC_NEWTON_FAIL] == 0.0:
                    c = res[6]
                    acc[ACC_FAIL_CELL] = c if c >= -1.0 else -2.0 - c
                    acc[ACC_FAIL_TIME] = t
                acc[ACC_NEWTON_FAIL] += 1
                break
            continue
        # accepted: boundary impulse and work with the stage weights
        for j in (0, N):
            Pw = h * (W_EXP * fs[FS_PF, j] + W_EXP * wk[R_PF1, j] + D_IMP * wk[R_PF, j])
            Ww = h * (W_EXP * fs[FS_PF, j] * fs[FS_UF, j] + W_EXP * wk[R_PF1, j] * wk[R_UF1, j]
                      + D_IMP * wk[R_PF, j] * wk[R_UF, j])
            if j == 0:
                acc[ACC_PISTON_IMPULSE] += Pw
                acc[ACC_PISTON_WORK] += Ww
            else:
                acc[ACC_WALL_IMPULSE] += Pw
                acc[ACC_WALL_WORK] += Ww
        store_fsal(fs, wk, R_G2, R_H2)
        for i in range(N):
            e_diss[i] += de_step[i]
            e_num[i] += (eth[i] - wk[R_ETH0, i]) - de_step[i]
            # Eq. 12 over each stage with the stage's mean rho_s
            rs0 = 1.0 / (wk[R_PHI0, i] * wk[R_V0, i])
            rs1 = wk[R_RS1, i]
            rs2 = 1.0 / (phi[i] * V[i])
            d1 = wk[R_DE1, i]
            s0 = sig[i]
            s1 = s0 + 0.5 * (rs0 + rs1) * d1 / P_Y
            wk[R_SIG0, i] = s0
            wk[R_SIG1, i] = s1
            sig[i] = s1 + 0.5 * (rs1 + rs2) * (de_step[i] - d1) / P_Y
        t = t_stop if last else t + h
        steps += 1
        acc[ACC_STEPS] += 1
        acc[ACC_ENERGY_RES] += res[1]
        acc[ACC_DISS] += res[2]
        if res[2] + res[7] > 0.0:
            acc[ACC_ENERGY_RES_MIN] = min(acc[ACC_ENERGY_RES_MIN], res[1] / (res[2] + res[7]))
        it = max(res[3], res[4])
        acc[ACC_NEWTON_MAX] = max(acc[ACC_NEWTON_MAX], it)
        acc[ACC_NEWTON_SUM] += res[3] + res[4]
        acc[ACC_H_MIN] = h if acc[ACC_H_MIN] == 0.0 else min(acc[ACC_H_MIN], h)
        acc[ACC_H_MAX] = max(acc[ACC_H_MAX], h)
        ctl[CTL_WMAX] = max(ctl[CTL_WMAX], res[5])
        # predictive (Gustafsson) controller, exponent 1/3 (third-order estimate)
        e = max(res[0], 1e-10)
        fac = 0.9 * e ** (-1.0 / 3.0)
        if ctl[CTL_NACC] > 0:
            fac = min(fac, 0.9 * e ** (-1.0 / 3.0) * (h / ctl[CTL_H_OLD]) * (ctl[CTL_ERR_OLD] / e) ** (1.0 / 3.0))
        fac = min(5.0, max(0.2, fac))
        ctl[CTL_NACC] += 1
        ctl[CTL_H_OLD] = h
        ctl[CTL_ERR_OLD] = e
        if cut and h < h_prop and fac >= 1.0:
            ctl[CTL_H] = h_prop        # a landing step does not shrink the next one
        else:
            ctl[CTL_H] = h * fac
    return t, steps, h


# ----------------------------------------------------------------------
def make_opt(**options) -> np.ndarray:
    """Option vector ``opt`` of :func:`advance` from keyword options
    (defaults :data:`DEFAULTS`): rtol_w (Eq. 5 integral per step relative to
    h w_ref), atol_phi (phi per step), h_max (s), t_grow (s), grow_multiple,
    cfl_max (cap in CFL steps; None or inf: none), tol_u (m/s), tol_phi
    (Newton), max_it (Newton increments per stage), eps_E (energy-creation
    rejection threshold, relative to the step's dissipated and exchanged
    energy), w_floor (W/kg, floor of w_ref), slopes (1 second order, 0
    first; ``run.order = 1`` gives 0 whatever this says)."""
    unknown = set(options) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"unknown implicit-scheme options: {sorted(unknown)}; allowed: {OPT_NAMES}")
    d = dict(DEFAULTS, **{k: v for k, v in options.items() if v is not None})
    return np.array([float(d[k]) for k in OPT_NAMES])


class ImplicitBulk(Bulk):
    """The bulk of a tube run advanced by the implicit scheme: the state,
    settings and diagnostics of :class:`~meso_ddt.transient.stepper.Bulk`
    (``q`` rows as attributes, ``x_f``, ``s``, ``tab``, ``model``, ``t``,
    ``steps``), with ``acc`` of length N_ACC_IMPLICIT, plus ``fs``/``ctl``
    (FSAL rates and controller: restart state), ``opt`` (:func:`make_opt`)
    and the scratch ``wk``, ``res``. ``de_stage`` (J/kg) is the Eq. 5
    dissipation of the last step's first stage, ``[t, t + GAMMA h]``."""

    scheme = "implicit"
    CHUNK = 1      # accepted steps per advance() call of a run loop (front samples)

    def __init__(self, q, x_f, s, model, tab=None, options=None):
        super().__init__(q, x_f, s, model, tab)
        n = self.n
        self.acc = np.zeros(N_ACC_IMPLICIT)
        self.acc[ACC_FAIL_CELL] = -1.0
        self.opt = make_opt(**(options or {}))
        self.fs = np.zeros((N_FS, n + 1))
        self.ctl = np.zeros(N_CTL)
        self.wk = scratch(n)
        self.res = np.zeros(N_RES)
        del self.w, self.rec          # the explicit scheme's scratch

    @classmethod
    def from_bulk(cls, b, options=None):
        """An ImplicitBulk with the state, settings and model of a Bulk ``b``."""
        return cls(b.q[:, : b.n], b.x_f, b.s, b.model, b.tab, options)

    def advance(self, t_stop, max_steps=10 ** 9):
        """Advance to ``t_stop`` (s) or by ``max_steps`` accepted steps;
        returns the accepted steps taken. Raises SolverFailure if the step
        size collapses (Newton or the error test failing far below the CFL
        step)."""
        t, n, _ = advance(self.q, self.x_f, self.fs, self.ctl, self.acc, self.wk, self.res, self.t,
                          float(t_stop), int(max_steps), self.s, self.tab, self.model.m, self.opt)
        self.t = t
        self.steps += n
        self.check()
        return n

    def check(self):
        """Raise :class:`SolverFailure` after a hard failure of the implicit step."""
        a = self.acc
        if a[ACC_NEWTON_FAIL] > 0:
            raise SolverFailure(
                f"implicit bulk step: the step size collapsed (below 1e-6 CFL steps) at "
                f"t = {a[ACC_FAIL_TIME]:.6e} s, step {self.steps}, worst cell {int(a[ACC_FAIL_CELL])} "
                f"({int(a[ACC_REJECT_NEWTON])} Newton, {int(a[ACC_REJECT_ERR])} error and "
                f"{int(a[ACC_REJECT_ENERGY])} energy rejections so far)")

    @property
    def de_stage(self):
        """Eq. 5 dissipation (J/kg) of the last accepted step's first stage."""
        return self.wk[R_DE1, : self.n]

    @property
    def rho_s_stage(self):
        """Solid density (kg/m3) at the first stage (t + GAMMA h) of the last
        accepted step."""
        return self.wk[R_RS1, : self.n].copy()

    def energy_residual(self):
        """Total-energy residual over the run relative to the dissipated
        energy: (piston work - wall work - kinetic - stored - Eq. 5)/Eq. 5,
        i.e. sum dm e_num / sum dm e_diss (the numerical dissipation and
        quadrature error; stored = e_cold + B)."""
        d = float(np.sum(self.e_diss))
        return float(np.sum(self.e_num)) / d if d > 0 else 0.0

    def stats(self) -> dict:
        """Step statistics of the run so far (summary entries)."""
        a = self.acc
        return {"implicit_steps": int(a[ACC_STEPS]),
                "newton_per_stage": float(a[ACC_NEWTON_SUM] / max(2 * a[ACC_STEPS], 1)),
                "reject_error": int(a[ACC_REJECT_ERR]), "reject_energy": int(a[ACC_REJECT_ENERGY]),
                "reject_newton": int(a[ACC_REJECT_NEWTON]), "h_min": float(a[ACC_H_MIN]),
                "h_max": float(a[ACC_H_MAX]), "energy_residual": self.energy_residual(),
                "energy_residual_min_step": float(a[ACC_ENERGY_RES_MIN])}


def warm(model) -> None:
    """Compile (or load) the implicit kernels for a model: a few steps of a
    tiny bed."""
    from .stepper import warm_bulk
    b = ImplicitBulk.from_bulk(warm_bulk(model))
    b.advance(1e-9, 2)
