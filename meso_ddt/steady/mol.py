"""Independent SciPy path of the steady solver: method of lines with
``scipy.integrate.solve_ivp`` (as the paper did with LSODE).

Independent of the Numba path in its numerics: the bulk ODE (same equations,
:mod:`meso_ddt.steady.path`) is integrated by DOP853 with dense output in
plain NumPy; the sphere (same finite-volume grid) by variable-order BDF
with a sparse banded Jacobian, the deposition entering as point values of
the Eq. 21 rate; peaks and ignition come from ``solve_ivp`` events.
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

    def source(t):
        yb = B(t)
        dEdt = bulk.rates(yb)[0][1]
        return dEdt / p.c_v * _weights(yb[2], g.a, g.b)

    def rhs(t, Y):
        T, lam = Y[0::2], Y[1::2]
        cond = diag_main * T
        cond[1:] += L[1:] * T[:-1]
        cond[:-1] += U[:-1] * T[1:]
        w = z * (1.0 - lam) * np.exp(-p.T_a / T) if z else np.zeros(N)
        out = np.empty_like(Y)
        out[0::2] = cond + qc * w + source(t)
        out[1::2] = w
        return out

    def jac(t, Y):
        T, lam = Y[0::2], Y[1::2]
        k = z * np.exp(-p.T_a / T) if z else np.zeros(N)
        dw_dT = k * (1.0 - lam) * p.T_a / T ** 2
        dw_dl = -k
        n2 = 2 * N
        J = sps.lil_matrix((n2, n2))
        i = np.arange(N)
        J[2 * i, 2 * i] = diag_main + qc * dw_dT
        J[2 * i, 2 * i + 1] = qc * dw_dl
        J[2 * i + 1, 2 * i] = dw_dT
        J[2 * i + 1, 2 * i + 1] = dw_dl
        J[2 * i[1:], 2 * i[1:] - 2] = L[1:]
        J[2 * i[:-1], 2 * i[:-1] + 2] = U[:-1]
        return J.tocsc()

    def peak(t, Y):
        return rhs(t, Y)[0]
    peak.direction = -1

    def ign_lam(t, Y):
        return float(Y[1::2] @ g.w) - 0.5
    ign_lam.terminal = True

    def ign_T(t, Y):
        return float(Y[0::2].max()) - o.T_cut
    ign_T.terminal = True

    events = [peak] if inert else [peak, ign_lam, ign_T]
    Y0 = np.zeros(2 * N)
    Y0[0::2] = p.T0
    sol = solve_ivp(rhs, (0.0, t_end), Y0, method="BDF", jac=jac, rtol=rtol,
                    atol=np.tile([atol, 1e-12], N), events=events, first_step=1e-9)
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
    if record:
        tt = sol.t
        ybt = B(tt)
        T = sol.y[0::2].T
        lam = sol.y[1::2].T
        rows = []
        for j, t in enumerate(tt):
            r, rho_s, P_s = bulk.rates(ybt[:, j])
            rows.append([t, ybt[3, j], ybt[0, j], ybt[1, j], ybt[2, j], rho_s, P_s, r[1],
                         T[j, 0], T[j].max(), lam[j] @ g.w, T[j] @ g.w])
        rb = np.array(rows)
    else:
        rb = np.empty((0, 12))
        T = lam = np.empty((0, N))
    return build_dataset(prob, inert, o, info, rb, T, lam, method="scipy")
