"""Hot-spot spheres carried by every Lagrangian cell of the tube (DESIGN
1.4-1.6, 3).

Each cell ``i`` carries a sphere of ``N`` radial cells (``T_hat``,
``lam_hat``) and its own ``sigma = (r_c/r_o)^3`` (a row of the bulk state).
The bulk is advanced by :func:`~meso_ddt.transient.stepper.bulk_chunk`;
every ``k`` hydro steps (a *chunk*) the spheres take one TR-BDF2 step of
the chunk's length ``h`` with the driver every solver uses
(:func:`meso_ddt.sphere.driver.sphere_step`):

* the Eq. 5 dissipation of the chunk (both Strang half steps of every hydro
  step, DESIGN 3) is deposited localized inside ``r <= r_c`` (Eq. 21),
  integrated exactly while ``r_c`` grows;
* the cumulative dissipation and ``sigma`` at the intermediate stage
  ``t + GAMMA h`` come from a quadratic through the chunk start, the hydro
  step nearest the stage and the chunk end (for a one-step chunk: the
  previous hydro step, the start and the end);
* whatever else the bulk thermal energy ``e_th = e - e_cold - B`` gained
  (the hydro step's numerical dissipation, ``e_num``) is deposited
  uniformly, so that ``c_v (T_avg - T0) - q lam_avg = e_th`` to round-off;
* the energy convention (DESIGN 5): the sphere heats with ``rho_s0 c_v``
  and receives the deposit per unit mass; reaction converts chemical to
  thermal energy inside the sphere (``c_v T - q lam`` is unchanged by it),
  so the bulk ``e`` (which includes ``-q lam``) is unchanged and, with no
  thermal pressure, so is the mechanics; bulk ``T`` and ``lam`` are the
  sphere's volume averages (Eqs. 17-18).

With the implicit bulk scheme (:mod:`~meso_ddt.transient.implicit`,
``run.scheme = "implicit"``) the spheres take one step per accepted bulk
step instead: the bulk's TR-BDF2 has the sphere's stage fraction, so the
dissipation over the stage and the step (the bulk's own quadrature of
Eq. 5) and ``sigma`` at the start, the stage and the end are exact, with
no interpolation; the deposits are as above, so the energy identity holds
the same way.

Cells are skipped (state ``S_SKIP``) until their cumulative dissipation
exceeds ``SP_SKIP_E`` (J/kg): such a sphere is uniform and unforced, so
the little it receives is added uniformly (it stays uniform). A sphere
that ignites (DESIGN 1.6) is frozen (``S_IGNITED``): it still receives its
deposits uniformly, so the energy identity holds in every cell throughout
a run. Per-cell accounts live in the table ``cells`` (columns ``D_*``).

Threads take blocks of ``BLOCK`` cells in a strided pattern (thread ``j``
of ``m`` takes blocks ``j, j + m, ...``): the wave concentrates the work in
one stretch of cells, and whole blocks keep threads off each other's cache
lines. All kernels take arrays and floats only.
"""
from __future__ import annotations

import time

import numpy as np
from numba import get_num_threads

from .._numba import njit, prange
from ..material import B, e_cold, rho_s_of
from ..sphere.deposit import quad_interp
from ..sphere.driver import sphere_step
from ..sphere.layout import (G_W, N_BUF, N_RES, N_STP, N_WORK, RES_DONE, RES_IGNITED, RES_ITERS, RES_LAVG,
                             RES_PEAK, RES_PEAK_T, RES_TAVG, RES_TMAX, SP_CV, SP_QC, SP_SKIP_E, SP_T0, STP_DE,
                             STP_DE1, STP_H, STP_SHIFT, STP_SIG0, STP_SIG1, STP_SIG2, STP_T0)
from ..sphere.linalg import FAST, factor_conduction
from ..sphere.stage import C_STAGE, GAMMA
from .state import E, PHI, PHI_TILDE, REC_E, REC_S, REC_T, U, V, row_length
from .stepper import SolverFailure, bulk_chunk

