"""Independent SciPy path of the steady solver: method of lines with
``scipy.integrate.solve_ivp`` (as the paper did with LSODE).

Independent of the Numba path in its numerics: the bulk ODE (same equations,
:mod:`meso_ddt.steady.path`) is integrated by DOP853 with dense output in
plain NumPy; the sphere (same finite-volume grid) by variable-order BDF
with a sparse banded Jacobian, the deposition entering as point values of
the Eq. 21 rate; peaks and ignition come from ``solve_ivp`` events.
With melting on (docs/melting.md) the sphere's unknowns are the enthalpy
``H = T + (L_melt/c_v) f`` and ``lam``, and ``melt = cap`` scales the
deposit rate by the solid fraction ``1 - f(H)`` at each instant (the
Numba path freezes that factor over a step).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sps
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..model import model_for
from . import path
from .problem import STATUS_MESSAGES, SteadySolverError, build_dataset, setup


class _Bulk:
    """Plain-NumPy particle-path bulk ODE (the equations of :mod:`.path`)."""

    def __init__(self, prob):
        self.p = prob.params
        self.D = prob.es.D
        self.rho0 = prob.params.rho_s0 * prob.params.phi0
        self.cl = self.eos = model_for(prob.params)
        self.murn = self.eos.compressible

    def rho_s(self, phi):
        if not self.murn:
            return self.p.rho_s0
        m2 = self.rho0 * self.D ** 2
        g = lambda r: phi * float(self.eos.P_s(r)) - m2 * (1.0 - self.rho0 / (r * phi))
        r0 = self.p.rho_s0
        return brentq(g, r0 * (1 - 1e-12), r0 * 1.2, xtol=1e-13, rtol=1e-15)

    def rates(self, y):
        phi = y[0]
        rho_s = self.rho_s(phi)
        P_s = self.rho0 * self.D ** 2 * (1.0 - self.rho0 / (rho_s * phi)) / phi
        beta = self.cl.beta_eq(phi, rho_s)
        dphi = phi * (1.0 - phi) / self.p.mu_c * (P_s - beta)
        dE = ((P_s - beta) + beta * self.cl.fprime(phi)) / (rho_s * phi) * dphi
        return np.array([dphi, dE, rho_s / self.p.P_Y * dE, -self.rho0 * self.D / (rho_s * phi)]), rho_s, P_s


class _Melt:
    """The enthalpy form in NumPy (the same equations as
    :mod:`meso_ddt.sphere.melt`): ``T(H)``, ``f(H)``, ``dT/dH``, ``df/dH``."""

    def __init__(self, p):
        self.on = p.melt != "off"
        self.cap = p.melt == "cap"
        self.T_m = p.T_m
        self.Lc = p.L_melt / p.c_v
        self.m = p.melt_rate

    def T(self, H):
        return np.where(H <= self.T_m, H, np.where(H >= self.T_m + self.Lc, H - self.Lc, self.T_m))

    def f(self, H):
        if self.Lc == 0.0:
            return (H > self.T_m).astype(float)
        return np.clip((H - self.T_m) / self.Lc, 0.0, 1.0)

    def mushy(self, H):
        return (H > self.T_m) & (H < self.T_m + self.Lc)


def _melt_columns(mt, H, g):
    """(melt fraction averaged over the sphere, molten radius / r_o) of the
    rows of ``H`` (the definitions of :func:`meso_ddt.sphere.melt.melt_state`)."""
    f = mt.f(H)
    j = np.where(f > 0.0, np.arange(g.N), -1).max(axis=1)
    jj = np.maximum(j, 0)
    rows = np.arange(H.shape[0])
    edge = np.where(j >= 0, g.a[jj] + f[rows, jj] * g.w[jj], 0.0)
    return f @ g.w, np.cbrt(edge)


def _weights(sig, a, b):
    s = min(sig, 1.0)
    return np.clip(s - a, 0.0, b - a) / (s * (b - a))


def solve_mol(u_p, params, inert, o, record, rtol=1e-8, atol=1e-6):
    """Steady solve by the method of lines (see module docstring)."""
    # trial steps of the integrators may overflow; failures are caught by status
    with np.errstate(over="ignore", invalid="ignore"):
        return _solve_mol(u_p, params, inert, o, record, rtol, atol)


def _solve_mol(u_p, params, inert, o, record, rtol, atol):
    prob = setup(u_p, params, o.N, o.start_offset)
    p, g = prob.params, prob.grid
    bulk = _Bulk(prob)
    y0 = np.array([prob.phi_start, 0.0, prob.bc[path.BC_SIG0], 0.0])

    def front(t, y):
        return y[0] - prob.phi_mid
    front.terminal = True
    pre = solve_ivp(lambda t, y: bulk.rates(y)[0], (0.0, 1.0), y0, method="DOP853",
                    rtol=1e-12, atol=[1e-14, 1e-9, 1e-14, 1e-12], events=front)
    if pre.status != 1:
        raise SteadySolverError(f"u_p = {u_p} m/s: scipy path: {STATUS_MESSAGES[path.ST_NO_FRONT]}")
    t_front = float(pre.t_events[0][0])
    t_end = t_front + o.t_obs
    bsol = solve_ivp(lambda t, y: bulk.rates(y)[0], (0.0, t_end), y0, method="DOP853",
                     rtol=1e-12, atol=[1e-14, 1e-9, 1e-14, 1e-12], dense_output=True)
    B = bsol.sol
    N = g.N
    qc = p.q / p.c_v
    z = 0.0 if inert else p.z
    L, U = g.L, g.U
    # interleaved unknowns [T_0, lam_0, T_1, lam_1, ...] -> bandwidth 2
    diag_main = -(L + U)
    mt = _Melt(p)
    n2 = 2 * N          # unknowns [H_0, lam_0, ...], then (melting on) the withheld deposit (K)

    def source(t):
        yb = B(t)
        dEdt = bulk.rates(yb)[0][1]
        return dEdt / p.c_v * _weights(yb[2], g.a, g.b)

    def rhs(t, Y):
        H, lam = Y[0:n2:2], Y[1:n2:2]
        T = mt.T(H) if mt.on else H
        cond = diag_main * T
        cond[1:] += L[1:] * T[:-1]
        cond[:-1] += U[:-1] * T[1:]
        zf = z * (1.0 + (mt.m - 1.0) * mt.f(H)) if mt.on else z
        w = zf * (1.0 - lam) * np.exp(-p.T_a / T) if z else np.zeros(N)
        out = np.empty_like(Y)
        src = source(t)
        if mt.cap:
            out[n2] = g.w @ (src * mt.f(H))
            src = src * (1.0 - mt.f(H))
        elif mt.on:
            out[n2] = 0.0
        out[0:n2:2] = cond + qc * w + src
        out[1:n2:2] = w
        return out

    def jac(t, Y):
        H, lam = Y[0:n2:2], Y[1:n2:2]
        T = mt.T(H) if mt.on else H
        Tp = np.where(mt.mushy(H), 0.0, 1.0) if mt.on else np.ones(N)
        k = z * np.exp(-p.T_a / T) if z else np.zeros(N)
        if mt.on:
            fp = np.where(mt.mushy(H), 1.0 / max(mt.Lc, 1e-300), 0.0)
            dk = k * ((1.0 + (mt.m - 1.0) * mt.f(H)) * p.T_a / T ** 2 * Tp + (mt.m - 1.0) * fp)
            k = k * (1.0 + (mt.m - 1.0) * mt.f(H))
            dw_dT = dk * (1.0 - lam)
        else:
            dw_dT = k * (1.0 - lam) * p.T_a / T ** 2
        dw_dl = -k
        n = Y.size
        J = sps.lil_matrix((n, n))
        i = np.arange(N)
        J[2 * i, 2 * i] = diag_main * Tp + qc * dw_dT
        if mt.cap:
            dsrc = source(t) * fp
            J[2 * i, 2 * i] = J[2 * i, 2 * i].toarray().ravel() - dsrc
            J[n2, 2 * i] = g.w * dsrc
        J[2 * i, 2 * i + 1] = qc * dw_dl
        J[2 * i + 1, 2 * i] = dw_dT
        J[2 * i + 1, 2 * i + 1] = dw_dl
        J[2 * i[1:], 2 * i[1:] - 2] = L[1:] * Tp[:-1]
        J[2 * i[:-1], 2 * i[:-1] + 2] = U[:-1] * Tp[1:]
        return J.tocsc()

    def peak(t, Y):             # T(H) is monotone: the peak of T is T of the peak of H
        return rhs(t, Y)[0]
    peak.direction = -1

    def ign_lam(t, Y):
        return float(Y[1:n2:2] @ g.w) - 0.5
    ign_lam.terminal = True

    def ign_T(t, Y):
        H_max = Y[0:n2:2].max()
        return float(mt.T(H_max) if mt.on else H_max) - o.T_cut
    ign_T.terminal = True

    events = [peak] if inert else [peak, ign_lam, ign_T]
    Y0 = np.zeros(n2 + (1 if mt.on else 0))
    Y0[0:n2:2] = p.T0
    sol = solve_ivp(rhs, (0.0, t_end), Y0, method="BDF", jac=jac, rtol=rtol,
                    atol=np.append(np.tile([atol, 1e-12], N), [atol] * (Y0.size - n2)), events=events,
                    first_step=1e-9)
    if sol.status < 0:
        raise SteadySolverError(f"u_p = {u_p} m/s: scipy path failed: {sol.message}")
    status = path.ST_DONE
    t_ign = xi_ign = math.nan
    if not inert and sol.status == 1:
        status = path.ST_IGNITED_LAM if len(sol.t_events[1]) else path.ST_IGNITED_TCUT
        t_ign = float(sol.t[-1])
        xi_ign = float(B(t_ign)[3])
    # peak centre temperature: maxima found by the event, or the end points
    cands = [(sol.y[0, 0], sol.t[0]), (sol.y[0, -1], sol.t[-1])]
    cands += [(float(Ye[0]), float(te)) for te, Ye in zip(sol.t_events[0], sol.y_events[0])]
    T_peak, t_peak = max(cands)
    if mt.on:
        T_peak = float(mt.T(np.array(T_peak)))
    # peak heating rate on a fine sampling of the dense bulk solution
    ts = np.linspace(0.0, min(t_end, float(sol.t[-1])), 20001)
    yb = B(ts)
    dEdt = np.array([bulk.rates(yb[:, j])[0][1] for j in range(ts.size)])
    jS = int(np.argmax(dEdt / np.minimum(yb[2], 1.0)))
    info = dict(status=status, t_end=float(sol.t[-1]), t_front=t_front, T_hat_peak=float(T_peak),
                t_peak=float(t_peak), xi_peak=float(B(t_peak)[3]),
                S_hat_peak=p.rho_s0 * float(dEdt[jS] / min(yb[2, jS], 1.0)),
                phi_at_S_hat_peak=float(yb[0, jS]), t_ignition=t_ign, xi_ignition=xi_ign,
                n_steps=int(sol.t.size - 1), n_rejected=-1, n_newton=-1, nfev=int(sol.nfev))
    if mt.on:
        f_avg, r_m = _melt_columns(mt, sol.y[0:n2:2].T, g)
        info.update(f_melt_peak=float(f_avg.max()), r_melt_peak=float(r_m.max()) * g.r_o)
    if record:
        tt = sol.t
        ybt = B(tt)
        T = sol.y[0:n2:2].T
        lam = sol.y[1:n2:2].T
        if mt.on:
            T = mt.T(T)
        rows = []
        for j, t in enumerate(tt):
            r, rho_s, P_s = bulk.rates(ybt[:, j])
            rows.append([t, ybt[3, j], ybt[0, j], ybt[1, j], ybt[2, j], rho_s, P_s, r[1],
                         T[j, 0], T[j].max(), lam[j] @ g.w, T[j] @ g.w])
        rb = np.array(rows)
        if mt.on:
            rb = np.column_stack([rb, f_avg, r_m, sol.y[n2]])
    else:
        rb = np.empty((0, 12))
        T = lam = np.empty((0, N))
    return build_dataset(prob, inert, o, info, rb, T, lam, method="scipy")
