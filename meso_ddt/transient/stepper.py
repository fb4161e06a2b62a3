"""Time stepping of the bulk equations (Eqs. 1-3) in the Lagrangian mass
coordinate (DESIGN 3).

Cell ``i`` (mass ``dm`` per unit area, kg m-2) carries the specific volume
``V`` (m3/kg), velocity ``u`` (m/s), total energy ``E = e + u^2/2`` (J/kg),
``phi``, ``phi_tilde``; faces ``j = 0..N`` sit at ``x_f`` (m). Hydro step
(Eq. 1 in the mass coordinate, ``P = phi P_s``, phi frozen)::

    V_i += dt/dm (u*_{i+1} - u*_i)
    u_i -= dt/dm (P*_{i+1} - P*_i)
    E_i -= dt/dm (P*u*_{i+1} - P*u*_i)
    x_j += dt u*_j

with face states from :func:`~meso_ddt.transient.riemann.acoustic_flux`,
MUSCL-Hancock (limited slopes of ``P`` and ``u``, half-step predictor
``P_t = -Z^2 u_m``, ``u_t = -P_m``) or first order. Sources (Eqs. 2-3) by
Strang splitting, ``S(dt/2) H(dt) S(dt/2)``, with the SDIRK2 step of
:mod:`~meso_ddt.transient.relaxation`. Mass is exact (fixed ``dm``),
momentum and energy change only by the boundary fluxes, which are
accumulated in ``acc``: [piston impulse (Pa s), piston work (J m-2),
wall impulse, wall work].

Per cell: ``de_step`` is the Eq. 5 dissipation of the last full step (both
source half steps, J/kg), ``e_diss`` its running sum, ``e_num`` the running
sum of what the hydro step adds to the thermal energy
``e_th = e - e_cold - B`` (numerical dissipation, J/kg).
"""
from __future__ import annotations

import math

import numpy as np
from .._numba import njit

from .boundaries import piston_face, piston_velocity, wall_face
from .muscl import limited_slope
from ..material import e_cold, rho_s_of, solid_state_of
from .relaxation import relax_all
from .riemann import acoustic_flux

ACC_PISTON_IMPULSE, ACC_PISTON_WORK, ACC_WALL_IMPULSE, ACC_WALL_WORK, ACC_NEWTON_MAX, ACC_NEWTON_FAIL, ACC_NEWTON_SUM = range(7)
N_ACC = 7


@njit(cache=True, error_model="numpy")
def cell_state(V, phi, m, P, Z):
    """Pressure P = phi P_s (Pa) and impedance Z = rho c_s (kg m-2 s-1) per cell;
    returns max Z."""
    N = V.shape[0]
    for i in range(N):
        P_s, c2 = solid_state_of(m, rho_s_of(phi[i], V[i]))
        P[i] = phi[i] * P_s
        Z[i] = math.sqrt(c2) / V[i]
    zmax = 0.0
    for i in range(N):
        if Z[i] > zmax:
            zmax = Z[i]
    return zmax


@njit(cache=True, inline="always")
def _edge_slope(i, N, P, u, u_pist_n, u_wall, limiter):
    """Limited slopes (dP, du) of cell i with the mirror ghosts at the piston
    and at the wall (used for the end cells)."""
    if i > 0:
        Pm, um = P[i - 1], u[i - 1]
    else:
        Pm, um = P[0], 2.0 * u_pist_n - u[0]
    if i < N - 1:
        Pp, up = P[i + 1], u[i + 1]
    else:
        Pp, up = P[N - 1], 2.0 * u_wall - u[N - 1]
    return limited_slope(P[i] - Pm, Pp - P[i], limiter), limited_slope(u[i] - um, up - u[i], limiter)


@njit(cache=True, inline="always")
def _face_flux(j, P, u, Z, dP, du, lam):
    """(P*, u*) at interior face j from the Hancock-predicted edge states of
    cells j-1 and j (:func:`~meso_ddt.transient.riemann.acoustic_flux`)."""
    iL = j - 1
    PbL = P[iL] - 0.5 * lam * Z[iL] * Z[iL] * du[iL]
    ubL = u[iL] - 0.5 * lam * dP[iL]
    PbR = P[j] - 0.5 * lam * Z[j] * Z[j] * du[j]
    ubR = u[j] - 0.5 * lam * dP[j]
    return acoustic_flux(PbL + 0.5 * dP[iL], ubL + 0.5 * du[iL], Z[iL],
                         PbR - 0.5 * dP[j], ubR - 0.5 * du[j], Z[j])