# sphere states
S_SKIP, S_ACTIVE, S_IGNITED = 0, 1, 2
# columns of the per-cell table
(D_TPEAK,       # running peak of the centre T_hat (K)
 D_TPEAK_TIME,  # its time (s)
 D_TMAX,        # max T_hat now (K)
 D_TAVG,        # volume-averaged T_hat (K)
 D_LAVG,        # volume-averaged lam_hat
 D_SRATE,       # heating rate of the centre over the last sphere step / rho_s0 (W/kg)
 D_T_IGN,       # ignition time (s), nan before
 D_NEWTON,      # Newton iterations so far
 D_ENUM,        # energy deposited uniformly so far (J/kg)
 D_ELOC,        # Eq. 5 dissipation deposited localized so far (J/kg)
 D_ETH,         # bulk thermal energy now (J/kg)
 D_STATE,       # S_SKIP, S_ACTIVE or S_IGNITED
 D_FAIL,        # 1 where the last sphere step failed
 ) = range(13)
N_DIAG = 13
# rows of the stage values of a chunk
ST_DE1, ST_DE, ST_SIG0, ST_SIG1, ST_SIG2 = range(5)
N_ST = 5
BLOCK = 8          # cells per thread work unit


@njit(cache=True)
def thermal_energy(q, m, out):
    """Bulk thermal energy e_th = E - u^2/2 - e_cold - B (J/kg) per cell."""
    Vq, u, Eq, phi, pt = q[V], q[U], q[E], q[PHI], q[PHI_TILDE]
    for i in range(out.shape[0]):
        out[i] = Eq[i] - 0.5 * u[i] * u[i] - e_cold(m, rho_s_of(phi[i], Vq[i])) - B(m, phi[i], pt[i])


@njit(cache=True)
def _quad_at(x1, y1, x2, y2, x):
    """Quadratic through (0, 0), (x1, y1), (x2, y2), evaluated at x."""
    return y1 * x * (x - x2) / (x1 * (x1 - x2)) + y2 * x * (x - x1) / (x2 * (x2 - x1))


@njit(cache=True)
def stage_values(rec, k, prev, stage):
    """Dissipation and sigma at the TR-BDF2 stage t + GAMMA h of a chunk of
    ``k`` hydro steps (records ``rec`` of
    :func:`~meso_ddt.transient.stepper.bulk_chunk`; see the module
    docstring) into ``stage`` (rows ``ST_*``); clipped to the chunk's range
    (both are monotone in time). ``prev``: the last hydro step of the
    previous chunk (row 0 its dt in column 0, row 1 its dE, row 2 its
    dsigma), used by one-step chunks."""
    rec_t = rec[REC_T, :, 0]
    rec_E = rec[REC_E]
    rec_S = rec[REC_S]
    prev_dt = prev[0, 0]
    n = stage.shape[1]
    h = rec_t[k] - rec_t[0]
    if k >= 2:
        j = 1
        best = 1e300
        for jj in range(1, k):
            d = abs((rec_t[jj] - rec_t[0]) / h - GAMMA)
            if d < best:
                best = d
                j = jj
        th = (rec_t[j] - rec_t[0]) / h
    else:
        j = -1
        th = -prev_dt / h
    for i in range(n):
        Ef = rec_E[k, i]
        Sf = rec_S[k, i]
        S0 = rec_S[0, i]
        if j > 0:
            Ej = rec_E[j, i]
            Sj = rec_S[j, i] - S0
        else:
            Ej = -prev[1, i]
            Sj = -prev[2, i]
        if j < 0 and prev_dt <= 0.0:
            e1 = GAMMA * Ef
            s1 = GAMMA * (Sf - S0)
        else:
            e1 = _quad_at(th, Ej, 1.0, Ef, GAMMA)
            s1 = _quad_at(th, Sj, 1.0, Sf - S0, GAMMA)
        stage[ST_DE, i] = Ef
        stage[ST_DE1, i] = min(max(e1, 0.0), Ef)
        stage[ST_SIG0, i] = S0
        stage[ST_SIG2, i] = Sf
        stage[ST_SIG1, i] = S0 + min(max(s1, 0.0), Sf - S0)


