"""Banded solves of one Newton increment of the implicit scheme: after the
per-cell elimination (:func:`.cells.eliminate_cells`) the unknowns are
``(dP_i, du_i)``, a 2x2 block system, block-tridiagonal at first order
(block Thomas) and block-pentadiagonal with the limited slopes
differentiated (block LU without pivoting); then back to ``(dV, du, dphi,
dphi_tilde)`` per cell in rows ``R_INC_*``. ``g_dm`` is ``g/dm`` (s kg-1
m2), the stage coefficient per unit cell mass.
"""
from __future__ import annotations

import math

from ..._numba import njit
from .faces import face_jacobian
from .layout import (R_D0, R_D1, R_FA, R_FB, R_FC, R_FE, R_I00, R_I01, R_I10, R_I11, R_INC_PHI, R_INC_PT,
                     R_INC_U, R_INC_V, R_LU, R_M, R_MF, R_MT, R_PC, R_Q, R_QT, R_S)


@njit(cache=True)
def _back_to_cells(wk, i, x0, x1):
    """(dP_i, du_i) -> dV, du, dphi, dpt of cell i."""
    dV = (wk[R_PC, i] - x0) / wk[R_S, i]
    wk[R_INC_V, i] = dV
    wk[R_INC_U, i] = x1
    wk[R_INC_PHI, i] = wk[R_Q, i] + wk[R_M, i] * dV
    wk[R_INC_PT, i] = wk[R_QT, i] + wk[R_MT, i] * dV


@njit(cache=True, error_model="numpy")
def solve_tridiagonal(N, g_dm, wk):
    """First-order (no slopes) system: 2x2 block-tridiagonal in (dP_i, du_i),
    block Thomas. Cell rows: ``-dP_i - S_i g_dm (du*_{i+1} - du*_i)`` (the V
    row times S) and ``du_i + g_dm (dP*_{i+1} - dP*_i)``, with the face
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
        sl = S * g_dm
        jl = i          # left face
        jr = i + 1      # right face
        b00 = -1.0 - sl * (fc[jr] + fc[jl])
        b01 = -sl * fe[jr] + sl * fa[jl]
        b10 = g_dm * (fa[jr] - fe[jl])
        b11 = 1.0 + g_dm * (fb[jr] + fb[jl])
        d0 = wk[R_D0, i]
        d1 = wk[R_D1, i]
        if i > 0:
            a00 = sl * fc[jl]
            a01 = sl * fe[jl]
            a10 = -g_dm * fa[jl]
            a11 = -g_dm * fb[jl]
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
        c10 = g_dm * fe[jr]
        c11 = -g_dm * fb[jr]
    x0 = 0.0
    x1 = 0.0
    for i in range(N - 1, -1, -1):
        d0 = wk[R_D0, i]
        d1 = wk[R_D1, i]
        if i < N - 1:
            sl = wk[R_S, i] * g_dm
            jr = i + 1
            d0 -= sl * fc[jr] * x0 - sl * fa[jr] * x1
            d1 -= g_dm * fe[jr] * x0 - g_dm * fb[jr] * x1
        x0 = wk[R_I00, i] * d0 + wk[R_I01, i] * d1
        x1 = wk[R_I10, i] * d0 + wk[R_I11, i] * d1
        _back_to_cells(wk, i, x0, x1)
    return True


@njit(cache=True, inline="always")
def _cell_block(wk, i, o, g_dm, N):
    """Block (offset o = k - i, -2..2) of cell i's rows in (dP_k, du_k):
    ``D delta_o0 + Q_i (M[i+1, o+1] - M[i, o+2])``, ``D = diag(-1, 1)``,
    ``Q_i = [[0, -S_i g_dm], [g_dm, 0]]``."""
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
    sl = wk[R_S, i] * g_dm
    b00 = -sl * m10
    b01 = -sl * m11
    b10 = g_dm * m00
    b11 = g_dm * m01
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
def solve_pentadiagonal(N, g_dm, wk):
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
        A1 = _cell_block(wk, i, -1, g_dm, N)
        B = _cell_block(wk, i, 0, g_dm, N)
        C1 = _cell_block(wk, i, 1, g_dm, N) if i + 1 < N else (0.0, 0.0, 0.0, 0.0)
        C2 = _cell_block(wk, i, 2, g_dm, N) if i + 2 < N else (0.0, 0.0, 0.0, 0.0)
        r0 = wk[R_D0, i]
        r1 = wk[R_D1, i]
        if i >= 2:
            A2 = _cell_block(wk, i, -2, g_dm, N)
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
def newton_increment(N, g_dm, wk, penta):
    """The (dP, du) system of one Newton increment after
    :func:`eliminate_cells` -- pentadiagonal with the slopes differentiated
    (``penta``) or tridiagonal (first order) -- and back substitution to
    (dV, du, dphi, dpt) in R_INC_V, R_INC_U, R_INC_PHI, R_INC_PT. Returns False on a
    singular pivot."""
    if penta:
        return solve_pentadiagonal(N, g_dm, wk)
    return solve_tridiagonal(N, g_dm, wk)
