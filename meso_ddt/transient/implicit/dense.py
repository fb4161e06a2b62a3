"""Dense output of the implicit bulk scheme: the state at any time inside
the last accepted TR-BDF2 step, so that frames need not clip the steps
(docs/numerics.md, "Dense output").

The interpolant is the piecewise cubic Hermite on the step's stage values
and rates: over ``[t, t + gamma h]`` through ``(y^n, F_0)`` and ``(Y_1,
F_1)``, over ``[t + gamma h, t + h]`` through ``(Y_1, F_1)`` and
``(y^{n+1}, F_2)`` (``F_k`` the stage rates of
:data:`meso_ddt.tableau.TR_BDF2`, ``F_0 = F(y^n)``). As ``Y_1 = y^n + d h
(F_0 + F_1)`` and ``y^{n+1} = y^n + h (w F_0 + w F_1 + d F_2)``, it is a
continuous extension of the method::

    y(t + theta h) = y^n + h (b_0(theta) F_0 + b_1(theta) F_1 + b_2(theta) F_2)

with, for ``theta <= gamma`` (``s = theta/gamma``, Hermite basis
``H00, H01, H10, H11`` of ``s``)::

    b_0 = d H01 + gamma H10,   b_1 = d H01 + gamma H11,   b_2 = 0

and for ``theta > gamma`` (``s = (theta - gamma)/(1 - gamma)``)::

    b_0 = d H00 + w H01,   b_1 = d H00 + w H01 + (1 - gamma) H10,
    b_2 = d H01 + (1 - gamma) H11

(``b = (d, d, 0)`` at the stage, ``(w, w, d)`` at the step's end). It is C1
in time and its local error is that of the stages, ``O(h^3)``: the frames
are second order, as the steps. Every row is updated from the same
weighted stage rates as the step itself (:func:`.trbdf2._update`): ``V``,
``u``, ``E`` and the faces from the face fluxes, so a frame's mass,
momentum and energy balance the boundary impulse and work over ``[t, t +
theta h]`` (the same weights) to round-off; ``phi`` (and ``phi_tilde`` for
finite ``mu_tilde``) from the Eq. 2 (3) rates, with the equilibrium
``phi_tilde = max(phi_tilde^n, f(phi))`` of the stages; the Eq. 5
dissipation from the stage rates ``w_k`` with the same weights (at
``theta = gamma`` and 1 the stage record's own quadrature); ``sigma`` by
Eq. 12 within each stage, linear in the dissipation there (the stage's mean
``rho_s``, as :func:`.stepping._accept`); ``e_num`` gains ``Delta e_th -
de`` as the step's does.
"""
from __future__ import annotations

import numpy as np

from ..._numba import njit
from ...material import f as f_eq
from ...tableau import TR_BDF2
from .. import state as st
from ..bulk import thermal_energy_of
from ..state import ACC_PISTON_IMPULSE, ACC_PISTON_WORK, ACC_WALL_IMPULSE, ACC_WALL_WORK
from .layout import DENSE_F0, FS_G, FS_H, FS_PF, FS_UF, FS_W, SREC_DE, SREC_SIG

GAMMA = TR_BDF2.gamma
D = TR_BDF2.d
W = TR_BDF2.w


@njit(cache=True)
def weights(theta, b):
    """The weights ``b_k(theta)``, k = 0, 1, 2, of the stage rates in
    ``y(t + theta h) = y^n + h sum_k b_k F_k`` (module docstring), into
    ``b``; ``theta`` in [0, 1]."""
    if theta <= GAMMA:
        s = theta / GAMMA
        span = GAMMA
    else:
        s = (theta - GAMMA) / (1.0 - GAMMA)
        span = 1.0 - GAMMA
    s2 = s * s
    s3 = s2 * s
    h00 = 2.0 * s3 - 3.0 * s2 + 1.0
    h01 = 3.0 * s2 - 2.0 * s3
    h10 = s3 - 2.0 * s2 + s
    h11 = s3 - s2
    if theta <= GAMMA:
        b[0] = D * h01 + span * h10
        b[1] = D * h01 + span * h11
        b[2] = 0.0
    else:
        b[0] = D * h00 + W * h01
        b[1] = D * h00 + W * h01 + span * h10
        b[2] = D * h01 + span * h11


