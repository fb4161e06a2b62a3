"""Multirate hot-spot spheres (``[spheres] rate = "multi"``; docs/numerics.md,
"Multirate spheres").

With ``rate = "single"`` (:class:`~meso_ddt.transient.spheres.Spheres`)
every active sphere takes one TR-BDF2 step per accepted bulk step. Most
spheres sit behind the compaction zone, where the deposit has stopped and
only slow conduction (and slow reaction) goes on; here
(:class:`MultirateSpheres`) each active sphere steps at its own pace, over
one *or several* consecutive bulk steps, while what it does in a step (the
driver :func:`~meso_ddt.sphere.driver.sphere_step`, the energy accounts
of :func:`~meso_ddt.transient.spheres._bookkeeping`) is unchanged.

*When a sphere steps.* A sphere lags the bulk: it only ever steps over
bulk steps it has received, ending on the last one. It steps when

* its desired step ``H_c`` would be overshot by waiting one more bulk step
  (``t - t_c + h/2 > H_c``; ``t_c`` the sphere's own time, ``h`` the last
  bulk step), or
* the Eq. 5 dissipation received since its last step would heat the
  localization centre by more than ``rate_dT`` (K),
  ``de / (c_v min(sigma, 1)) > rate_dT`` (a busy sphere, in the zone,
  steps every bulk step), or
* the newest bulk step alone heats it by more than ``rate_dT``, or its
  deposit rate exceeds ``RATE_JUMP`` times the mean rate of the bulk steps
  it lagged (a wave arriving): it then first steps up to the bulk step
  before, then over the newest alone, or
* it has lagged ``rate_max_lag`` bulk steps (the stored history), or
* a sync is asked for (:meth:`MultirateSpheres.sync`: the end of a run).

``H_c`` follows the sphere's embedded TR-BDF2 error estimate
(Hosea & Shampine, :mod:`meso_ddt.sphere.errest`) of each step it takes,
``H_c <- H (0.9 err^{-1/3})`` clipped to ``[0.2 H, 2 H]``, with ``err``
the max-norm of the conduction-filtered estimate scaled by
``rate_atol + rate_rtol |T|`` (K; and of ``q/c_v`` times the ``lam``
estimate): TR-BDF2 is third order locally, and a step is not redone (the
next one is shortened). A step that had to be split (Newton or the maximum
principle failed) halves ``H_c``. A sphere that wakes (leaves
``SPHERE_SKIP``) starts with ``H_c = 0``: one bulk step at a time.

*What it receives.* The records of the bulk steps it skipped are kept (a
ring of the last ``rate_max_lag`` :class:`~meso_ddt.transient.bulk.StageRecord`
values); a step over bulk steps ``j0..j1`` receives their summed Eq. 5
dissipation (exact), ``sigma`` at its ends (exact), and the cumulative
dissipation and ``sigma`` at its intermediate stage ``t_c + gamma H`` from
the quadratic of the bulk step holding that time (the bulk's own
interpolant, as the driver's sub-steps use); the uniform deposit is the
bulk thermal energy now minus the sphere's energy minus that dissipation,
so the energy identity ``c_v (T_avg - T0) - q lam_avg = e_th`` holds to
round-off at every sphere step of every cell (a lagging sphere holds it at
its own time ``t_c``; :meth:`MultirateSpheres.sync` brings all to now).
Skipped and ignited (frozen) spheres take their deposit every bulk step as
before. With every sphere stepping every bulk step (``rate_max_lag = 1``)
this is the single-rate scheme bit for bit.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .._numba import njit, prange
from ..sphere.deposit import point_weights, quad_interp
from ..sphere.layout import (G_A, G_B, G_L, G_U, G_W, N_BUF, N_RES, N_STP, N_WORK, RES_IGNITED, RES_SPLIT, SP_CV,
                             SP_QC, SP_TA, SP_Z, STP_DE, STP_DE1, STP_H, STP_SIG0, STP_SIG1, STP_SIG2, STP_T0,
                             WK_LS, WK_TS)
from ..sphere.linalg import FAST, factor_conduction, solve_partial
from ..sphere.stage import E1, E2, E3, GAMMA, linear_limit
from .spheres import (BLOCK, CELL_ETH, CELL_FAIL, CELL_LAVG, CELL_STATE, CELL_TMAX, D_STAGE, N_SG, SG_DE, SG_DE1,
                      SG_SIG0, SG_SIG1, SG_SIG2,
                      SPHERE_ACTIVE, Spheres, _active_cell, _bookkeeping)

# columns of the per-cell multirate table
(MR_TS,      # the sphere's own time t_c (s): the end of its last step
 MR_H,       # its desired step H_c (s)
 MR_START,   # the first bulk record it has not stepped over (record number)
 MR_DE,      # Eq. 5 dissipation received since its last step (J/kg)
 MR_ERR,     # scaled error estimate of its last step
 ) = range(5)
N_MR = 5
# rows of the per-thread scratch of the error estimate
W_T0, W_L0, W_E, W_X, W_FT, W_FL, W_PW = range(7)
N_W = 7
# a sphere behind steps at the newest bulk step once its deposit rate exceeds
# RATE_JUMP times the mean rate of the steps it lagged (and heats the centre
# by more than JUMP_FLOOR rate_dT)
RATE_JUMP, JUMP_FLOOR = 1.25, 1e-3
# the controller: safety factor, step ratio bounds (TR-BDF2 is third order locally)
SAFETY, GROW_MAX, SHRINK_MIN = 0.9, 2.0, 0.2
# multirate settings vector
(MRS_RTOL,   # relative tolerance of the error estimate
 MRS_ATOL,   # absolute tolerance (K)
 MRS_DT,     # received centre heating that forces a step (K)
 MRS_REACT,  # a sphere step is at most this fraction of the adiabatic induction time
 ) = range(4)
N_MRS = 4


@njit(cache=True, fastmath=FAST)
def _rate(T, lam, grid, qc, z, T_a, T_lin, outT, outL):
    """Right-hand side without the deposit, ``A T + qc w`` (K/s) and ``w``
    (1/s) (Eqs. 13-14), the reaction only above ``T_lin`` (where it counts in
    a stage, :func:`~meso_ddt.sphere.stage.linear_limit`). The deposit rate
    is left out: taken constant over the step, the estimate's weights
    (``E1 + E2 + E3 = 0``) cancel it."""
    L = grid[G_L]
    U = grid[G_U]
    n = T.shape[0]
    outT[0] = U[0] * (T[1] - T[0])
    for i in range(1, n - 1):
        outT[i] = L[i] * (T[i - 1] - T[i]) + U[i] * (T[i + 1] - T[i])
    outT[n - 1] = L[n - 1] * (T[n - 2] - T[n - 1])
    for i in range(n):
        w = 0.0
        if T[i] > T_lin:
            w = z * (1.0 - lam[i]) * math.exp(-T_a / T[i])
            outT[i] += qc * w
        outL[i] = w


@njit(cache=True, fastmath=FAST)
def step_error(T1, L1, H, grid, F, sp, mrs, ws, wa):
    """Scaled embedded error estimate of the TR-BDF2 sphere step of length
    ``H`` (s) just taken from ``(wa[W_T0], wa[W_L0])`` through the stage
    ``(wk[WK_TS], wk[WK_LS])`` to ``(T1, L1)``: ``e = H (E1 f_0 + E2 f_g +
    E3 f_1)`` (Hosea & Shampine; :mod:`meso_ddt.sphere.errest`), the
    temperature part filtered by ``(I - C_STAGE H A)^-1`` (its factors
    ``F``) so that stiff conduction does not inflate it and scaled by
    ``atol + rtol |T|`` (K; ``mrs``), the ``lam`` part times ``q/c_v`` by
    ``atol + rtol qc lam``. The deposit enters as its rate at the three
    points (Eq. 21 point weights, the slope of the quadratic of the step's
    dissipation in ``stp``). Returns the max-norm (``inf`` if not finite).
    ``ws = (wk, stp)``: the step's workspace and data (:mod:`meso_ddt.sphere.layout`);
    ``wa`` rows ``W_E``, ``W_X``, ``W_FT``, ``W_FL``, ``W_PW``: scratch."""
    wk, stp = ws
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    rtol, atol = mrs[MRS_RTOL], mrs[MRS_ATOL]
    ch = D_STAGE * H
    T_lin = linear_limit(ch, qc, z, T_a)
    T0, L0 = wa[W_T0], wa[W_L0]
    eT, eL, fT, fL, pw = wa[W_E], wa[W_X], wa[W_FT], wa[W_FL], wa[W_PW]
    n = T0.shape[0]
    # the deposit rate (K/s) at theta = 0, GAMMA, 1: the Eq. 12/21 point
    # weights times the slope of the quadratic the step deposited along
    dE1, dE = stp[STP_DE1], stp[STP_DE]
    Bq = (dE1 - GAMMA * dE) / (GAMMA * GAMMA - GAMMA)
    Aq = dE - Bq
    r0 = Aq / (H * sp[SP_CV])
    rg = (Aq + 2.0 * Bq * GAMMA) / (H * sp[SP_CV])
    r1 = (Aq + 2.0 * Bq) / (H * sp[SP_CV])
    _rate(T0, L0, grid, qc, z, T_a, T_lin, eT, eL)
    point_weights(stp[STP_SIG0], grid[G_A], grid[G_B], pw)
    for i in range(n):
        eT[i] += r0 * pw[i]
    _rate(wk[WK_TS], wk[WK_LS], grid, qc, z, T_a, T_lin, fT, fL)
    point_weights(stp[STP_SIG1], grid[G_A], grid[G_B], pw)
    for i in range(n):
        eT[i] = E1 * eT[i] + E2 * (fT[i] + rg * pw[i])
        eL[i] = E1 * eL[i] + E2 * fL[i]
    _rate(T1, L1, grid, qc, z, T_a, T_lin, fT, fL)
    point_weights(stp[STP_SIG2], grid[G_A], grid[G_B], pw)
    err = 0.0
    for i in range(n):
        eT[i] = H * (eT[i] + E3 * (fT[i] + r1 * pw[i]))
        d = abs(H * qc * (eL[i] + E3 * fL[i])) / (atol + rtol * qc * max(L0[i], L1[i]))
        if not (d <= err):
            err = d
    solve_partial(eT, eT, ch, grid, F, fT, np.int64(-1), fT)
    for i in range(n):
        d = abs(eT[i]) / (atol + rtol * max(abs(T0[i]), abs(T1[i])))
        if not (d <= err):
            err = d
    return err if err < 1e300 else math.inf


@njit(cache=True, fastmath=FAST)
def _gather(c, s0, k, ring, rt, stage):
    """The combined stage values of cell ``c`` over the bulk records
    ``s0..k`` (record numbers; slot ``j % K`` of ``ring``, times ``rt``)
    into ``stage[:, c]`` (rows ``SG_*``): the summed dissipation, sigma at
    the ends, and both at ``t0 + GAMMA H`` from the quadratic of the record
    holding that time. Returns ``(t0, H)`` (s)."""
    K = ring.shape[0]
    t0 = rt[s0 % K, 0]
    H = rt[k % K, 1] - t0
    if s0 == k:                 # one bulk step: its record as it is
        j = k % K
        stage[SG_DE, c] = ring[j, SG_DE, c]
        stage[SG_DE1, c] = ring[j, SG_DE1, c]
        stage[SG_SIG0, c] = ring[j, SG_SIG0, c]
        stage[SG_SIG1, c] = ring[j, SG_SIG1, c]
        stage[SG_SIG2, c] = ring[j, SG_SIG2, c]
        return t0, H
    tg = t0 + GAMMA * H
    acc = 0.0
    de1 = -1.0
    sig1 = 0.0
    for r in range(s0, k + 1):
        j = r % K
        if de1 < 0.0 and tg <= rt[j, 1]:
            th = (tg - rt[j, 0]) / (rt[j, 1] - rt[j, 0])
            de1 = acc + quad_interp(th, 0.0, ring[j, SG_DE1, c], ring[j, SG_DE, c])
            sig1 = quad_interp(th, ring[j, SG_SIG0, c], ring[j, SG_SIG1, c], ring[j, SG_SIG2, c])
        acc += ring[j, SG_DE, c]
    stage[SG_DE, c] = acc
    stage[SG_DE1, c] = min(max(de1, 0.0), acc)
    stage[SG_SIG0, c] = ring[s0 % K, SG_SIG0, c]
    stage[SG_SIG1, c] = sig1
    stage[SG_SIG2, c] = ring[k % K, SG_SIG2, c]
    return t0, H


@njit(cache=True)
def induction_time(T, lam, qc, z, T_a):
    """Adiabatic induction time (s) of a sphere at ``T`` (K), ``lam``: the
    time the reaction takes to heat it by ``T^2/T_a`` (its e-folding of the
    Arrhenius rate, Frank-Kamenetskii), ``T^2 / (T_a qc z (1 - lam)
    exp(-T_a/T))``; ``inf`` when inert. Conduction only lengthens it."""
    r = qc * z * (1.0 - lam) * math.exp(-T_a / T) * T_a
    return T * T / r if r > 0.0 else math.inf


@njit(cache=True, fastmath=FAST)
def due_cells(cells, mr, ring, rt, k, force, max_lag, sp, mrs, due):
    """Which cells take a sphere step at the end of bulk record ``k``
    (``due[c] = 1``; 2 where record ``k`` alone brings more than ``rate_dT``:
    see :func:`multirate_chunk`; the module docstring); every cell not active
    (skipped, ignited) takes record ``k`` alone. With ``force`` only the
    active spheres behind take one (a sync). Adds record ``k``'s
    dissipation to the active cells' ``MR_DE`` unless ``force``."""
    K = ring.shape[0]
    j = k % K
    t, h = rt[j, 1], rt[j, 1] - rt[j, 0]
    c_v, dT, eps = sp[SP_CV], mrs[MRS_DT], mrs[MRS_REACT]
    qc, z, T_a = sp[SP_QC], sp[SP_Z], sp[SP_TA]
    n = cells.shape[0]
    for c in range(n):
        d = mr[c]
        if cells[c, CELL_STATE] != SPHERE_ACTIVE:
            due[c] = 0 if force else 1
            if not force:
                d[MR_START] = k
            continue
        if force:
            due[c] = 1 if d[MR_TS] < t else 0
            continue
        de_k = ring[j, SG_DE, c]
        limit = dT * c_v * min(ring[j, SG_SIG2, c], 1.0)
        # the deposit rate grew by more than RATE_JUMP over the lagged steps'
        # mean (a wave arriving): their quadratic would misplace it
        H_old = rt[j, 0] - d[MR_TS]
        jump = H_old > 0.0 and de_k * H_old > RATE_JUMP * d[MR_DE] * h and de_k > JUMP_FLOOR * limit
        d[MR_DE] += de_k
        lag = k - int(d[MR_START]) + 1
        H_c = min(d[MR_H], eps * induction_time(cells[c, CELL_TMAX], cells[c, CELL_LAVG], qc, z, T_a))
        if de_k > limit or jump:
            due[c] = 2          # busy now: catch up to the last record, then take this one alone
        elif lag >= max_lag or d[MR_DE] > limit or t - d[MR_TS] + 0.5 * h > H_c:
            due[c] = 1
        else:
            due[c] = 0


