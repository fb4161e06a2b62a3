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

# rows of the per-sphere workspace (shape (N_WORK, N))
N_WORK = 12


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
def _overlap_integral(lo, hi, a, b):
    """Integral over sigma in [lo, hi] of clip(sigma - a, 0, b - a) / sigma."""
    acc = 0.0
    # part inside [a, b]: (sigma - a)/sigma
    l1 = max(lo, a)
    h1 = min(hi, b)
    if h1 > l1:
        if a > 0.0:
            acc += (h1 - l1) - a * math.log1p((h1 - l1) / l1)
        else:
            acc += h1 - l1
    # part above b: (b - a)/sigma
    l2 = max(lo, b)
    if hi > l2:
        acc += (b - a) * math.log1p((hi - l2) / l2)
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


@njit(cache=True)
def deposit(dE, sigma1, sigma2, a, b, c_v, out):
    """Temperature increments (K) for depositing ``dE`` (J/kg) while
    ``sigma = (r_c/r_o)^3`` grows from ``sigma1`` to ``sigma2`` (Eqs. 12, 21).

    Integrated exactly over the growth (r_c^3 is linear in the cumulative
    dissipation); beyond r_c = r_o the deposit is uniform. The volume-weighted
    sum of ``out`` equals ``dE / c_v`` to round-off. Cells wholly inside the
    old ``r_c`` share one ``log1p``; cells outside the new one get zero.
    """
    n = a.shape[0]
    if dE == 0.0:
        for i in range(n):
            out[i] = 0.0
        return
    s1 = min(sigma1, 1.0)
    s2 = min(sigma2, 1.0)
    if s2 - s1 <= 1e-13 * s1:
        point_weights(s1, a, b, out)
        tot = 0.0
        for i in range(n):
            tot += (b[i] - a[i]) * out[i]
        for i in range(n):
            out[i] *= dE / (c_v * tot)
        return
    # fraction of dE spent while r_c < r_o (sigma linear in E)
    f_in = 1.0 if sigma2 <= 1.0 else (s2 - s1) / (sigma2 - sigma1)
    lg = math.log1p((s2 - s1) / s1)
    tot = 0.0
    for i in range(n):
        if b[i] <= s1:
            out[i] = (b[i] - a[i]) * lg
        elif a[i] >= s2:
            out[i] = 0.0
        else:
            out[i] = _overlap_integral(s1, s2, a[i], b[i])
        tot += out[i]
    for i in range(n):
        out[i] = dE / c_v * (f_in * out[i] / (tot * (b[i] - a[i])) + (1.0 - f_in))


@njit(cache=True)
def step_deposits(dE1, dE, sig0, sig1, sig2, a, b, c_v, dep1, dep2, dept):
    """Deposits (K) of one TR-BDF2 step: ``dep1`` over the first stage
    (``dE1`` J/kg while sigma goes sig0 -> sig1), ``dept`` over the whole
    step (``dE``, sig0 -> sig1 -> sig2); ``dep2`` is scratch."""
    deposit(dE1, sig0, sig1, a, b, c_v, dep1)
    deposit(dE - dE1, sig1, sig2, a, b, c_v, dep2)
    for i in range(a.shape[0]):
        dept[i] = dep1[i] + dep2[i]


# ----------------------------------------------------------------------
# implicit stage
@njit(cache=True)
def stage_solve(T, lam, rhs_T, rhs_L, ch, L, U, qc, z, T_a, wk, maxit, tol):
    """Solve one implicit stage ``X - ch F(X) = rhs`` in place.

    On entry ``T`` holds the Newton guess; on exit ``T``, ``lam`` hold the
    solution. ``lam`` is eliminated exactly per cell:
    ``lam = (rhs_L + ch k) / (1 + ch k)``, ``k = z exp(-T_a/T)``, which stays
    in [0, 1] for ``rhs_L`` in [0, 1].
    ``qc = q / c_v`` (K). Uses workspace rows 0-4 of ``wk``. Returns the
    number of Newton iterations, or -1 if Newton did not converge (or went
    non-finite) within ``maxit`` iterations.
    """
    n = T.shape[0]
    lo = wk[0]
    di = wk[1]
    up = wk[2]
    res = wk[3]
    dx = wk[4]
    scratch = wk[5]
    for i in range(n):
        lo[i] = -ch * L[i]
        up[i] = -ch * U[i]
        # BDF2 extrapolation can ask for lam > 1: take the excess back out of
        # T too, so that c_v T - q lam (the energy) is unchanged and lam <= 1
        if rhs_L[i] > 1.0:
            rhs_T[i] -= qc * (rhs_L[i] - 1.0)
            rhs_L[i] = 1.0
    for it in range(maxit):
        # residual G = T - ch (A T + qc k (1 - rhs_L)/(1 + ch k)) - rhs_T
        for i in range(n):
            acc = 0.0
            if i > 0:
                acc += L[i] * (T[i - 1] - T[i])
            if i < n - 1:
                acc += U[i] * (T[i + 1] - T[i])
            jac = 0.0
            if z != 0.0:
                kk = z * math.exp(-T_a / T[i])
                den = 1.0 / (1.0 + ch * kk)
                acc += qc * kk * (1.0 - rhs_L[i]) * den
                # d/dT of qc k (1-rhs_L)/(1+ch k), k' = k T_a/T^2
                jac = qc * (1.0 - rhs_L[i]) * kk * T_a / (T[i] * T[i]) * den * den
            res[i] = -(T[i] - ch * acc - rhs_T[i])
            di[i] = 1.0 + ch * (L[i] + U[i]) - ch * jac
        thomas(lo, di, up, res, dx, scratch)
        big = 0.0
        for i in range(n):
            T[i] += dx[i]
            d = abs(dx[i]) / (tol * (1.0 + abs(T[i])))
            if not (d <= big):          # NaN-propagating max
                big = d
        if not (big <= 1e30):
            return -1
        if z == 0.0 or big <= 1.0:
            for i in range(n):
                if not (T[i] > 0.0):
                    return -1
                kk = z * math.exp(-T_a / T[i]) if z != 0.0 else 0.0
                lam[i] = (rhs_L[i] + ch * kk) / (1.0 + ch * kk)
            return it + 1
    return -1


