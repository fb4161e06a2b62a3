"""Face states of the implicit scheme and their linearization: limited
slopes of ``P`` and ``u`` (mirror ghosts at the piston and the wall, as
the explicit scheme), the acoustic Riemann solver with the impedances
frozen over the step (:func:`~meso_ddt.transient.riemann.acoustic_flux`),
the half Riemann problems of the piston and the wall
(:mod:`~meso_ddt.transient.boundaries`), and the blocks of the face states
in the cell increments for the Newton matrix (:mod:`.banded`). There is no
Hancock predictor: the time integrator supplies the second order in time.
"""
from __future__ import annotations

from ..._numba import njit
from ..boundaries import piston_face, wall_face
from ..muscl import slope_d
from ..riemann import acoustic_flux
from .layout import (R_FA, R_FB, R_FC, R_FE, R_MF, R_P, R_PF, R_SLOPE_P, R_SLOPE_U, R_SP0, R_SPM, R_SPP, R_SU0,
                     R_SUM, R_SUP, R_UF, R_Z)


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
    dP = wk[R_SLOPE_P]
    du = wk[R_SLOPE_U]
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