@njit(cache=True)
def strang_scratch(N):
    """Scratch arrays of :func:`strang_step` for N cells:
    (P, Z, dP, du, Pf, uf, iters)."""
    return (np.empty(N), np.empty(N), np.zeros(N), np.zeros(N), np.empty(N + 1), np.empty(N + 1),
            np.zeros(N, dtype=np.int64))


@njit(cache=True, error_model="numpy")
def hydro_step(V, u, E, phi, xf, t, dt, dm, order, limiter, drive, u_p, t_ramp, t_tab, u_tab,
               u_wall, m, P, Z, dP, du, Pf, uf, e_num, acc):
    """One hydro step of length dt (s) from time t (s), phi frozen (Eq. 1).

    The loops are written so that LLVM vectorizes them (end cells apart,
    few arrays per loop, no data-dependent branches); every value is
    computed by the same operations as a cell-by-cell loop would. ``dP``
    holds the old thermal energy in the update."""
    N = V.shape[0]
    cell_state(V, phi, m, P, Z)
    u_pist_n = piston_velocity(t, drive, u_p, t_ramp, t_tab, u_tab)
    u_pist_h = piston_velocity(t + 0.5 * dt, drive, u_p, t_ramp, t_tab, u_tab)
    lam = dt / dm
    # slopes (mirror ghosts at the piston and at the wall)
    if order >= 2:
        dP[0], du[0] = _edge_slope(0, N, P, u, u_pist_n, u_wall, limiter)
        if limiter == 1:
            for i in range(1, N - 1):       # van Leer, as muscl.limited_slope
                a = P[i] - P[i - 1]
                b = P[i + 1] - P[i]
                dP[i] = 0.0 if a * b <= 0.0 else 2.0 * a * b / (a + b)
                a = u[i] - u[i - 1]
                b = u[i + 1] - u[i]
                du[i] = 0.0 if a * b <= 0.0 else 2.0 * a * b / (a + b)
        else:
            for i in range(1, N - 1):
                dP[i] = limited_slope(P[i] - P[i - 1], P[i + 1] - P[i], limiter)
                du[i] = limited_slope(u[i] - u[i - 1], u[i + 1] - u[i], limiter)
        if N > 1:
            dP[N - 1], du[N - 1] = _edge_slope(N - 1, N, P, u, u_pist_n, u_wall, limiter)
    else:
        for i in range(N):
            dP[i] = 0.0
            du[i] = 0.0
    # faces: interior from the Hancock-predicted edge states (acoustic_flux;
    # P* and u* in two loops, each vectorizes)
    for j in range(1, N):
        Pf[j] = _face_flux(j, P, u, Z, dP, du, lam)[0]
    for j in range(1, N):
        uf[j] = _face_flux(j, P, u, Z, dP, du, lam)[1]
    # piston face
    Pb0 = P[0] - 0.5 * lam * Z[0] * Z[0] * du[0]
    ub0 = u[0] - 0.5 * lam * dP[0]
    uf[0] = u_pist_h
    Pf[0] = piston_face(u_pist_h, Pb0 - 0.5 * dP[0], ub0 - 0.5 * du[0], Z[0])
    # wall face
    k = N - 1
    PbN = P[k] - 0.5 * lam * Z[k] * Z[k] * du[k]
    ubN = u[k] - 0.5 * lam * dP[k]
    uf[N] = u_wall
    Pf[N] = wall_face(u_wall, PbN + 0.5 * dP[k], ubN + 0.5 * du[k], Z[k])
    # conservative update; e_num gains what the update adds to e_th = E - u^2/2 - e_cold
    eth_old = dP                            # slopes no longer needed
    for i in range(N):
        eth_old[i] = E[i] - 0.5 * u[i] * u[i] - e_cold(m, rho_s_of(phi[i], V[i]))
    for i in range(N):
        V[i] += lam * (uf[i + 1] - uf[i])
    for i in range(N):
        u[i] -= lam * (Pf[i + 1] - Pf[i])
    for i in range(N):
        E[i] -= lam * (Pf[i + 1] * uf[i + 1] - Pf[i] * uf[i])
    for i in range(N):
        e_num[i] += (E[i] - 0.5 * u[i] * u[i] - e_cold(m, rho_s_of(phi[i], V[i]))) - eth_old[i]
    for j in range(N + 1):
        xf[j] += dt * uf[j]
    acc[ACC_PISTON_IMPULSE] += dt * Pf[0]
    acc[ACC_PISTON_WORK] += dt * Pf[0] * uf[0]
    acc[ACC_WALL_IMPULSE] += dt * Pf[N]
    acc[ACC_WALL_WORK] += dt * Pf[N] * uf[N]