@njit(cache=True)
def full_rate(T, lam, srate, L, U, qc, z, T_a, outT, outL):
    """Full right-hand side f = A T + qc w + srate, and w (lam rate)."""
    apply_conduction(T, L, U, outT)
    n = T.shape[0]
    for i in range(n):
        w = reaction_rate(T[i], lam[i], z, T_a)
        outT[i] += qc * w + srate[i]
        outL[i] = w


@njit(cache=True)
def trbdf2_step(T, lam, h, dep1, dep_tot, L, U, qc, z, T_a, T_out, lam_out, wk, maxit, tol):
    """One TR-BDF2 step of one sphere (no error estimate).

    ``dep1``: temperature increments (K) deposited over the first stage
    ``[t, t + GAMMA h]``; ``dep_tot``: over the whole step. Stage values are
    left in ``wk[6]`` (T*) and ``wk[7]`` (lam*). Returns the total Newton
    iterations, or -1 on failure.
    """
    n = T.shape[0]
    Ts = wk[6]
    Ls = wk[7]
    rT = wk[8]
    rL = wk[9]
    fT = wk[10]
    fL = wk[11]
    ch = C_STAGE * h
    # stage 1: trapezoid
    apply_conduction(T, L, U, fT)
    for i in range(n):
        w = reaction_rate(T[i], lam[i], z, T_a)
        rT[i] = T[i] + ch * (fT[i] + qc * w) + dep1[i]
        rL[i] = lam[i] + ch * w
        Ts[i] = T[i] + dep1[i]
    it1 = stage_solve(Ts, Ls, rT, rL, ch, L, U, qc, z, T_a, wk, maxit, tol)
    if it1 < 0:
        return -1
    # stage 2: BDF2 through t, t + GAMMA h, t + h
    for i in range(n):
        rT[i] = W_STAR * Ts[i] - W_N * T[i] + (dep_tot[i] - W_STAR * dep1[i])
        rL[i] = W_STAR * Ls[i] - W_N * lam[i]
        T_out[i] = Ts[i] + (Ts[i] - T[i]) * (1.0 - GAMMA) / GAMMA
    it2 = stage_solve(T_out, lam_out, rT, rL, ch, L, U, qc, z, T_a, wk, maxit, tol)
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


@njit(cache=True)
def within_bounds(T_old, T_new, dept, z):
    """Maximum principle of one step: heating and reaction never cool, so no
    node may fall below the old minimum (less the most negative deposit);
    without reaction none may rise above the old maximum plus the largest
    deposit. TR-BDF2 can break this
    for stiff modes with h |lambda| > ~2.3 (its stability function turns
    negative there); such a step is redone in sub-steps."""
    d_lo = dept.min()
    d_hi = dept.max()
    lo = T_old.min() + min(d_lo, 0.0)     # interpolated sub-step deposits may be < 0
    if T_new.min() < lo - 1e-9 * abs(lo):
        return False
    if z == 0.0:
        hi = T_old.max() + max(d_hi, 0.0)
        if T_new.max() > hi + 1e-9 * abs(hi):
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
            step_deposits(Eg - E0, Ef - E0, s0, sg, sf, a, b, c_v, dep1, dep2, dept)
            it = trbdf2_step(Tc, Lc, h / m, dep1, dept, L, U, qc, z, T_a, Tn, Ln, wk, maxit, tol)
            if it < 0 or not within_bounds(Tc, Tn, dept, z):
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