@njit(cache=True, fastmath=FAST)
def _bookkeeping(c0, c1, T, cells, stage, stp, sp, w_sum, d_num, active):
    """Cells ``c0..c1-1``: the energy accounts of the chunk (see
    :func:`sphere_chunk`) and activation of skipped cells. Skipped and
    ignited (frozen) cells take their whole deposit uniformly (a uniform
    shift moves the max and the average by the same amount; a skipped
    sphere is uniform, lam = 0); the cells to step are listed in
    ``active[:m]`` (returned ``m``), their uniform deposit (J/kg) in
    ``d_num``. The chunk's ``h`` and ``t0`` are ``stp[STP_H]``,
    ``stp[STP_T0]``."""
    c_v, qc, T0, skip_e = sp[SP_CV], sp[SP_QC], sp[SP_T0], sp[SP_SKIP_E]
    h, t0 = stp[STP_H], stp[STP_T0]
    N = T.shape[1]
    m = 0
    for c in range(c0, c1):
        d = cells[c]
        d[D_FAIL] = 0.0
        d_loc = stage[ST_DE, c]
        # the sphere's energy now, c_v (T_avg - T0) - q lam_avg, from the
        # averages measured at the end of the last chunk (so that round-off
        # of the sphere steps cannot accumulate)
        es = c_v * (d[D_TAVG] - qc * d[D_LAVG] - T0)
        d_num[c] = d[D_ETH] - es - d_loc
        d[D_ELOC] += d_loc
        d[D_ENUM] += d_num[c]
        d[D_SRATE] = d_loc / h / min(stage[ST_SIG2, c], 1.0) if h > 0.0 else 0.0
        if d[D_STATE] == S_SKIP and d[D_ELOC] > skip_e:
            d[D_STATE] = S_ACTIVE
        if d[D_STATE] == S_ACTIVE:
            active[m] = c
            m += 1
            continue
        sh = (d_loc + d_num[c]) / c_v
        Tc = T[c]
        for i in range(N):
            Tc[i] += sh
        if d[D_STATE] == S_SKIP:
            d[D_TMAX] = Tc[0]
            d[D_TAVG] = Tc[0] * w_sum
            if Tc[0] > d[D_TPEAK]:
                d[D_TPEAK] = Tc[0]
                d[D_TPEAK_TIME] = t0 + h
        else:
            d[D_TMAX] += sh
            d[D_TAVG] += sh * w_sum
    return m


@njit(cache=True, fastmath=FAST)
def _active_cell(c, T, lam, cells, stage, d_num, ctx, ws, w_sum):
    """The sphere step of an active cell ``c`` over the chunk (see
    :func:`sphere_chunk`): ``ctx = (grid, F, sp)``, the chunk's constants;
    ``ws = (wk, bufs, stp, res)``, the thread's workspace, with the chunk's
    ``h`` and ``t0`` in ``stp``."""
    grid, F, sp = ctx
    wk, bufs, stp, res = ws
    h, t0 = stp[STP_H], stp[STP_T0]
    N = T.shape[1]
    d = cells[c]
    Tc = T[c]
    d_loc = stage[ST_DE, c]
    stp[STP_SHIFT] = d_num[c] / sp[SP_CV]
    stp[STP_DE1] = stage[ST_DE1, c]
    stp[STP_DE] = d_loc
    stp[STP_SIG0] = stage[ST_SIG0, c]
    stp[STP_SIG1] = stage[ST_SIG1, c]
    stp[STP_SIG2] = stage[ST_SIG2, c]
    res[RES_PEAK] = d[D_TPEAK]
    res[RES_PEAK_T] = d[D_TPEAK_TIME]
    if not sphere_step(Tc, lam[c], stp, grid, F, sp, wk, bufs, res):
        d[D_FAIL] = 1.0
        return
    d[D_NEWTON] += res[RES_ITERS]
    d[D_TPEAK] = res[RES_PEAK]
    d[D_TPEAK_TIME] = res[RES_PEAK_T]
    d[D_TMAX] = res[RES_TMAX]
    d[D_TAVG] = res[RES_TAVG]
    d[D_LAVG] = res[RES_LAVG]
    if res[RES_IGNITED] != 0.0:
        # ignited inside the step: frozen from there; the rest of the
        # step's dissipation goes in uniformly (energy identity)
        d[D_STATE] = S_IGNITED
        d[D_T_IGN] = t0 + res[RES_DONE] * h
        sh = (d_loc - quad_interp(res[RES_DONE], 0.0, stage[ST_DE1, c], d_loc)) / sp[SP_CV]
        for i in range(N):
            Tc[i] += sh
        d[D_TMAX] += sh
        d[D_TAVG] += sh * w_sum