@njit(cache=True, fastmath=FAST)
def _step_cell(c, s0, k1, T, lam, tables, hist, ctx, ws, wa):
    """One sphere step of cell ``c`` over the bulk records ``s0..k1``
    (:func:`_gather`) with the bookkeeping of :mod:`.spheres` against the
    bulk thermal energy at the end of record ``k1``; for an active sphere
    then the error estimate and its next ``H_c`` (``MR_H``).
    ``tables = (cells, stage, mr, d_num, active)``, ``hist = (ring, rt,
    ring_e)``, ``ctx = (grid, F, sp, mrs, w_sum)`` (``F``: the factors of
    ``I - C_STAGE H A`` for this step), ``ws = (wk, bufs, stp, res)``."""
    cells, stage, mr, d_num, active = tables
    ring, rt, ring_e = hist
    grid, F, sp, mrs, w_sum = ctx
    wk, bufs, stp, res = ws
    K = ring.shape[0]
    N = T.shape[1]
    t0, H = _gather(c, s0, k1, ring, rt, stage)
    stp[STP_H] = H
    stp[STP_T0] = t0
    cells[c, CELL_ETH] = ring_e[k1 % K, c]
    d = mr[c]
    d[MR_TS] = t0 + H
    d[MR_START] = k1 + 1
    if _bookkeeping(c, c + 1, T, cells, stage, stp, grid, sp, w_sum, d_num, active) == 0:
        return                  # skipped or frozen: took its deposit uniformly
    Tc, Lc = T[c], lam[c]
    for i in range(N):
        wa[W_T0, i] = Tc[i] + d_num[c] / sp[SP_CV]
        wa[W_L0, i] = Lc[i]
    _active_cell(c, T, lam, cells, stage, d_num, (grid, F, sp), ws, w_sum)
    if cells[c, CELL_FAIL] != 0.0 or res[RES_IGNITED] != 0.0:
        return
    if res[RES_SPLIT] != 0.0:
        d[MR_ERR] = math.inf
        d[MR_H] = 0.5 * H
        return
    err = step_error(Tc, Lc, H, grid, F, sp, mrs, (wk, stp), wa)
    d[MR_ERR] = err
    fac = GROW_MAX if err <= 0.0 else min(GROW_MAX, max(SHRINK_MIN, SAFETY * err ** (-1.0 / 3.0)))
    d[MR_H] = fac * H