@njit(cache=True)
def _source_half(V, phi, pt, dt_half, m, mu_c, mu_t, equilibrium, de_step, iters, acc):
    """One compaction source half step (Eqs. 2-3, 5) with its Newton statistics."""
    it, its, nf = relax_all(V, phi, pt, dt_half, m, mu_c, mu_t, equilibrium, de_step, iters)
    acc[ACC_NEWTON_MAX] = max(acc[ACC_NEWTON_MAX], it)
    acc[ACC_NEWTON_SUM] += its
    acc[ACC_NEWTON_FAIL] += nf


@njit(cache=True)
def strang_step(V, u, E, phi, pt, xf, e_num, de_step, acc, t, dt, dm, order, limiter, drive,
                u_p, t_ramp, t_tab, u_tab, u_wall, m, mu_c, mu_t, equilibrium, compaction,
                P, Z, dP, du, Pf, uf, iters):
    """One Strang step S(dt/2) H(dt) S(dt/2); ``de_step`` receives the Eq. 5
    dissipation of both source halves (J/kg). ``P, Z, dP, du, Pf, uf, iters``
    are scratch (``P``, ``Z`` as filled by :func:`cell_state`)."""
    for i in range(V.shape[0]):
        de_step[i] = 0.0
    if compaction:
        _source_half(V, phi, pt, 0.5 * dt, m, mu_c, mu_t, equilibrium, de_step, iters, acc)
    hydro_step(V, u, E, phi, xf, t, dt, dm, order, limiter, drive, u_p, t_ramp, t_tab, u_tab,
               u_wall, m, P, Z, dP, du, Pf, uf, e_num, acc)
    if compaction:
        _source_half(V, phi, pt, 0.5 * dt, m, mu_c, mu_t, equilibrium, de_step, iters, acc)


@njit(cache=True)
def advance(V, u, E, phi, pt, xf, e_diss, e_num, de_step, acc, t, t_stop, max_steps,
            dm, cfl, order, limiter, drive, u_p, t_ramp, t_tab, u_tab, u_wall,
            m, mu_c, mu_t, equilibrium, compaction):
    """Strang-split steps S(dt/2) H(dt) S(dt/2) from t until t_stop (s) or
    max_steps; dt = cfl dm / max(Z) (CFL on the solid sound speed), cut to
    land on t_stop. Returns (t, steps taken, last dt)."""
    N = V.shape[0]
    P, Z, dP, du, Pf, uf, iters = strang_scratch(N)
    steps = 0
    dt = 0.0
    while t < t_stop and steps < max_steps:
        zmax = cell_state(V, phi, m, P, Z)
        dt = cfl * dm / zmax
        last = False
        if t + dt >= t_stop:
            dt = t_stop - t
            last = True
        strang_step(V, u, E, phi, pt, xf, e_num, de_step, acc, t, dt, dm, order, limiter, drive,
                    u_p, t_ramp, t_tab, u_tab, u_wall, m, mu_c, mu_t, equilibrium, compaction,
                    P, Z, dP, du, Pf, uf, iters)
        for i in range(N):
            e_diss[i] += de_step[i]
        t = t_stop if last else t + dt
        steps += 1
    return t, steps, dt