@njit(cache=True, parallel=True)
def sphere_chunk(T, lam, cells, stage, grid, sp, h, t0, n_threads):
    """Advance every cell's sphere over one chunk of length ``h`` (s) from
    ``t0`` (s).

    ``cells`` (columns ``D_*``): ``D_ELOC`` the cumulative Eq. 5
    dissipation (J/kg, updated here by ``stage[ST_DE]``), ``D_ETH`` the
    bulk thermal energy now. The localized deposit is ``stage[ST_DE]``; the
    rest of ``D_ETH`` minus the sphere's energy is deposited uniformly (the
    numerical dissipation of the hydro step, plus the round-off of the
    previous sphere step; summed in ``D_ENUM``). ``D_STATE``: skipped,
    active or ignited (frozen). ``D_FAIL`` is 1 where the step failed.
    Threads take blocks of ``BLOCK`` cells round-robin."""
    n, N = T.shape
    F = np.empty((3, N))
    factor_conduction(C_STAGE * h, grid, F)
    w = grid[G_W]
    w_sum = 0.0
    for i in range(N):
        w_sum += w[i]
    d_num = np.empty(n)
    for th in prange(n_threads):
        wk = np.empty((N_WORK, N))
        bufs = np.empty((N_BUF, N))
        stp = np.empty(N_STP)
        stp[STP_H] = h
        stp[STP_T0] = t0
        res = np.empty(N_RES)
        active = np.empty(BLOCK, dtype=np.int64)
        ws = (wk, bufs, stp, res)
        for blk in range(th, (n + BLOCK - 1) // BLOCK, n_threads):
            c0 = blk * BLOCK
            k = _bookkeeping(c0, min(n, c0 + BLOCK), T, cells, stage, stp, sp, w_sum, d_num, active)
            for j in range(k):
                _active_cell(active[j], T, lam, cells, stage, d_num, (grid, F, sp), ws, w_sum)


# ----------------------------------------------------------------------
class Spheres:
    """The spheres of all cells and the chunk bookkeeping (arrays only;
    :class:`~meso_ddt.transient.tuberun.TubeRun` drives it). ``sp`` is the
    sphere settings vector (:func:`meso_ddt.sphere.settings`), ``k`` the
    hydro steps per sphere step."""

    def __init__(self, n_cells, grid, sp, k=1):
        N = grid.N
        self.grid = grid
        self.N = N
        self.n = n_cells
        self.sp = np.ascontiguousarray(sp, dtype=np.float64)
        T0 = float(self.sp[SP_T0])
        self.T = np.full((n_cells, N), T0)
        self.lam = np.zeros((n_cells, N))
        self.cells = np.zeros((n_cells, N_DIAG))
        self.cells[:, D_STATE] = S_SKIP if self.sp[SP_SKIP_E] >= 0 else S_ACTIVE
        self.cells[:, D_TPEAK] = T0
        self.cells[:, D_TMAX] = T0
        self.cells[:, D_TAVG] = T0
        self.cells[:, D_T_IGN] = np.nan
        self.k = int(k)
        self.rec = np.zeros((3, self.k + 1, row_length(n_cells)))
        self.prev = np.zeros((3, n_cells))
        self.stage = np.zeros((N_ST, n_cells))
        self.n_threads = get_num_threads()
        self.chunks = 0
        self.node_updates = 0
        self.kernel_time = 0.0      # wall time (s) inside sphere_chunk

    @property
    def state(self):
        """Per-cell state (S_SKIP, S_ACTIVE, S_IGNITED) as integers."""
        return self.cells[:, D_STATE].astype(np.int64)

    @property
    def z(self):
        from ..sphere.layout import SP_Z
        return float(self.sp[SP_Z])

    def _explicit_steps(self, b, t_stop):
        """k Strang steps of the explicit Bulk ``b`` (fewer to land on
        t_stop), recorded; the stage values by :func:`stage_values`.
        Returns the steps taken."""
        t, m = bulk_chunk(b.q, b.x_f, b.t, float(t_stop), b.s, b.tab, b.model.m, b.w, b.acc, self.rec)
        b.t = t
        b.steps += m
        b.check()
        if m == 0:
            return 0
        stage_values(self.rec, m, self.prev, self.stage)
        self.prev[0, 0] = self.rec[REC_T, m, 0] - self.rec[REC_T, m - 1, 0]
        n = self.n
        self.prev[1] = self.rec[REC_E, m, :n] - self.rec[REC_E, m - 1, :n]
        self.prev[2] = self.rec[REC_S, m, :n] - self.rec[REC_S, m - 1, :n]
        return m

    def _implicit_step(self, b, t_stop):
        """One accepted step of the ImplicitBulk ``b`` (TR-BDF2 with the
        sphere's stage fraction GAMMA): its stage values are exact, the
        Eq. 5 dissipation of the step and of its first stage and sigma at
        the start, the stage and the end (Eq. 12, grown by the bulk step).
        Returns the steps taken (0 or 1)."""
        from .implicit import R_SIG0, R_SIG1
        m = b.advance(float(t_stop), 1)
        if m == 0:
            return 0
        n = self.n
        st_ = self.stage
        de = b.de_step
        st_[ST_DE] = de
        st_[ST_DE1] = np.minimum(np.maximum(b.de_stage, 0.0), de)
        st_[ST_SIG0] = b.wk[R_SIG0, :n]
        st_[ST_SIG1] = b.wk[R_SIG1, :n]
        st_[ST_SIG2] = b.sigma
        return m

    def advance_chunk(self, b, t_stop):
        """One sphere step over the bulk's steps to it: k hydro steps of an
        explicit Bulk ``b`` (or fewer, to land on t_stop), one accepted step
        of an implicit one. Returns the bulk steps taken."""
        t0 = b.t
        m = _BULK_STEPS[b.scheme](self, b, t_stop)
        if m == 0:
            return 0
        t = b.t
        thermal_energy(b.q, b.model.m, self.cells[:, D_ETH])
        h = t - t0
        self.node_updates += int(np.count_nonzero(self.cells[:, D_STATE] == S_ACTIVE)) * self.N
        tk = time.perf_counter()
        sphere_chunk(self.T, self.lam, self.cells, self.stage, self.grid.g, self.sp, h, t0, self.n_threads)
        self.kernel_time += time.perf_counter() - tk
        self.chunks += 1
        fail = self.cells[:, D_FAIL]
        if fail.any():
            c = int(np.flatnonzero(fail)[0])
            raise SolverFailure(f"hot-spot sphere step failed (Newton, sub-steps down to h/2^50) in cell {c} "
                                f"at t = {t:.6e} s, h = {h:.3e} s")
        return m

    # diagnostics -------------------------------------------------------
    def sphere_energy(self):
        """c_v (T_avg - T0) - q lam_avg (J/kg) per cell."""
        w = self.grid.w
        c_v, qc, T0 = self.sp[SP_CV], self.sp[SP_QC], self.sp[SP_T0]
        return c_v * (self.T @ w - T0) - qc * c_v * (self.lam @ w)

    def r_c(self, b):
        """Localization centre radii (m) of the cells of Bulk ``b``."""
        return self.grid.r_o * np.cbrt(np.minimum(b.sigma, 1.0))


# how the spheres take their step from each bulk scheme (Bulk.scheme)
_BULK_STEPS = {"explicit": Spheres._explicit_steps, "implicit": Spheres._implicit_step}
