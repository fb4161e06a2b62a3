"""Tridiagonal solves of the sphere's implicit stages (docs/model.md).

A stage solves ``(I - ch A - ch diag(jac)) x = r`` with ``A`` the
conduction operator (coefficients ``L``, ``U`` of the grid) and ``jac`` the
reaction Jacobian, non-zero only in the hot centre rows. The matrix
``I - ch A`` is factored once per step size, from the outer face inwards,
so that hot rows ``0..ih`` are re-factored alone (:func:`solve_partial`).
"""
from __future__ import annotations

import math

from .._numba import njit
from .layout import F_CF, F_IM, F_QF, G_L, G_U

# floating-point freedoms of the sphere kernels: reassociation (vector
# reductions) and fused multiply-adds; no finite-math assumptions (the NaN
# checks stay)
FAST = {"reassoc", "contract", "nsz", "arcp"}


@njit(cache=True)
def thomas(lo, di, up, rhs, out, cp):
    """Solve the tridiagonal system (lo[i] x[i-1] + di[i] x[i] + up[i] x[i+1] = rhs[i]).

    ``cp`` is scratch of the same length. ``lo[0]`` and ``up[-1]`` are ignored.
    """
    n = di.shape[0]
    m = di[0]
    cp[0] = up[0] / m
    out[0] = rhs[0] / m
    for i in range(1, n):
        m = di[i] - lo[i] * cp[i - 1]
        cp[i] = up[i] / m
        out[i] = (rhs[i] - lo[i] * out[i - 1]) / m
    for i in range(n - 2, -1, -1):
        out[i] -= cp[i] * out[i + 1]


@njit(cache=True, fastmath=FAST)
def factor_conduction(ch, g, F):
    """Factor ``M = I - ch A`` into ``F`` by elimination from the outer face
    inwards: ``F[F_IM, i] = 1/m_i``, ``F[F_CF, i] = lo_i/m_i``,
    ``F[F_QF, i] = -up_i/m_i`` with ``m_i = d_i - up_i cf[i+1]``
    (``lo = -ch L``, ``up = -ch U``, ``d = 1 + ch (L + U)``)."""
    L = g[G_L]
    U = g[G_U]
    cf = F[F_CF]
    im = F[F_IM]
    qf = F[F_QF]
    n = L.shape[0]
    c_next = 0.0
    for i in range(n - 1, -1, -1):
        m = 1.0 + ch * (L[i] + U[i]) + ch * U[i] * c_next
        im[i] = 1.0 / m
        cf[i] = -ch * L[i] / m
        qf[i] = ch * U[i] / m
        c_next = cf[i]


@njit(cache=True, fastmath=FAST)
def solve_partial(r, x, ch, g, F, jac, ih, cfh):
    """Solve ``(I - ch A - ch diag(jac)) x = r``, ``jac = 0`` above node
    ``ih``: the shared factors ``F`` (:func:`factor_conduction`) serve nodes
    ``ih+1..N-1`` (one fused multiply-add per node and sweep on the
    dependency chain), fresh ones (``cfh``, scratch) nodes ``0..ih``.
    ``x`` may alias ``r``. Returns (min, max) of ``x``."""
    cf = F[F_CF]
    im = F[F_IM]
    qf = F[F_QF]
    n = r.shape[0]
    y_next = 0.0
    for i in range(n - 1, ih, -1):
        y_next = r[i] * im[i] + qf[i] * y_next
        x[i] = y_next
    hot_sweep(r, x, ch, g, cf, jac, ih, y_next, cfh)
    x_lo = x[0]
    x_hi = x[0]
    for i in range(1, ih + 1):
        x_lo = min(x_lo, x[i])
        x_hi = max(x_hi, x[i])
    for i in range(max(ih + 1, 1), n):
        x[i] -= cf[i] * x[i - 1]
        x_lo = min(x_lo, x[i])
        x_hi = max(x_hi, x[i])
    return x_lo, x_hi


@njit(cache=True, fastmath=FAST)
def hot_sweep(r, x, ch, g, cf, jac, ih, y_next, cfh):
    """Backward elimination of nodes ``ih..0`` (fresh factors into ``cfh``)
    given ``y_{ih+1} = y_next``, then the forward substitution of nodes
    ``1..ih``."""
    L = g[G_L]
    U = g[G_U]
    n = r.shape[0]
    c_next = cf[ih + 1] if ih + 1 < n else 0.0
    for i in range(ih, -1, -1):
        inv = 1.0 / (1.0 + ch * (L[i] + U[i] - jac[i]) + ch * U[i] * c_next)
        c_next = -ch * L[i] * inv
        cfh[i] = c_next
        y_next = (r[i] + ch * U[i] * y_next) * inv
        x[i] = y_next
    for i in range(1, ih + 1):
        x[i] -= cfh[i] * x[i - 1]


@njit(cache=True, fastmath=FAST)
def value_range(x):
    """(min, max) of ``x`` with four independent accumulators (no
    dependency chain through the compares); (nan, nan) if any entry is NaN."""
    n = x.shape[0]
    a0 = a1 = a2 = a3 = x[0]
    b0 = b1 = b2 = b3 = x[0]
    s = 0.0
    i = 0
    while i + 4 <= n:
        v0, v1, v2, v3 = x[i], x[i + 1], x[i + 2], x[i + 3]
        a0 = min(a0, v0)
        a1 = min(a1, v1)
        a2 = min(a2, v2)
        a3 = min(a3, v3)
        b0 = max(b0, v0)
        b1 = max(b1, v1)
        b2 = max(b2, v2)
        b3 = max(b3, v3)
        s += (v0 + v1) + (v2 + v3)
        i += 4
    while i < n:
        a0 = min(a0, x[i])
        b0 = max(b0, x[i])
        s += x[i]
        i += 1
    if not (s == s):
        return math.nan, math.nan
    return min(min(a0, a1), min(a2, a3)), max(max(b0, b1), max(b2, b3))


@njit(cache=True)
def weighted_sums(w, x, y):
    """(sum w x, sum w y): the volume averages of a sphere (``w`` the volume
    fractions), summed in one fixed order (four interleaved partial sums,
    no fast-math reassociation), so that they do not depend on how LLVM
    vectorizes the caller."""
    n = w.shape[0]
    a0 = a1 = a2 = a3 = 0.0
    b0 = b1 = b2 = b3 = 0.0
    i = 0
    while i + 4 <= n:
        a0 += w[i] * x[i]
        a1 += w[i + 1] * x[i + 1]
        a2 += w[i + 2] * x[i + 2]
        a3 += w[i + 3] * x[i + 3]
        b0 += w[i] * y[i]
        b1 += w[i + 1] * y[i + 1]
        b2 += w[i + 2] * y[i + 2]
        b3 += w[i + 3] * y[i + 3]
        i += 4
    while i < n:
        a0 += w[i] * x[i]
        b0 += w[i] * y[i]
        i += 1
    return (a0 + a1) + (a2 + a3), (b0 + b1) + (b2 + b3)
