"""The hydro step of the bulk equations (Eq. 1) in the Lagrangian mass
coordinate, phi frozen.

Cell ``i`` (mass ``dm`` per unit area, kg m-2) carries the specific volume
``V`` (m3/kg), velocity ``u`` (m/s), total energy ``E = e + u^2/2`` (J/kg)
and ``phi``; faces ``j = 0..N`` sit at ``x_f`` (m). With face states from
:func:`~meso_ddt.transient.riemann.acoustic_flux` (``P = phi P_s``)::

    V_i += dt/dm (u*_{i+1} - u*_i)
    u_i -= dt/dm (P*_{i+1} - P*_i)
    E_i -= dt/dm (P*u*_{i+1} - P*u*_i)
    x_j += dt u*_j

MUSCL-Hancock (limited slopes of ``P`` and ``u``, half-step predictor
``P_t = -Z^2 u_m``, ``u_t = -P_m``) or first order; the piston and the wall
are half Riemann problems (:mod:`~meso_ddt.transient.boundaries`). Mass is
exact (fixed ``dm``); momentum and energy change only by the boundary
fluxes, accumulated in ``acc``. ``q[E_NUM]`` sums what the step adds to the
thermal energy ``e_th = e - e_cold - B`` (numerical dissipation, J/kg).
"""
from __future__ import annotations

import math

from .._numba import njit
from ..material import e_cold, rho_s_of, solid_state_of
from .boundaries import piston_face, piston_velocity, wall_face
from .muscl import limited_slope
from .riemann import acoustic_flux
from .state import (ACC_PISTON_IMPULSE, ACC_PISTON_WORK, ACC_WALL_IMPULSE, ACC_WALL_WORK, E as QE,
                    E_NUM as QE_NUM, PHI as QPHI, S_DM, S_LIMITER, S_ORDER, S_U_WALL, U as QU, V as QV,
                    W_DP, W_DU, W_P, W_PF, W_UF, W_Z)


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


@njit(cache=True, error_model="numpy")
def hydro_step(q, xf, t, dt, s, piston_table, m, w, acc):
    """One hydro step of length dt (s) from time t (s), phi frozen (Eq. 1),
    of the bulk state ``q`` and faces ``xf`` (rows and settings of
    :mod:`~meso_ddt.transient.state`; ``w`` scratch, ``acc`` the boundary
    accounts, ``piston_table`` the drive table of
    :func:`~meso_ddt.transient.boundaries.piston_velocity`, drive codes 0-3).

    The loops are written so that LLVM vectorizes them (end cells apart,
    few arrays per loop, no data-dependent branches); every value is
    computed by the same operations as a cell-by-cell loop would. ``dP``
    holds the old thermal energy in the update."""
    N = xf.shape[0] - 1
    V, u, E, phi, e_num = q[QV, :N], q[QU, :N], q[QE, :N], q[QPHI, :N], q[QE_NUM, :N]
    P, Z, dP, du = w[W_P, :N], w[W_Z, :N], w[W_DP, :N], w[W_DU, :N]
    Pf, uf = w[W_PF, :N + 1], w[W_UF, :N + 1]
    order = int(s[S_ORDER])
    limiter = int(s[S_LIMITER])
    u_wall = s[S_U_WALL]
    cell_state(V, phi, m, P, Z)
    u_pist_n = piston_velocity(t, s, piston_table)
    u_pist_h = piston_velocity(t + 0.5 * dt, s, piston_table)
    lam = dt / s[S_DM]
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
