"""Hot-spot sphere: radial finite volumes and an implicit TR-BDF2 step
(paper Eqs. 13-14 and 21; DESIGN 1.4-1.5).

Equations (Eq. 13 with the missing ``rho_s`` restored, Eq. 14)::

    rho_s0 c_v dT_hat/dt = k/r^2 d/dr(r^2 dT_hat/dr) + rho_s0 q w + S_hat
    dlam_hat/dt          = w,      w = z (1 - lam_hat) exp(-T_a / T_hat)

with zero flux at r = 0 and r = r_o. The sphere receives the bulk Eq. 5
dissipation per unit mass ``dE`` (J/kg) inside ``r <= r_c`` (Eq. 21): its
volume-averaged temperature rises by exactly ``dE / c_v``.

Discretization: ``N`` equal radial cells on ``[0, r_o]``; cell ``i`` spans
``[i, i+1] * r_o/N``. Radii enter the kernels normalized, ``sigma = (r/r_o)^3``
(so the volume fraction of cell i is ``b_i - a_i`` with ``a_i = (i/N)^3``,
``b_i = ((i+1)/N)^3``). The conduction operator is a three-point flux
difference, so ``sum_i (b_i - a_i) (A T)_i = 0`` to round-off.

Time stepping: TR-BDF2 (gamma = 2 - sqrt 2), L-stable and stiffly accurate.
Both stages solve ``U - c h F(U) = rhs`` with the same ``c = 1 - 1/sqrt 2``.
``lam_hat`` is eliminated exactly per cell, so each Newton iteration is one
tridiagonal (Thomas) solve. Deposition is integrated exactly over each stage
(closed form of the overlap as ``r_c`` grows), so deposited energy equals the
bulk dissipation to round-off. All kernels take arrays and floats only.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ._numba import njit, prange

GAMMA = 2.0 - math.sqrt(2.0)               # TR-BDF2 stage fraction
C_STAGE = 1.0 - 1.0 / math.sqrt(2.0)       # = GAMMA/2 = (1-GAMMA)/(2-GAMMA)
W_STAR = 1.0 / (GAMMA * (2.0 - GAMMA))     # BDF2 weight of the stage value
W_N = (1.0 - GAMMA) ** 2 / (GAMMA * (2.0 - GAMMA))  # BDF2 weight of U_n (subtracted)
# embedded error estimate (Hosea & Shampine 1996): h (E1 f_n + E2 f_g + E3 f_n+1)
E1 = (math.sqrt(2.0) - 1.0) / 3.0
E2 = -1.0 / 3.0
E3 = (2.0 - math.sqrt(2.0)) / 3.0

# rows of the per-sphere workspace (shape (N_WORK, N)); rows 12-14 hold the
# factors of I - C_STAGE h A for trbdf2_step
N_WORK = 15
# floating-point freedoms of the sphere kernels: reassociation (vector
# reductions) and fused multiply-adds; no finite-math assumptions (the NaN
# checks stay)
FAST = {"reassoc", "contract", "nsz", "arcp"}
# reaction heating (K per stage) below which a node is treated as inert:
# 30x below the Newton tolerance at 300 K (1e-10 (1 + T)), so that over a
# run of ~1e4 stages the neglected heating stays below 1e-5 K
EPS_REACT = 1e-9
# Newton corrections below TAIL * tolerance are not carried outwards
TAIL = 1e-3


@dataclass(frozen=True)
class SphereGrid:
    """Radial finite-volume grid of one localization sphere.

    ``r`` are cell centres (m), ``r_faces`` the N+1 faces, ``a``/``b`` the
    normalized inner/outer ``(r/r_o)^3`` of each cell, ``w = b - a`` the volume
    fractions (sum 1), ``L``/``U`` the conduction coefficients (1/s) to the
    inner/outer neighbour.
    """

    N: int
    r_o: float
    r: np.ndarray
    r_faces: np.ndarray
    a: np.ndarray
    b: np.ndarray
    w: np.ndarray
    L: np.ndarray
    U: np.ndarray


def make_grid(N: int, r_o: float, alpha: float) -> SphereGrid:
    """Grid of ``N`` equal cells on [0, r_o] for diffusivity ``alpha`` (m^2/s)."""
    if int(N) != N or N < 2:
        raise ValueError(f"N = {N!r} is out of range: must be an integer >= 2")
    N = int(N)
    dr = r_o / N
    faces = np.arange(N + 1) * dr
    a = (np.arange(N) / N) ** 3
    b = (np.arange(1, N + 1) / N) ** 3
    w = b - a
    vol = (faces[1:] ** 3 - faces[:-1] ** 3) / 3.0     # volume / (4 pi)
    flux = alpha * faces ** 2 / dr                      # conductance / (4 pi)
    L = np.zeros(N)
    U = np.zeros(N)
    L[1:] = flux[1:-1] / vol[1:]
    U[:-1] = flux[1:-1] / vol[:-1]
    r = 0.5 * (faces[1:] + faces[:-1])
    return SphereGrid(N, r_o, r, faces, a, b, w, L, U)


# ----------------------------------------------------------------------
# linear algebra and operators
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


@njit(cache=True)
def apply_conduction(T, L, U, out):
    """out = A T, the finite-volume conduction operator (K/s)."""
    n = T.shape[0]
    for i in range(n):
        acc = 0.0
        if i > 0:
            acc += L[i] * (T[i - 1] - T[i])
        if i < n - 1:
            acc += U[i] * (T[i + 1] - T[i])
        out[i] = acc


@njit(cache=True)
def reaction_rate(T, lam, z, T_a):
    """w = z (1 - lam) exp(-T_a/T) (1/s), Eq. 14."""
    if z == 0.0:
        return 0.0
    return z * (1.0 - lam) * math.exp(-T_a / T)


# ----------------------------------------------------------------------
# deposition (Eq. 21)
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
def step_deposits(dE1, dE, sig0, sig1, sig2, a, b, c_v, dep1, dep2, dept):
    """Deposits (K) of one TR-BDF2 step: ``dep1`` over the first stage
    (``dE1`` J/kg while sigma goes sig0 -> sig1), ``dept`` over the whole
    step (``dE``, sig0 -> sig1 -> sig2); ``dep2`` is scratch. Returns
    bounds (lower, upper) on ``dept``: the sums of the two deposits' own
    extremes (the maximum principle check needs no more)."""
    lo1, hi1 = deposit(dE1, sig0, sig1, a, b, c_v, dep1)
    lo2, hi2 = deposit(dE - dE1, sig1, sig2, a, b, c_v, dep2)
    for i in range(a.shape[0]):
        dept[i] = dep1[i] + dep2[i]
    return lo1 + lo2, hi1 + hi2


# ----------------------------------------------------------------------
# implicit stage
@njit(cache=True, fastmath=FAST)
def linear_limit(ch, qc, z, T_a):
    """Temperature (K) at or below which the reaction is negligible in a
    stage of coefficient ``ch`` (s): there ``ch qc k <= EPS_REACT`` (K), with
    ``k = z exp(-T_a/T)``, below the Newton tolerance (~3e-8 K at 300 K), so such
    nodes are treated as inert (no ``exp``, no Jacobian term; their
    ``lam_hat`` moves by less than ``EPS_REACT / qc``). ``inf`` when no
    temperature makes the reaction count (``z = 0``, or ``ch qc z`` itself
    negligible)."""
    x = z * ch * qc / EPS_REACT
    if not (x > 1.0):
        return math.inf
    return T_a / math.log(x)


@njit(cache=True, fastmath=FAST)
def factor_conduction(ch, L, U, cf, im, qf):
    """Factor ``M = I - ch A`` by elimination from the outer face inwards,
    so that a change of the diagonal at the hot centre nodes ``0..ih`` only
    needs those nodes re-factored (:func:`solve_partial`): ``im[i] = 1/m_i``,
    ``cf[i] = lo_i/m_i``, ``qf[i] = -up_i/m_i`` with ``m_i = d_i - up_i cf[i+1]``
    (``lo = -ch L``, ``up = -ch U``, ``d = 1 + ch (L + U)``)."""
    n = L.shape[0]
    c_next = 0.0
    for i in range(n - 1, -1, -1):
        m = 1.0 + ch * (L[i] + U[i]) + ch * U[i] * c_next
        im[i] = 1.0 / m
        cf[i] = -ch * L[i] / m
        qf[i] = ch * U[i] / m
        c_next = cf[i]


@njit(cache=True, fastmath=FAST)
def solve_partial(r, x, ch, L, U, cf, im, qf, jac, ih, cfh):
    """Solve ``(I - ch A - ch diag(jac)) x = r``, ``jac = 0`` above node
    ``ih``: the shared factors ``cf, im, qf`` (:func:`factor_conduction`)
    serve nodes ``ih+1..N-1`` (one fused multiply-add per node and sweep on
    the dependency chain), fresh ones (``cfh``, scratch) nodes ``0..ih``.
    ``x`` may alias ``r``. Returns (min, max) of ``x``."""
    n = r.shape[0]
    y_next = 0.0
    for i in range(n - 1, ih, -1):
        y_next = r[i] * im[i] + qf[i] * y_next
        x[i] = y_next
    _hot_sweep(r, x, ch, L, U, cf, jac, ih, y_next, cfh)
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
def _hot_sweep(r, x, ch, L, U, cf, jac, ih, y_next, cfh):
    """Backward elimination of nodes ``ih..0`` (fresh factors into ``cfh``)
    given ``y_{ih+1} = y_next``, then the forward substitution of nodes
    ``1..ih``."""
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
def _residual(T, rhs_T, rhs_L, ch, L, U, qc, z, T_a, T_lin, jac, res, top):
    """Newton residual ``-(T - ch (A T + qc k (1 - rhs_L)/(1 + ch k)) - rhs_T)``
    and reaction Jacobian ``jac`` of rows ``0..top``; returns the highest
    row above ``T_lin`` (-1 if none)."""
    n = T.shape[0]
    ih = -1
    for i in range(top + 1):
        acc = 0.0
        if i > 0:
            acc += L[i] * (T[i - 1] - T[i])
        if i < n - 1:
            acc += U[i] * (T[i + 1] - T[i])
        jac[i] = 0.0
        if T[i] > T_lin:
            u = 1.0 / T[i]
            kk = z * math.exp(-T_a * u)
            den = 1.0 / (1.0 + ch * kk)
            g = qc * kk * (1.0 - rhs_L[i]) * den
            acc += g
            # d/dT of qc k (1-rhs_L)/(1+ch k), k' = k T_a/T^2
            jac[i] = g * T_a * u * u * den
            ih = i
        res[i] = -(T[i] - ch * acc - rhs_T[i])
    return ih


@njit(cache=True, fastmath=FAST)
def _clip_lam(rhs_T, rhs_L, qc, i):
    """A stage right-hand side may ask for lam > 1 (the BDF2 extrapolation,
    or a burning node): take the excess back out of T too, so that
    c_v T - q lam (the energy) is unchanged and lam <= 1."""
    if rhs_L[i] > 1.0:
        rhs_T[i] -= qc * (rhs_L[i] - 1.0)
        rhs_L[i] = 1.0


@njit(cache=True, fastmath=FAST)
def _hottest(T, T_lin, top):
    """Highest node in ``0..top`` above ``T_lin`` (-1 if none)."""
    i = top
    while i >= 0 and not (T[i] > T_lin):
        i -= 1
    return i


@njit(cache=True, fastmath=FAST)
def _finish(T, lam, rhs_L, ch, z, T_a, T_lin, iters):
    """``lam`` from the converged ``T`` (exact elimination); returns
    ``iters``, or -1 if some ``T <= 0`` (or NaN)."""
    n = T.shape[0]
    ok = True
    for i in range(n):
        lam[i] = rhs_L[i]
        ok = ok and T[i] > 0.0
    if not ok:
        return -1
    for i in range(_hottest(T, T_lin, n - 1) + 1):
        if T[i] > T_lin:
            kk = ch * z * math.exp(-T_a / T[i])
            lam[i] = (rhs_L[i] + kk) / (1.0 + kk)
    return iters


@njit(cache=True, fastmath=FAST)
def stage_solve(T, lam, rhs_T, rhs_L, ch, L, U, cf, im, qf, qc, z, T_a, T_lin, wk, maxit, tol):
    """Solve one implicit stage ``X - ch F(X) = rhs`` in place by Newton.

    On entry ``T`` holds the guess; on exit ``T``, ``lam`` hold the
    solution. ``lam`` is eliminated exactly per cell:
    ``lam = (rhs_L + ch k) / (1 + ch k)``, ``k = z exp(-T_a/T)``, which stays
    in [0, 1] for ``rhs_L`` in [0, 1] (the caller clips, :func:`_clip_lam`).
    Nodes at or below ``T_lin``
    (:func:`linear_limit`) are inert, so their rows are linear: the first
    Newton step satisfies them exactly, and a sphere with no hot node is
    done after it. Later steps only have residuals in the hot rows
    ``0..ih``; their correction decays outwards by ``|cf| < 1`` per node and
    is carried until it is below ``TAIL`` of the tolerance. ``cf, im, qf``: the
    factors of ``I - ch A`` (:func:`factor_conduction`). ``qc = q / c_v``
    (K). Convergence: the correction within ``tol (1 + max |T|)``. Past the fold of a thermal runaway (``ch jac >= 1``)
    a stage may have only the burnt root; if Newton stops contracting it
    restarts once with such nodes at ``rhs_T + qc (1 - rhs_L)``. Uses
    workspace rows 0, 1 and 3 of ``wk``. Returns the
    number of Newton iterations, or -1 if Newton did not converge (or went
    non-finite) within ``maxit`` iterations.
    """
    n = T.shape[0]
    jac = wk[0]
    cfh = wk[1]
    res = wk[3]
    # first Newton step in direct form, (M - ch J) T1 = rhs_T + ch (R - J T)
    # (R, J: reaction term and its derivative, on the hot rows only)
    ih = _hottest(T, T_lin, n - 1)
    for i in range(n):
        res[i] = rhs_T[i]
    for i in range(ih + 1):
        jac[i] = 0.0
        if T[i] > T_lin:
            u = 1.0 / T[i]
            kk = z * math.exp(-T_a * u)
            den = 1.0 / (1.0 + ch * kk)
            g = qc * kk * (1.0 - rhs_L[i]) * den
            jac[i] = g * T_a * u * u * den
            res[i] += ch * (g - jac[i] * T[i])
    solve_partial(res, res, ch, L, U, cf, im, qf, jac, ih, cfh)
    d_max = 0.0
    t_hi = 0.0
    fresh = -1            # highest row hot now but left out of the linearization
    for i in range(n):
        d = res[i] - T[i]
        d_max = max(d_max, abs(d))
        T[i] = res[i]
        res[i] = d
        t_hi = max(t_hi, abs(T[i]))
        if T[i] > T_lin and (i > ih or jac[i] == 0.0):
            fresh = i
    big = d_max / (tol * (1.0 + t_hi))
    if not (big <= 1e30):
        return -1
    if ih < 0 and fresh < 0:                     # linear: the step was exact
        return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, 1)
    cut = TAIL * tol * (1.0 + t_hi)
    fresh = _fresh_top(T, rhs_L, jac, ih, fresh, ch, qc, z, T_a, T_lin, cut)
    top = max(_nonlinear_top(T, res, jac, ih, ch, T_a, cut), fresh)
    if big <= 1.0 or top < 0:
        return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, 1)
    big_prev = big
    full = False
    retried = False
    for it in range(1, maxit):
        if full:
            top = n - 1
        ih = _residual(T, rhs_T, rhs_L, ch, L, U, qc, z, T_a, T_lin, jac, res, top)
        if full:
            solve_partial(res, res, ch, L, U, cf, im, qf, jac, ih, cfh)
            end = n - 1
        else:
            # rows above `top` are linear, or nearly so, and were satisfied
            # by the last step
            _hot_sweep(res, res, ch, L, U, cf, jac, top, 0.0, cfh)
            end = top
            while end < n - 1 and abs(res[end]) > cut:
                end += 1
                res[end] = -cf[end] * res[end - 1]
        d_max = 0.0
        fresh = -1
        for i in range(end + 1):
            T[i] += res[i]
            d_max = max(d_max, abs(res[i]))
            t_hi = max(t_hi, abs(T[i]))
            if T[i] > T_lin and (i > top or jac[i] == 0.0):
                fresh = i
        big = d_max / (tol * (1.0 + t_hi))       # correction / tolerance
        if not (big <= 1e30):                      # NaN or divergence
            return -1
        cut = TAIL * tol * (1.0 + t_hi)
        fresh = _fresh_top(T, rhs_L, jac, top, fresh, ch, qc, z, T_a, T_lin, cut)
        top = max(_nonlinear_top(T, res, jac, min(ih, end), ch, T_a, cut), fresh)
        if big <= 1.0 or top < 0:
            return _finish(T, lam, rhs_L, ch, z, T_a, T_lin, it + 1)
        full = False
        if not retried and it >= 2 and big >= big_prev:
            # no contraction: past the fold of a thermal runaway the stage has
            # only the burnt root (T + q/c_v (1 - lam)); restart there
            retried = True
            for i in range(ih + 1):
                if ch * jac[i] >= 1.0:
                    T[i] = rhs_T[i] + qc * (1.0 - rhs_L[i])
                    full = True
        big_prev = big
    return -1


@njit(cache=True, fastmath=FAST)
def _fresh_top(T, rhs_L, jac, top, fresh, ch, qc, z, T_a, T_lin, cut):
    """Highest row in ``0..fresh`` that is above ``T_lin`` but was left out
    of the last linearization (above row ``top``, or cold there) and whose
    reaction term, now its whole residual, exceeds ``cut`` (K); -1 if none."""
    out = -1
    for i in range(fresh + 1):
        if T[i] > T_lin and (i > top or jac[i] == 0.0):
            if ch * qc * z * (1.0 - rhs_L[i]) * math.exp(-T_a / T[i]) > cut:
                out = i
    return out


@njit(cache=True, fastmath=FAST)
def _nonlinear_top(T, dx, jac, ih, ch, T_a, cut):
    """Highest row in ``0..ih`` whose residual after the Newton correction
    ``dx`` may exceed ``cut`` (K): the step solved the linearized rows
    exactly, so what is left is the reaction's Taylor remainder,
    ``~ ch jac (T_a/T^2) dx^2 / 2`` (taken twice, and trusted only while
    ``T_a |dx| / T^2 <= 0.1``). -1 if none: the stage has converged to
    within ~cut."""
    top = -1
    for i in range(ih + 1):
        if jac[i] > 0.0:
            a = T_a * abs(dx[i]) / (T[i] * T[i])
            if a > 0.1 or ch * jac[i] * a * abs(dx[i]) > cut:
                top = i
    return top


@njit(cache=True)
def full_rate(T, lam, srate, L, U, qc, z, T_a, outT, outL):
    """Full right-hand side f = A T + qc w + srate, and w (lam rate)."""
    apply_conduction(T, L, U, outT)
    n = T.shape[0]
    for i in range(n):
        w = reaction_rate(T[i], lam[i], z, T_a)
        outT[i] += qc * w + srate[i]
        outL[i] = w


@njit(cache=True, fastmath=FAST)
def trbdf2_step(T, lam, h, dep1, dep_tot, L, U, qc, z, T_a, T_out, lam_out, wk, maxit, tol):
    """One TR-BDF2 step of one sphere (no error estimate): factors
    ``I - C_STAGE h A`` into ``wk[12:15]``, then :func:`trbdf2_step_f`."""
    factor_conduction(C_STAGE * h, L, U, wk[12], wk[13], wk[14])
    return trbdf2_step_f(T, lam, h, dep1, dep_tot, L, U, wk[12], wk[13], wk[14], qc, z, T_a,
                         T_out, lam_out, wk, maxit, tol)


@njit(cache=True, fastmath=FAST)
def _trapezoid_rhs(T, ch, L, U, dep1, rT):
    """Explicit half of the trapezoidal stage, conduction only:
    ``rT = T + ch A T + dep1`` (the end nodes apart, so the loop
    vectorizes)."""
    n = T.shape[0]
    rT[0] = T[0] + ch * U[0] * (T[1] - T[0]) + dep1[0]
    for i in range(1, n - 1):
        rT[i] = T[i] + ch * (L[i] * (T[i - 1] - T[i]) + U[i] * (T[i + 1] - T[i])) + dep1[i]
    rT[n - 1] = T[n - 1] + ch * L[n - 1] * (T[n - 2] - T[n - 1]) + dep1[n - 1]


@njit(cache=True, fastmath=FAST)
def _linear_step(T, lam, ch, dep1, dep_tot, L, U, cf, im, qf, T_lin, T_out, lam_out, Ts, Ls, rT, scratch):
    """TR-BDF2 step of a sphere with no node above ``T_lin``: both stages
    are linear (conduction and deposit; :func:`linear_limit`), one solve
    each with the shared factors, ``lam`` unchanged. Returns False (the
    caller takes the Newton path) if a stage value rises above ``T_lin``."""
    n = T.shape[0]
    _trapezoid_rhs(T, ch, L, U, dep1, rT)
    t_lo, t_hi = solve_partial(rT, Ts, ch, L, U, cf, im, qf, scratch, -1, scratch)
    if not (t_hi <= T_lin and t_lo > 0.0):
        return False
    for i in range(n):
        rT[i] = W_STAR * Ts[i] - W_N * T[i] + (dep_tot[i] - W_STAR * dep1[i])
    t_lo, t_hi = solve_partial(rT, T_out, ch, L, U, cf, im, qf, scratch, -1, scratch)
    if not (t_hi <= T_lin and t_lo > 0.0):
        return False
    for i in range(n):
        Ls[i] = lam[i]
        lam_out[i] = lam[i]
    return True


@njit(cache=True, fastmath=FAST)
def trbdf2_step_f(T, lam, h, dep1, dep_tot, L, U, cf, im, qf, qc, z, T_a, T_out, lam_out, wk, maxit, tol):
    """One TR-BDF2 step of one sphere with the factors ``cf, im, qf`` of
    ``I - C_STAGE h A`` (:func:`factor_conduction`; many spheres stepping
    with the same ``h`` share them).

    ``dep1``: temperature increments (K) deposited over the first stage
    ``[t, t + GAMMA h]``; ``dep_tot``: over the whole step. Stage values are
    left in ``wk[6]`` (T*) and ``wk[7]`` (lam*). A sphere with no node
    above the reaction's linear limit takes :func:`_linear_step`. Returns
    the total Newton iterations (2 for a linear step), or -1 on failure.
    """
    n = T.shape[0]
    Ts = wk[6]
    Ls = wk[7]
    rT = wk[8]
    rL = wk[9]
    ch = C_STAGE * h
    T_lin = linear_limit(ch, qc, z, T_a)
    ih = _hottest(T, T_lin, n - 1)
    if ih < 0 and _linear_step(T, lam, ch, dep1, dep_tot, L, U, cf, im, qf, T_lin, T_out, lam_out,
                               Ts, Ls, rT, wk[0]):
        return 2
    # stage 1: trapezoid (explicit half; the reaction only where it counts)
    _trapezoid_rhs(T, ch, L, U, dep1, rT)
    for i in range(n):
        rL[i] = lam[i]
        Ts[i] = T[i] + dep1[i]
    for i in range(ih + 1):
        if T[i] > T_lin:
            w = z * (1.0 - lam[i]) * math.exp(-T_a / T[i])
            rT[i] += ch * qc * w
            rL[i] += ch * w
            _clip_lam(rT, rL, qc, i)
    it1 = stage_solve(Ts, Ls, rT, rL, ch, L, U, cf, im, qf, qc, z, T_a, T_lin, wk, maxit, tol)
    if it1 < 0:
        return -1
    # stage 2: BDF2 through t, t + GAMMA h, t + h
    for i in range(n):
        rT[i] = W_STAR * Ts[i] - W_N * T[i] + (dep_tot[i] - W_STAR * dep1[i])
        rL[i] = W_STAR * Ls[i] - W_N * lam[i]
        T_out[i] = Ts[i] + (Ts[i] - T[i]) * (1.0 - GAMMA) / GAMMA
        _clip_lam(rT, rL, qc, i)
    it2 = stage_solve(T_out, lam_out, rT, rL, ch, L, U, cf, im, qf, qc, z, T_a, T_lin, wk, maxit, tol)
    if it2 < 0:
        return -1
    return it1 + it2


@njit(cache=True)
def error_norm(T, lam, T1, lam1, h, sr0, srg, sr1, L, U, qc, z, T_a, rtol, atol, wk, est):
    """Scaled max-norm of the embedded TR-BDF2 error estimate.

    ``sr0, srg, sr1``: point deposition rates (K/s) at t, t + GAMMA h, t + h.
    The temperature estimate is filtered by ``(I - C_STAGE h A)^-1``
    (Shampine) so that stiff conduction does not inflate it; ``lam`` errors
    are weighted by ``qc = q/c_v``. ``est`` receives f(t+h) of T (K/s) for
    Hermite interpolation. Non-finite values give ``inf``.
    """
    n = T.shape[0]
    f0T = wk[0]
    f0L = wk[1]
    fgT = wk[2]
    fgL = wk[3]
    Ts = wk[6]
    Ls = wk[7]
    f1L = wk[9]
    full_rate(T, lam, sr0, L, U, qc, z, T_a, f0T, f0L)
    full_rate(Ts, Ls, srg, L, U, qc, z, T_a, fgT, fgL)
    full_rate(T1, lam1, sr1, L, U, qc, z, T_a, est, f1L)
    lo = wk[4]
    di = wk[5]
    up = wk[8]
    rhs = wk[10]
    e = wk[11]
    ch = C_STAGE * h
    errL = 0.0
    for i in range(n):
        rhs[i] = h * (E1 * f0T[i] + E2 * fgT[i] + E3 * est[i])
        lo[i] = -ch * L[i]
        up[i] = -ch * U[i]
        di[i] = 1.0 + ch * (L[i] + U[i])
        el = h * (E1 * f0L[i] + E2 * fgL[i] + E3 * f1L[i]) * qc
        d = abs(el) / (atol + rtol * qc * max(lam[i], lam1[i]))
        if not (d <= errL):
            errL = d
    thomas(lo, di, up, rhs, e, f0L)
    err = errL
    for i in range(n):
        d = abs(e[i]) / (atol + rtol * max(abs(T[i]), abs(T1[i])))
        if not (d <= err):
            err = d
    if not (err < 1e300):
        return math.inf
    return err


# ----------------------------------------------------------------------
# batched fixed step (transient solver)
@njit(cache=True)
def _quad_interp(theta, v0, vg, v1):
    """Quadratic through (0, v0), (GAMMA, vg), (1, v1), evaluated at theta."""
    e1 = vg - v0
    e2 = v1 - v0
    B = (e1 - GAMMA * e2) / (GAMMA * GAMMA - GAMMA)
    return v0 + (e2 - B) * theta + B * theta * theta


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


@njit(cache=True, fastmath=FAST)
def within_bounds(lo_old, hi_old, T_new, d_lo, d_hi, z):
    """Maximum principle of one step: heating and reaction never cool, so no
    node may fall below the old minimum ``lo_old`` (less the most negative
    deposit ``d_lo``); without reaction none may rise above the old maximum
    ``hi_old`` plus the largest deposit ``d_hi``. TR-BDF2 can break this
    for stiff modes with h |lambda| > ~2.3 (its stability function turns
    negative there); such a step is redone in sub-steps."""
    t_lo, t_hi = value_range(T_new)
    lo = lo_old + min(d_lo, 0.0)     # interpolated sub-step deposits may be < 0
    if not (t_lo >= lo - 1e-9 * abs(lo)):     # also refuses NaN
        return False
    if z == 0.0:
        hi = hi_old + max(d_hi, 0.0)
        if t_hi > hi + 1e-9 * abs(hi):
            return False
    return True


@njit(cache=True)
def step_one_sphere(T, lam, h, dE1, dE, sig0, sig1, sig2, a, b, L, U, c_v, qc, z, T_a,
                    maxit, tol, max_halvings, wk, bufs):
    """One TR-BDF2 step of one sphere; where Newton fails (a thermal runaway
    inside the step) or the step breaks the maximum principle (see
    :func:`within_bounds`) it is redone as 2, 4, ... sub-steps, with the
    cumulative dissipation and ``sigma`` interpolated quadratically through
    the three given points. ``bufs``: (7, N) scratch. Updates ``T``, ``lam``
    in place on success; returns the Newton iterations, or -1 (unchanged)."""
    N = T.shape[0]
    dep1 = bufs[0]
    dep2 = bufs[1]
    dept = bufs[2]
    Tn = bufs[3]
    Ln = bufs[4]
    Tc = bufs[5]
    Lc = bufs[6]
    for level in range(max_halvings + 1):
        m = 1 << level
        for i in range(N):
            Tc[i] = T[i]
            Lc[i] = lam[i]
        total = 0
        ok = True
        for j in range(m):
            th0 = j / m
            thg = (j + GAMMA) / m
            th1 = (j + 1.0) / m
            E0 = _quad_interp(th0, 0.0, dE1, dE) if m > 1 else 0.0
            Eg = _quad_interp(thg, 0.0, dE1, dE) if m > 1 else dE1
            Ef = _quad_interp(th1, 0.0, dE1, dE) if m > 1 else dE
            s0 = _quad_interp(th0, sig0, sig1, sig2) if m > 1 else sig0
            sg = _quad_interp(thg, sig0, sig1, sig2) if m > 1 else sig1
            sf = _quad_interp(th1, sig0, sig1, sig2) if m > 1 else sig2
            d_lo, d_hi = step_deposits(Eg - E0, Ef - E0, s0, sg, sf, a, b, c_v, dep1, dep2, dept)
            it = trbdf2_step(Tc, Lc, h / m, dep1, dept, L, U, qc, z, T_a, Tn, Ln, wk, maxit, tol)
            if it < 0 or not within_bounds(Tc.min(), Tc.max(), Tn, d_lo, d_hi, z):
                ok = False
                break
            total += it
            for i in range(N):
                Tc[i] = Tn[i]
                Lc[i] = Ln[i]
        if ok:
            for i in range(N):
                T[i] = Tc[i]
                lam[i] = Lc[i]
            return total
    return -1


@njit(cache=True, parallel=True)
def advance_spheres(T, lam, h, dE1, dE, sig0, sig1, sig2, a, b, L, U, c_v, qc, z, T_a,
                    active, maxit, tol, status):
    """Advance many spheres one TR-BDF2 step of size ``h`` (s), in parallel.

    ``T``, ``lam``: (n_cells, N), updated in place. ``dE1``/``dE``: Eq. 5
    dissipation (J/kg) over the first stage and the whole step;
    ``sig0, sig1, sig2``: ``(r_c/r_o)^3`` at t, t + GAMMA h and t + h.
    Cells with ``active[c] == 0`` are skipped. A cell whose Newton fails is
    sub-stepped (up to 2^12 sub-steps, see :func:`step_one_sphere`).
    ``status[c]`` receives the Newton iteration count, or -1 where the step
    failed even so (the cell is then left unchanged).
    """
    n_cells, N = T.shape
    for c in prange(n_cells):
        if active[c] == 0:
            status[c] = 0
            continue
        wk = np.empty((N_WORK, N))
        bufs = np.empty((7, N))
        status[c] = step_one_sphere(T[c], lam[c], h, dE1[c], dE[c], sig0[c], sig1[c], sig2[c],
                                    a, b, L, U, c_v, qc, z, T_a, maxit, tol, 12, wk, bufs)


def sphere_energy(T, lam, w, c_v, q):
    """Volume-averaged thermal energy c_v T - q lam (J/kg) of sphere(s)."""
    return c_v * (np.asarray(T) @ w) - q * (np.asarray(lam) @ w)
