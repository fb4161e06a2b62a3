"""Boundary conditions of the piston-driven tube (DESIGN 3).

Left: a piston driven into the bed, a half Riemann problem with the face
velocity prescribed. The acoustic solver's left-running invariant
``P - Z u`` from the first cell gives the face pressure
``P* = P_R + Z_R (u_p(t) - u_R)``. Drives (``u_p(t)``, m/s):

* ``impulsive`` (code 0): ``u_p`` from ``t = 0``;
* ``ramp`` (code 1): linear from 0 to ``u_p`` over ``t_ramp`` (s);
* ``steady-history`` (code 2): the particle-velocity history ``u(t)`` of
  the steady wave-frame solution for the same ``u_p``, tabulated
  (``t_tab``, ``u_tab``) and interpolated, ``u_p`` after the table.

Right: a wall moving at ``u_w`` (a rigid tube end is ``u_w = 0``);
``P* = P_L + Z_L (u_L - u_w)``.
"""
from __future__ import annotations

import warnings

import numpy as np
from .._numba import njit

DRIVES = {"impulsive": 0, "ramp": 1, "steady-history": 2}


@njit(cache=True)
def piston_velocity(t, drive, u_p, t_ramp, t_tab, u_tab):
    """Piston speed u_p(t) (m/s) at time t (s) for a drive code."""
    if drive == 0:
        return u_p
    if drive == 1:
        if t >= t_ramp:
            return u_p
        return u_p * max(t, 0.0) / t_ramp
    n = t_tab.shape[0]
    if t <= t_tab[0]:
        return u_tab[0]
    if t >= t_tab[n - 1]:
        return u_tab[n - 1]
    # bisection in the table, then cubic Hermite with finite-difference slopes
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t_tab[mid] <= t:
            lo = mid
        else:
            hi = mid
    h = t_tab[hi] - t_tab[lo]
    s = (t - t_tab[lo]) / h
    d0 = _tab_slope(lo, t_tab, u_tab) * h
    d1 = _tab_slope(hi, t_tab, u_tab) * h
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s * s * (3.0 - 2.0 * s)
    h11 = s * s * (s - 1.0)
    return h00 * u_tab[lo] + h10 * d0 + h01 * u_tab[hi] + h11 * d1


@njit(cache=True)
def _tab_slope(k, t_tab, u_tab):
    n = t_tab.shape[0]
    if k == 0:
        return (u_tab[1] - u_tab[0]) / (t_tab[1] - t_tab[0])
    if k == n - 1:
        return (u_tab[n - 1] - u_tab[n - 2]) / (t_tab[n - 1] - t_tab[n - 2])
    # three-point (non-uniform) derivative, second order
    h0 = t_tab[k] - t_tab[k - 1]
    h1 = t_tab[k + 1] - t_tab[k]
    return (h0 * h0 * (u_tab[k + 1] - u_tab[k]) + h1 * h1 * (u_tab[k] - u_tab[k - 1])) / (h0 * h1 * (h0 + h1))


@njit(cache=True)
def piston_face(u_face, P_R, u_R, Z_R):
    """Half Riemann problem at the piston: face pressure (Pa) for face speed u_face."""
    return P_R + Z_R * (u_face - u_R)


@njit(cache=True)
def wall_face(u_wall, P_L, u_L, Z_L):
    """Half Riemann problem at the right wall: face pressure (Pa)."""
    return P_L + Z_L * (u_L - u_wall)


# ----------------------------------------------------------------------
def steady_history(u_p, params, n_max=20000):
    """Particle-velocity history (t, u) of the steady wave for the drive
    ``steady-history``: from :func:`meso_ddt.steady.solve` (inert, same
    Params), or, if that is not available, from :func:`steady_profile`.
    ``t`` starts at 0 (s), ``u`` in m/s (lab frame), ending at ``u_p``."""
    ds = _project_steady(u_p, params)
    if ds is not None:
        t = np.asarray(ds["t"].values, dtype=float)
        u = np.asarray(ds["u"].values, dtype=float)
    else:
        prof = steady_profile(u_p, params)
        t, u = prof["t"], prof["u"]
    t = t - t[0]
    keep = np.concatenate([[True], np.diff(t) > 0.0])
    t, u = t[keep], u[keep]
    if t.size > n_max:
        idx = np.unique(np.linspace(0, t.size - 1, n_max).round().astype(int))
        t, u = t[idx], u[idx]
    return np.ascontiguousarray(t), np.ascontiguousarray(u)