@njit(cache=True)
def _weighted(rates, b, row, j):
    """sum_k b_k F_k[row, j] over the stages (F_0 kept in DENSE_F0)."""
    return b[0] * rates[DENSE_F0, row, j] + b[1] * rates[1, row, j] + b[2] * rates[2, row, j]


@njit(cache=True)
def dense_state(theta, h, dm, start, rates, stages, m, equilibrium, out):
    """The state at ``t + theta h`` inside the last accepted step (length
    ``h``, s; cell mass ``dm``, kg m-2): ``start = (q0, xf0, acc0)`` the
    state, faces and accounts at the step's start, ``rates`` the stage
    rates (``rates[DENSE_F0]`` = F_0, ``rates[1]``, ``rates[2]``),
    ``stages`` the stage record, ``m`` the model, ``equilibrium`` the
    phi_tilde mode; into ``out = (q, xf, acc)``: the rows of
    :mod:`~meso_ddt.transient.state` (the others copied from ``q0``), the
    faces (m) and the accounts with the piston and wall impulse (Pa s) and
    work (J m-2) up to that time (module docstring)."""
    q0, xf0, acc0 = start
    q, xf, acc = out
    N = xf0.shape[0] - 1
    b = np.empty(3)
    weights(theta, b)
    uw = np.empty(N + 1)
    pw = np.empty(N + 1)
    puw = np.empty(N + 1)
    for j in range(N + 1):
        uw[j] = _weighted(rates, b, FS_UF, j)
        pw[j] = _weighted(rates, b, FS_PF, j)
        puw[j] = (b[0] * rates[DENSE_F0, FS_PF, j] * rates[DENSE_F0, FS_UF, j]
                  + b[1] * rates[1, FS_PF, j] * rates[1, FS_UF, j]
                  + b[2] * rates[2, FS_PF, j] * rates[2, FS_UF, j])
        xf[j] = xf0[j] + h * uw[j]
    for k in range(acc0.shape[0]):
        acc[k] = acc0[k]
    acc[ACC_PISTON_IMPULSE] += h * pw[0]
    acc[ACC_PISTON_WORK] += h * puw[0]
    acc[ACC_WALL_IMPULSE] += h * pw[N]
    acc[ACC_WALL_WORK] += h * puw[N]
    for r in range(q0.shape[0]):
        for i in range(q0.shape[1]):
            q[r, i] = q0[r, i]
    hm = h / dm
    for i in range(N):
        V = q0[st.V, i] + hm * (uw[i + 1] - uw[i])
        u = q0[st.U, i] - hm * (pw[i + 1] - pw[i])
        E = q0[st.E, i] - hm * (puw[i + 1] - puw[i])
        phi = q0[st.PHI, i] + h * _weighted(rates, b, FS_G, i)
        pt0 = q0[st.PHI_TILDE, i]
        if equilibrium:
            pt = max(pt0, f_eq(m, phi))
        else:
            pt = pt0 + h * _weighted(rates, b, FS_H, i)
        de = h * _weighted(rates, b, FS_W, i)
        # Eq. 12 within the stage that holds theta, linear in its dissipation
        k = 1 if theta <= GAMMA else 2
        d0 = stages[SREC_DE, k - 1, i]
        d1 = stages[SREC_DE, k, i]
        fr = (de - d0) / (d1 - d0) if d1 > d0 else 0.0
        fr = min(max(fr, 0.0), 1.0)
        s0 = stages[SREC_SIG, k - 1, i]
        q[st.SIGMA, i] = s0 + fr * (stages[SREC_SIG, k, i] - s0)
        eth0 = thermal_energy_of(m, q0[st.V, i], q0[st.U, i], q0[st.E, i], q0[st.PHI, i], pt0)
        q[st.V, i] = V
        q[st.U, i] = u
        q[st.E, i] = E
        q[st.PHI, i] = phi
        q[st.PHI_TILDE, i] = pt
        q[st.E_DISS, i] = q0[st.E_DISS, i] + de
        q[st.E_NUM, i] = q0[st.E_NUM, i] + (thermal_energy_of(m, V, u, E, phi, pt) - eth0) - de