@njit(cache=True, parallel=True)
def multirate_chunk(T, lam, cells, stage, mr, hist, k, grid, sp, mrs, due, n_threads):
    """The due spheres (``due``, :func:`due_cells`) over their bulk records
    up to ``k``, each with :func:`_step_cell`: over its records in one step
    (``due = 1``), or (``due = 2``: the newest record alone makes it busy)
    first up to record ``k - 1``, then over record ``k`` alone, as a single
    rate sphere would. Factors of ``I - C_STAGE H A`` are made once per
    distinct start. ``hist = (ring, rt, ring_e)``: the stored bulk records,
    their times and bulk thermal energies."""
    ring, rt, ring_e = hist
    n, N = T.shape
    K = ring.shape[0]
    w = grid[G_W]
    w_sum = 0.0
    for i in range(N):          # summed as sphere_chunk sums it (bit for bit)
        w_sum += w[i]
    used = np.zeros(K, dtype=np.int64)
    for c in range(n):
        if due[c]:
            used[int(mr[c, MR_START]) % K] = 1
            if due[c] == 2:
                used[k % K] = 1
    Fs = np.empty((K, 3, N))
    t_end = rt[k % K, 1]
    for j in prange(K):
        if used[j]:
            factor_conduction(D_STAGE * (t_end - rt[j, 0]), grid, Fs[j])
    d_num = np.zeros(n)
    for th in prange(n_threads):
        ws = (np.empty((N_WORK, N)), np.empty((N_BUF, N)), np.empty(N_STP), np.empty(N_RES))
        wa = np.empty((N_W, N))
        F1 = np.empty((3, N))
        tables = (cells, stage, mr, d_num, np.empty(1, dtype=np.int64))
        for blk in range(th, (n + BLOCK - 1) // BLOCK, n_threads):
            for c in range(blk * BLOCK, min(n, blk * BLOCK + BLOCK)):
                if not due[c]:
                    continue
                s0 = int(mr[c, MR_START])
                if due[c] == 2 and s0 < k:
                    factor_conduction(D_STAGE * (rt[(k - 1) % K, 1] - rt[s0 % K, 0]), grid, F1)
                    _step_cell(c, s0, k - 1, T, lam, tables, hist, (grid, F1, sp, mrs, w_sum), ws, wa)
                    if cells[c, CELL_FAIL] != 0.0:
                        continue
                    s0 = k
                _step_cell(c, s0, k, T, lam, tables, hist, (grid, Fs[s0 % K], sp, mrs, w_sum), ws, wa)
                mr[c, MR_DE] = 0.0


class MultirateSpheres(Spheres):
    """:class:`~meso_ddt.transient.spheres.Spheres` whose active spheres step
    at their own pace (module docstring): ``rtol``, ``atol`` (K) the error
    estimate's tolerances, ``dT`` (K) the received centre heating that
    forces a step, ``react`` the largest sphere step as a fraction of the
    adiabatic induction time (:func:`induction_time`), ``max_lag`` the
    most bulk steps one sphere step spans."""

    def __init__(self, n_cells, grid, sp, substeps=1, rtol=1e-4, atol=0.05, dT=2.0, react=0.05, max_lag=64):
        super().__init__(n_cells, grid, sp, substeps)
        self.max_lag = int(max_lag)
        self.mrs = np.array([rtol, atol, dT, react], dtype=np.float64)
        self.mr = np.zeros((n_cells, N_MR))
        self.ring = np.zeros((self.max_lag, N_SG, n_cells))
        self.ring_t = np.zeros((self.max_lag, 2))
        self.ring_e = np.zeros((self.max_lag, n_cells))
        self.records = 0            # bulk records received
        self.due = np.zeros(n_cells, dtype=np.int64)

    def advance(self, rec):
        """Receive the StageRecord ``rec`` of one bulk step and step the
        spheres that are due (module docstring)."""
        k = self.records
        j = k % self.max_lag
        r = self.ring[j]
        r[SG_DE] = rec.de[2]
        r[SG_DE1] = np.minimum(np.maximum(rec.de[1], 0.0), rec.de[2])
        r[SG_SIG0] = rec.sigma[0]
        r[SG_SIG1] = rec.sigma[1]
        r[SG_SIG2] = rec.sigma[2]
        self.ring_t[j, 0] = rec.t0
        self.ring_t[j, 1] = rec.t
        self.ring_e[j] = rec.e_th
        self.records = k + 1
        self._step(k, False)

    def sync(self):
        """Step every active sphere behind the last bulk step to it (the end
        of a run), so that every cell's sphere holds the bulk state of now."""
        if self.records > 0:
            self._step(self.records - 1, True)

    def _step(self, k, force):
        due_cells(self.cells, self.mr, self.ring, self.ring_t, k, force, self.max_lag, self.sp, self.mrs,
                  self.due)
        act = (self.cells[:, CELL_STATE] == SPHERE_ACTIVE) & (self.due != 0)
        twice = act & (self.due == 2) & (self.mr[:, MR_START] < k)    # two steps: catch up, then record k
        tk = time.perf_counter()
        multirate_chunk(self.T, self.lam, self.cells, self.stage, self.mr, (self.ring, self.ring_t, self.ring_e),
                        k, self.grid.g, self.sp, self.mrs, self.due, self.n_threads)
        self.kernel_time += time.perf_counter() - tk
        # node-updates counted as Spheres counts them (the spheres active before the step), once more
        # for those that stepped twice
        self.node_updates += int(np.count_nonzero(act) + np.count_nonzero(twice)) * self.N
        if not force:
            self.chunks += 1
        self.raise_if_failed(lambda c: f"t = {self.mr[c, MR_TS]:.6e} s")

    def lag(self):
        """Per cell, how far (s) each sphere lags the last bulk step."""
        t = self.ring_t[(self.records - 1) % self.max_lag, 1] if self.records else 0.0
        return t - self.mr[:, MR_TS]
