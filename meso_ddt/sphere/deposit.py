"""Deposition of the bulk dissipation in the localization centre (Eqs. 12,
21; docs/model.md).

All dissipation goes into ``r <= r_c`` uniformly; ``sigma = (r_c/r_o)^3``
grows linearly with the cumulative dissipation (Eq. 12 integrated exactly),
so the deposit over a stage is integrated exactly while ``r_c`` grows (the
closed form of the overlap of each radial cell with ``r <= r_c``). The
volume-weighted deposit equals the bulk dissipation to round-off (Eq. 20).
"""
from __future__ import annotations

import math

from .._numba import njit
from ..tableau import TR_BDF2
from .layout import B_DEP1, B_DEP2, B_DEPT, G_A, G_B
from .linalg import FAST

GAMMA = TR_BDF2.gamma          # TR-BDF2 stage fraction (meso_ddt.tableau)


@njit(cache=True)
def _overlap_integral(lo, hi, a, b, lg):
    """Integral over sigma in [lo, hi] of clip(sigma - a, 0, b - a) / sigma;
    ``lg = log(hi/lo)`` (the logs of the two parts add up to it, which
    saves one)."""
    acc = 0.0
    # part inside [a, b]: (sigma - a)/sigma
    l1 = max(lo, a)
    h1 = min(hi, b)
    l_in = 0.0
    if h1 > l1:
        l_in = lg if (l1 == lo and h1 == hi) else math.log1p((h1 - l1) / l1)
        acc += (h1 - l1) - a * l_in if a > 0.0 else h1 - l1
    # part above b: (b - a)/sigma
    l2 = max(lo, b)
    if hi > l2:
        if l2 == lo:
            l_up = lg
        elif l1 == lo and h1 == l2:
            l_up = lg - l_in          # log(hi/b) = log(hi/lo) - log(b/lo)
        else:
            l_up = math.log1p((hi - l2) / l2)
        acc += (b - a) * l_up
    return acc


@njit(cache=True)
def point_weights(sigma, a, b, out):
    """Rate weights of Eq. 21: dT_i/dt = (de_s/dt / c_v) * out[i].

    ``out[i] = overlap_i / (sigma (b_i - a_i))`` with ``sigma = (r_c/r_o)^3``;
    ``sum_i (b_i - a_i) out[i] = 1``.
    """
    n = a.shape[0]
    s = min(sigma, 1.0)
    for i in range(n):
        ov = min(max(s - a[i], 0.0), b[i] - a[i])
        out[i] = ov / (s * (b[i] - a[i]))


@njit(cache=True, fastmath=FAST)
def deposit(dE, sigma1, sigma2, a, b, c_v, out):
    """Temperature increments (K) for depositing ``dE`` (J/kg) while
    ``sigma = (r_c/r_o)^3`` grows from ``sigma1`` to ``sigma2`` (Eqs. 12, 21).

    Integrated exactly over the growth (r_c^3 is linear in the cumulative
    dissipation); beyond r_c = r_o the deposit is uniform. The volume-weighted
    sum of ``out`` equals ``dE / c_v`` to round-off. Cells wholly inside the
    old ``r_c`` all get the same increment (one ``log1p``), cells outside the
    new one zero; only the few cells ``r_c`` crosses need the overlap
    integral. Returns (min, max) of ``out``.
    """
    n = a.shape[0]
    if dE == 0.0:
        for i in range(n):
            out[i] = 0.0
        return 0.0, 0.0
    s1 = min(sigma1, 1.0)
    s2 = min(sigma2, 1.0)
    k1 = 0                       # cells 0..k1-1 lie inside the old r_c
    while k1 < n and b[k1] <= s1:
        k1 += 1
    point = s2 - s1 <= 1e-13 * s1
    k2 = k1                      # cells k2.. lie outside the new r_c
    while k2 < n and a[k2] < (s1 if point else s2):
        k2 += 1
    if point:                    # point weights (Eq. 21) at s1
        f_in = 1.0
        v_in = 1.0
        for i in range(k1, k2):
            out[i] = min(max(s1 - a[i], 0.0), b[i] - a[i])
    else:
        # fraction of dE spent while r_c < r_o (sigma linear in E)
        f_in = 1.0 if sigma2 <= 1.0 else (s2 - s1) / (sigma2 - sigma1)
        v_in = math.log1p((s2 - s1) / s1)
        for i in range(k1, k2):
            out[i] = _overlap_integral(s1, s2, a[i], b[i], v_in)
    # overlap per unit volume: v_in inside, out[i]/(b_i - a_i) where r_c crosses
    tot = v_in * (b[k1 - 1] if k1 > 0 else 0.0)      # sum of (b_i - a_i) telescopes
    for i in range(k1, k2):
        tot += out[i]
    g = dE / c_v * f_in / tot
    u = dE / c_v * (1.0 - f_in)
    v = g * v_in + u
    for i in range(k1):
        out[i] = v
    d_lo = v if k1 > 0 else math.inf
    d_hi = v if k1 > 0 else -math.inf
    for i in range(k1, k2):
        out[i] = g * out[i] / (b[i] - a[i]) + u
        d_lo = min(d_lo, out[i])
        d_hi = max(d_hi, out[i])
    for i in range(k2, n):
        out[i] = u
    if k2 < n:
        d_lo = min(d_lo, u)
        d_hi = max(d_hi, u)
    return d_lo, d_hi


@njit(cache=True, fastmath=FAST)
def step_deposits(dE1, dE, sig0, sig1, sig2, g, c_v, bufs):
    """Deposits (K) of one TR-BDF2 step: ``bufs[B_DEP1]`` over the first
    stage (``dE1`` J/kg while sigma goes sig0 -> sig1), ``bufs[B_DEPT]``
    over the whole step (``dE``, sig0 -> sig1 -> sig2); ``bufs[B_DEP2]`` is
    scratch. Returns bounds (lower, upper) on the whole step's deposit: the
    sums of the two deposits' own extremes (the maximum principle check
    needs no more)."""
    a = g[G_A]
    b = g[G_B]
    dep1 = bufs[B_DEP1]
    dep2 = bufs[B_DEP2]
    dept = bufs[B_DEPT]
    lo1, hi1 = deposit(dE1, sig0, sig1, a, b, c_v, dep1)
    lo2, hi2 = deposit(dE - dE1, sig1, sig2, a, b, c_v, dep2)
    for i in range(a.shape[0]):
        dept[i] = dep1[i] + dep2[i]
    return lo1 + lo2, hi1 + hi2


@njit(cache=True)
def quad_interp(theta, v0, vg, v1):
    """Quadratic through (0, v0), (GAMMA, vg), (1, v1), evaluated at theta."""
    e1 = vg - v0
    e2 = v1 - v0
    B = (e1 - GAMMA * e2) / (GAMMA * GAMMA - GAMMA)
    return v0 + (e2 - B) * theta + B * theta * theta