def _project_steady(u_p, params):
    """The project's steady solver, densely recorded (steps <= 10 ns, the
    bulk followed 60 us past the front, a small inert sphere)."""
    try:
        from ..steady import solve
    except ImportError:
        return None
    from ..params import ParameterError
    try:
        return solve(u_p, params=params, inert=True, N=8, h_max=1e-8, t_obs=60e-6)
    except (TypeError, ParameterError):   # an older solve() without these options
        return solve(u_p, params=params, inert=True)


def steady_profile(u_p, params, n_out=4001):
    """Fallback steady bulk wave (Murnaghan, equilibrium phi_tilde) along a
    particle path (DESIGN 2): ``dphi/dt = phi(1-phi)/mu_c (P_s - beta_eq)``
    with ``P_s`` on the Rayleigh line, from ``phi0 (1 + 1.1e-4)``. Returns a
    dict of arrays ``t`` (s), ``xi`` (m), ``phi``, ``u`` (m/s), ``P_s`` (Pa),
    ``rho_s`` (kg/m3), ``e_diss`` (J/kg) and the end state ``D``."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    from ..closures import make_closure
    from ..eos import make_eos
    from ..steady.endstate import end_state

    warnings.warn("meso_ddt.steady.solve not available: using the transient "
                  "package's own steady bulk integration", RuntimeWarning, stacklevel=3)
    es = end_state(u_p, params)
    D = es.D
    cl, eos = make_closure(params), make_eos(params)
    phi0, rs0 = params.phi0, params.rho_s0
    rho0 = rs0 * phi0

    def rho_s_of(phi):
        # phi P_s(rho_s) = rho0 D^2 (1 - rho0/(rho_s phi)) on the Rayleigh line,
        # the compressed (weak) root above rho_s0 (1 + tiny)
        def g(r):
            return phi * float(eos.P_s(r)) - rho0 * D * D * (1.0 - rho0 / (r * phi))
        return brentq(g, rs0, rs0 * 1.2, xtol=1e-13, rtol=1e-15)

    def rhs(t, y):
        phi = y[0]
        r = rho_s_of(phi)
        P_s = float(eos.P_s(r))
        b = float(cl.beta_eq(phi, r))
        dphi = phi * (1.0 - phi) / params.mu_c * (P_s - b)
        rho = r * phi
        v = -rho0 * D / rho
        # Eq. 5 with phi_tilde = f(phi)
        de = ((P_s - b) * dphi + b * float(cl.fprime(phi)) * dphi) / rho
        return [dphi, v, de]

    phi_start = phi0 * (1.0 + 1.1e-4)

    def done(t, y):
        return y[0] - (phi_start + (es.phi_f - phi_start) * (1.0 - 1e-10))
    done.terminal = True
    sol = solve_ivp(rhs, (0.0, 1e-2), [phi_start, 0.0, 0.0], method="LSODA", rtol=1e-12,
                    atol=[1e-14, 1e-14, 1e-10], events=done, dense_output=True)
    t_end = sol.t[-1]
    t = np.linspace(0.0, t_end, n_out)
    y = sol.sol(t)
    phi = y[0]
    rs = np.array([rho_s_of(p) for p in phi])
    rho = rs * phi
    u = D * (1.0 - rho0 / rho)
    return {"t": t, "xi": y[1], "phi": phi, "u": u, "P_s": np.asarray(eos.P_s(rs)),
            "rho_s": rs, "e_diss": y[2], "D": D}
