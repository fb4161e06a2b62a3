"""Per-cell assembly of the implicit scheme's Newton system: the Eq. 1-3
rates and their partials at an iterate, the frozen impedances, and the
stage residuals with the compaction rows eliminated (the method is in
:mod:`meso_ddt.transient.implicit`).

Material: the closure and the solid enter through :mod:`meso_ddt.material`
(the plug-ins' ``psi_eq``, ``dB`` and ``state``). At fixed ``V`` every
closure has ``beta = rho B'(psi)`` (Eq. 6), so::

    dbeta/dphi = rho B''(psi) dpsi/dphi,  dbeta/dpt = -rho B''(psi),  dbeta/dV = -rho beta

Per cell the compaction rows of ``Y = a + g F(Y)`` are eliminated::

    dphi = (-r_phi + g G_V dV)/(1 - g G_phi)   (= q + m dV)
    dP   = P_V dV + P_phi dphi = -S dV + P_phi q,
    S    = -(P_V + P_phi g G_V/(1 - g G_phi))   [Pa kg m-3]

(the frozen stiffness ``Z^2 = -P_V`` for small ``g``, the relaxed stiffness
of the equilibrium compaction curve for large ``g``), which leaves one 2x2
block system in ``(dP_i, du_i)`` (:mod:`.banded`). With finite
``mu_tilde`` the 2x2 per-cell system (phi, phi_tilde) is eliminated the
same way. ``phi_t`` is phi_tilde throughout.
"""
from __future__ import annotations

import math

from ..._numba import njit
from ...material import compaction_partial, compaction_rate, compaction_rate_dphi, dB, psi_eq, relaxation_rate, solid_state_of
from ..hydro import cell_state
from .layout import (BRANCH_TOL, R_APHI, R_APT, R_AU, R_AV, R_D0, R_D1, R_G, R_GPHI, R_GPT, R_GV, R_H, R_HPHI,
                     R_HPT, R_M, R_MT, R_P, R_PC, R_PF, R_PPHI, R_PT0, R_PTV, R_PV, R_Q, R_QT, R_S, R_UF, R_W,
                     R_Z)


@njit(cache=True, error_model="numpy")
def eval_cells(V, phi, phi_t, wk, m, mu_c, mu_t, equilibrium, compaction):
    """Per cell at the iterate (V, phi, phi_t): P = phi P_s (Pa) and its
    partials P_V, P_phi; Eq. 2 rate G (1/s) and partials at fixed V (G_phi,
    G_V, G_pt); Eq. 3 rate H and partials; Eq. 5 rate w (W/kg); and
    (equilibrium) the no-load value phi_t = max(phi_t^n, f(phi)) in R_PTV (phi_t^n in
    R_PT0). The branch test is inclusive, with a few hundred ulps to spare:
    phi_t^n = f(phi) is the equilibrium branch (else beta f' drops out of
    dB/dphi and of Eq. 5, -13 % dissipation), also when phi_t^n came from a
    differently rounded f (a restart). Model ``m`` (:mod:`meso_ddt.material`).
    Returns False if a state is outside the valid range."""
    N = V.shape[0]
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
            wk[R_PTV, i] = phi_t[i]
            if not (ph > 0.0 and ph < 1.0 and Vi > 0.0):
                ok = False
            continue
        pe, dpe = psi_eq(m, ph)
        f = ph - pe
        fp = 1.0 - dpe
        if equilibrium:
            phi_t_n = wk[R_PT0, i]
            on = f >= phi_t_n - BRANCH_TOL
            phi_t_v = max(f, phi_t_n)
            psi = pe if f >= phi_t_n else ph - phi_t_n
        else:
            on = False   # finite mu_tilde: Eq. 3's own loading test (relaxation_rate)
            phi_t_v = phi_t[i]
            psi = ph - phi_t_v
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
        G = compaction_rate(ph, P_s, beta, mu_c)
        if equilibrium:
            b_tot = b_phi + b_pt * fp if on else b_phi
            Gpt = 0.0
            H = fp * G if (on and G > 0.0) else 0.0
            Hphi = 0.0
            Hpt = 0.0
        else:
            b_tot = b_phi
            Gpt = compaction_partial(ph, 0.0, b_pt, mu_c)
            H, Hphi, Hpt = relaxation_rate(f, fp, phi_t_v, mu_t)
        wk[R_G, i] = G
        wk[R_GPHI, i] = compaction_rate_dphi(ph, P_s, beta, -c2 * rho_s / ph, b_tot, mu_c)
        wk[R_GV, i] = compaction_partial(ph, -c2r * rho, b_V, mu_c)
        wk[R_GPT, i] = Gpt
        wk[R_H, i] = H
        wk[R_HPHI, i] = Hphi
        wk[R_HPT, i] = Hpt
        wk[R_W, i] = Vi * ((P_s - beta) * G + beta * H)
        wk[R_PTV, i] = phi_t_v
        if not (ph > 0.0 and ph < 1.0 and Vi > 0.0 and beta < math.inf and G == G):
            ok = False
    return ok


@njit(cache=True)
def frozen_impedance(V, phi, wk, m):
    """Z = rho c_s (kg m-2 s-1) per cell into R_Z (and P into R_P), the
    explicit scheme's :func:`~meso_ddt.transient.hydro.cell_state`; returns max Z."""
    N = V.shape[0]
    return cell_state(V, phi, m, wk[R_P, :N], wk[R_Z, :N])


@njit(cache=True, error_model="numpy")
def eliminate_cells(V, u, phi, phi_t, g, dm, wk, equilibrium, compaction, tol_u, tol_phi):
    """Residuals of the stage ``Y = a + g F(Y)`` (a in R_AV, R_AU, R_APHI,
    R_APT) at the iterate in ``wk``, and the per-cell elimination of the
    compaction rows: ``dphi = q + m dV``, ``dpt = qt + mt dV``, so that
    ``dP = -S dV + pc`` with the relaxation-aware stiffness ``S`` (Pa kg m-3).
    Right-hand sides of the (dP, du) system in R_D0 (V row times S) and
    R_D1. Returns the largest residuals (max |r_u|, max Z |r_V| (m/s),
    max |r_phi|, max |r_pt|) for the convergence test, and the cell with
    the largest residual relative to its tolerance (``tol_u``, ``tol_phi``)."""
    N = V.shape[0]
    g_dm = g / dm
    Pf = wk[R_PF]
    uf = wk[R_UF]
    nu = 0.0
    nphi = 0.0
    npt = 0.0
    worst = 0.0
    i_worst = -1
    for i in range(N):
        rV = V[i] - wk[R_AV, i] - g_dm * (uf[i + 1] - uf[i])
        ru = u[i] - wk[R_AU, i] + g_dm * (Pf[i + 1] - Pf[i])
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
                rpt = phi_t[i] - wk[R_APT, i] - g * wk[R_H, i]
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