@njit(cache=True)
def front_position(xf, phi, level):
    """Lab position (m) of the rightmost crossing of phi = level, linear in
    the cell centres; the piston face position if no cell reaches it."""
    N = phi.shape[0]
    i = N - 1
    while i >= 0 and phi[i] < level:
        i -= 1
    if i < 0:
        return xf[0]
    xc = 0.5 * (xf[i] + xf[i + 1])
    if i == N - 1:
        return xc
    xn = 0.5 * (xf[i + 1] + xf[i + 2])
    s = (phi[i] - level) / (phi[i] - phi[i + 1])
    return xc + s * (xn - xc)


# ----------------------------------------------------------------------
class Bulk:
    """Bulk state and settings of a tube run; :meth:`advance` calls the kernel.

    Parameters are plain arrays and floats, and ``model`` (the
    :class:`meso_ddt.model.Model` of the run: ``model.m`` goes to the
    kernels): ``mu_c`` (kg m-1 s-1), ``mu_tilde`` (s), ``dm`` (kg m-2).
    """

    def __init__(self, V, u, E, phi, phi_tilde, x_faces, dm, model, mu_c, mu_tilde,
                 cfl=0.8, order=2, limiter=1, equilibrium=True, compaction=True,
                 drive=0, u_p=0.0, t_ramp=2e-6, t_tab=None, u_tab=None, u_wall=0.0):
        f = lambda a: np.ascontiguousarray(np.asarray(a, dtype=np.float64).copy())
        self.V, self.u, self.E, self.phi, self.phi_tilde = f(V), f(u), f(E), f(phi), f(phi_tilde)
        self.x_f = f(x_faces)
        n = self.V.size
        self.e_diss = np.zeros(n)
        self.e_num = np.zeros(n)
        self.de_step = np.zeros(n)
        self.acc = np.zeros(N_ACC)
        self.dm = float(dm)
        self.model = model
        self.mu_c, self.mu_tilde = float(mu_c), float(mu_tilde)
        self.cfl, self.order, self.limiter = float(cfl), int(order), int(limiter)
        self.equilibrium, self.compaction = bool(equilibrium), bool(compaction)
        self.drive, self.u_p, self.t_ramp = int(drive), float(u_p), float(t_ramp)
        self.t_tab = f(t_tab) if t_tab is not None else np.zeros(2)
        self.u_tab = f(u_tab) if u_tab is not None else np.zeros(2)
        self.u_wall = float(u_wall)
        self.t = 0.0
        self.steps = 0

    def advance(self, t_stop, max_steps=10 ** 9):
        """Advance to ``t_stop`` (s) or by ``max_steps``; returns steps taken."""
        t, n, _ = advance(self.V, self.u, self.E, self.phi, self.phi_tilde, self.x_f, self.e_diss,
                          self.e_num, self.de_step, self.acc, self.t, float(t_stop), int(max_steps),
                          self.dm, self.cfl, self.order, self.limiter, self.drive, self.u_p,
                          self.t_ramp, self.t_tab, self.u_tab, self.u_wall, self.model.m,
                          self.mu_c, self.mu_tilde, self.equilibrium, self.compaction)
        self.t = t
        self.steps += n
        if self.acc[ACC_NEWTON_FAIL] > 0:
            raise RuntimeError(f"compaction source step: Newton failed in {int(self.acc[ACC_NEWTON_FAIL])} "
                               f"cell updates by t = {t:.6e} s")
        return n

    # diagnostics -------------------------------------------------------
    @property
    def x(self):
        """Cell-centre positions (m)."""
        return 0.5 * (self.x_f[:-1] + self.x_f[1:])

    @property
    def rho(self):
        return 1.0 / self.V

    @property
    def rho_s(self):
        return 1.0 / (self.phi * self.V)

    def P_s(self):
        """Solid pressure per cell (Pa)."""
        return self.model.P_s(self.rho_s)

    def e_cold(self):
        """Cold energy per cell (J/kg)."""
        return self.model.e_cold(self.rho_s)

    def momentum(self):
        """Total momentum per unit area (kg m-1 s-1... i.e. Pa s)."""
        return float(np.sum(self.u) * self.dm)

    def energy(self):
        """Total energy per unit area (J m-2)."""
        return float(np.sum(self.E) * self.dm)
