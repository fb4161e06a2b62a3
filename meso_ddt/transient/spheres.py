"""Hot-spot spheres carried by every Lagrangian cell of the tube (paper
Eqs. 12-21; docs/numerics.md).

Each cell ``i`` carries a sphere of ``N`` radial cells (``T_hat``,
``lam_hat``) and its own ``sigma = (r_c/r_o)^3`` (a row of the bulk state).
The bulk scheme advances the bulk and hands over the
:class:`~meso_ddt.transient.bulk.StageRecord` of its steps (:meth:`Spheres.advance`
imports no bulk scheme); with it the spheres take one TR-BDF2 step of the
record's length ``h`` (a *chunk*) with the driver every solver uses
(:func:`meso_ddt.sphere.driver.sphere_step`):

* the Eq. 5 dissipation of the chunk (both Strang half steps of every hydro
  step) is deposited localized inside ``r <= r_c`` (Eq. 21),
  integrated exactly while ``r_c`` grows;
* the cumulative dissipation and ``sigma`` at the intermediate stage
  ``t + gamma h`` are the record's (the explicit scheme's ``substeps``
  hydro steps interpolate them, the implicit scheme's one step has them
  exactly: its stages are the sphere's);
* whatever else the bulk thermal energy ``e_th = e - e_cold - B`` gained
  (the hydro step's numerical dissipation, ``e_num``) is deposited
  uniformly, so that ``c_v (T_avg - T0) - q lam_avg = e_th`` to round-off;
* the energy convention: the sphere heats with ``rho_s0 c_v``
  and receives the deposit per unit mass; reaction converts chemical to
  thermal energy inside the sphere (``c_v T - q lam`` is unchanged by it),
  so the bulk ``e`` (which includes ``-q lam``) is unchanged and, with no
  thermal pressure, so is the mechanics; bulk ``T`` and ``lam`` are the
  sphere's volume averages (Eqs. 17-18).

Cells are skipped (state ``SPHERE_SKIP``) until their cumulative dissipation
exceeds ``SP_SKIP_E`` (J/kg): such a sphere is uniform and unforced, so
the little it receives is added uniformly (it stays uniform). A sphere
that ignites is frozen (``SPHERE_IGNITED``): it still receives its
deposits uniformly, so the energy identity holds in every cell throughout
a run. Per-cell accounts live in the table ``cells`` (columns ``CELL_*``).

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
from ..sphere.deposit import quad_interp
from ..sphere.driver import sphere_step, sphere_step_melt
from ..sphere.layout import (G_A, G_B, G_W, MELT_CAP, N_BUF, N_RES, N_STP, N_WORK, RES_DONE, RES_HELD,
                             RES_IGNITED, RES_ITERS, RES_LAVG, RES_PEAK, RES_PEAK_T, RES_TAVG, RES_TMAX, SP_CV,
                             SP_LC, SP_MELT, SP_QC, SP_SKIP_E, SP_T0, SP_TM, STP_DE, STP_DE1, STP_H, STP_SHIFT,
                             STP_SIG0, STP_SIG1, STP_SIG2, STP_T0)
from ..sphere.linalg import FAST, factor_conduction, value_range
from ..sphere.melt import T_of_H, melt_state, melt_twin, solid_deposit
from ..tableau import TR_BDF2
from .bulk import SolverFailure

# sphere states
SPHERE_SKIP, SPHERE_ACTIVE, SPHERE_IGNITED = 0, 1, 2
# columns of the per-cell table
(CELL_TPEAK,       # running peak of the centre T_hat (K)
 CELL_TPEAK_TIME,  # its time (s)
 CELL_TMAX,        # max T_hat now (K)
 CELL_TAVG,        # volume-averaged T_hat (K)
 CELL_LAVG,        # volume-averaged lam_hat
 CELL_SRATE,       # heating rate of the centre over the last sphere step / rho_s0 (W/kg)
 CELL_T_IGN,       # ignition time (s), nan before
 CELL_NEWTON,      # Newton iterations so far
 CELL_ENUM,        # energy deposited uniformly so far (J/kg)
 CELL_ELOC,        # Eq. 5 dissipation deposited localized so far (J/kg)
 CELL_ETH,         # bulk thermal energy now (J/kg)
 CELL_STATE,       # SPHERE_SKIP, SPHERE_ACTIVE or SPHERE_IGNITED
 CELL_FAIL,        # 1 where the last sphere step failed
 # melting on (docs/melting.md; T holds the enthalpy H, CELL_TAVG its average)
 CELL_FMELT,       # melt fraction averaged over the sphere
 CELL_RMELT,       # molten radius / r_o
 CELL_FMELT_PEAK,  # running peaks of both
 CELL_RMELT_PEAK,
 CELL_HELD,        # melt = cap: Eq. 5 deposit moved from molten to solid material so far (J/kg)
 ) = range(18)
N_CELL_COLS = 18
# rows of the stage values of a chunk (from its StageRecord)
(SG_DE1,    # Eq. 5 dissipation over [t, t + gamma h] (J/kg)
 SG_DE,     # ... over the chunk
 SG_SIG0,   # sigma at t, t + gamma h, t + h
 SG_SIG1,
 SG_SIG2,
 ) = range(5)
N_SG = 5
BLOCK = 8          # cells per thread work unit
D_STAGE = TR_BDF2.d   # the diagonal coefficient of both TR-BDF2 stages
MELT_ON = False       # True in the melting twins (melt_twin), a compile-time constant


@njit(cache=True)
def _melt_record(d, Tc, grid, sp):
    """Melting on: the cell's maximum ``T_hat`` (``T(max H)``, ``T(H)``
    monotone), melt fraction averaged over the sphere, molten radius / r_o
    (:func:`~meso_ddt.sphere.melt.melt_state`) and their running peaks,
    from its enthalpy row ``Tc``."""
    T_m, Lc = sp[SP_TM], sp[SP_LC]
    d[CELL_TMAX] = T_of_H(value_range(Tc)[1], T_m, Lc)
    fa, rm = melt_state(Tc, grid[G_A], grid[G_B], T_m, Lc)
    d[CELL_FMELT] = fa
    d[CELL_RMELT] = rm
    d[CELL_FMELT_PEAK] = max(d[CELL_FMELT_PEAK], fa)
    d[CELL_RMELT_PEAK] = max(d[CELL_RMELT_PEAK], rm)


@njit(cache=True, fastmath=FAST)
def _bookkeeping(c0, c1, T, cells, stage, stp, grid, sp, w_sum, d_num, active):
    """Cells ``c0..c1-1``: the energy accounts of the chunk (see
    :func:`sphere_chunk`) and activation of skipped cells. Skipped and
    ignited (frozen) cells take their whole deposit uniformly (a uniform
    shift moves the max and the average by the same amount; a skipped
    sphere is uniform, lam = 0); the cells to step are listed in
    ``active[:m]`` (returned ``m``), their uniform deposit (J/kg) in
    ``d_num``. The chunk's ``h`` and ``t0`` are ``stp[STP_H]``,
    ``stp[STP_T0]``. With melting on, ``T`` holds the enthalpy ``H`` (K)
    and the shift is one of ``H``: ``c_v (H_avg - T0) - q lam_avg`` is the
    sphere's energy ``c_v (T_avg - T0) + L_melt f_avg - q lam_avg``."""
    c_v, qc, T0, skip_e = sp[SP_CV], sp[SP_QC], sp[SP_T0], sp[SP_SKIP_E]
    h, t0 = stp[STP_H], stp[STP_T0]
    N = T.shape[1]
    m = 0
    for c in range(c0, c1):
        d = cells[c]
        d[CELL_FAIL] = 0.0
        d_loc = stage[SG_DE, c]
        # the sphere's energy now, c_v (T_avg - T0) - q lam_avg, from the
        # averages measured at the end of the last chunk (so that round-off
        # of the sphere steps cannot accumulate)
        es = c_v * (d[CELL_TAVG] - qc * d[CELL_LAVG] - T0)
        d_num[c] = d[CELL_ETH] - es - d_loc
        d[CELL_ELOC] += d_loc
        d[CELL_ENUM] += d_num[c]
        d[CELL_SRATE] = d_loc / h / min(stage[SG_SIG2, c], 1.0) if h > 0.0 else 0.0
        if d[CELL_STATE] == SPHERE_SKIP and d[CELL_ELOC] > skip_e:
            d[CELL_STATE] = SPHERE_ACTIVE
        if d[CELL_STATE] == SPHERE_ACTIVE:
            active[m] = c
            m += 1
            continue
        sh = (d_loc + d_num[c]) / c_v
        Tc = T[c]
        for i in range(N):
            Tc[i] += sh
        if d[CELL_STATE] == SPHERE_SKIP:
            d[CELL_TMAX] = Tc[0]
            d[CELL_TAVG] = Tc[0] * w_sum
            tc = T_of_H(Tc[0], sp[SP_TM], sp[SP_LC]) if MELT_ON else Tc[0]
            if tc > d[CELL_TPEAK]:
                d[CELL_TPEAK] = tc
                d[CELL_TPEAK_TIME] = t0 + h
        else:
            d[CELL_TMAX] += sh
            d[CELL_TAVG] += sh * w_sum
        if MELT_ON:
            # H moved uniformly: T(H) and the melt state from the row
            _melt_record(d, Tc, grid, sp)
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
    d_loc = stage[SG_DE, c]
    stp[STP_SHIFT] = d_num[c] / sp[SP_CV]
    if MELT_ON:
        if sp[SP_MELT] == MELT_CAP:
            # cap: no deposit in molten material, the uniform one included
            # (docs/melting.md): it goes to the solid
            solid_deposit(Tc, stp[STP_SHIFT], grid[G_W], sp)
            stp[STP_SHIFT] = 0.0
    stp[STP_DE1] = stage[SG_DE1, c]
    stp[STP_DE] = d_loc
    stp[STP_SIG0] = stage[SG_SIG0, c]
    stp[STP_SIG1] = stage[SG_SIG1, c]
    stp[STP_SIG2] = stage[SG_SIG2, c]
    res[RES_PEAK] = d[CELL_TPEAK]
    res[RES_PEAK_T] = d[CELL_TPEAK_TIME]
    if not sphere_step(Tc, lam[c], stp, grid, F, sp, wk, bufs, res):
        d[CELL_FAIL] = 1.0
        return
    d[CELL_NEWTON] += res[RES_ITERS]
    d[CELL_TPEAK] = res[RES_PEAK]
    d[CELL_TPEAK_TIME] = res[RES_PEAK_T]
    d[CELL_TMAX] = res[RES_TMAX]
    d[CELL_TAVG] = res[RES_TAVG]
    d[CELL_LAVG] = res[RES_LAVG]
    if MELT_ON:
        if sp[SP_MELT] == MELT_CAP:
            # the Eq. 5 deposit cap_deposits withheld from molten material
            # (K, volume-weighted) goes to the solid, so that the sphere
            # keeps the bulk thermal energy (docs/melting.md)
            held = res[RES_HELD]
            solid_deposit(Tc, held, grid[G_W], sp)
            d[CELL_TAVG] += held
            d[CELL_HELD] += held * sp[SP_CV]
            tc = T_of_H(Tc[0], sp[SP_TM], sp[SP_LC])
            if tc > d[CELL_TPEAK]:
                d[CELL_TPEAK] = tc
                d[CELL_TPEAK_TIME] = t0 + h
    if res[RES_IGNITED] != 0.0:
        # ignited inside the step: frozen from there; the rest of the
        # step's dissipation goes in uniformly (energy identity)
        d[CELL_STATE] = SPHERE_IGNITED
        d[CELL_T_IGN] = t0 + res[RES_DONE] * h
        sh = (d_loc - quad_interp(res[RES_DONE], 0.0, stage[SG_DE1, c], d_loc)) / sp[SP_CV]
        for i in range(N):
            Tc[i] += sh
        d[CELL_TMAX] += sh
        d[CELL_TAVG] += sh * w_sum
    if MELT_ON:
        _melt_record(d, Tc, grid, sp)


@njit(cache=True, parallel=True)
def sphere_chunk(T, lam, cells, stage, grid, sp, h, t0, n_threads):
    """Advance every cell's sphere over one chunk of length ``h`` (s) from
    ``t0`` (s).

    ``cells`` (columns ``CELL_*``): ``CELL_ELOC`` the cumulative Eq. 5
    dissipation (J/kg, updated here by ``stage[SG_DE]``), ``CELL_ETH`` the
    bulk thermal energy now. The localized deposit is ``stage[SG_DE]``; the
    rest of ``CELL_ETH`` minus the sphere's energy is deposited uniformly (the
    numerical dissipation of the hydro step, plus the round-off of the
    previous sphere step; summed in ``CELL_ENUM``). ``CELL_STATE``: skipped,
    active or ignited (frozen). ``CELL_FAIL`` is 1 where the step failed.
    Threads take blocks of ``BLOCK`` cells round-robin. Without melting;
    with melting on (``sp[SP_MELT]``), its twin :data:`sphere_chunk_melt`
    (``T`` holds the enthalpy ``H``)."""
    n, N = T.shape
    F = np.empty((3, N))
    factor_conduction(D_STAGE * h, grid, F)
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
            n_active = _bookkeeping(c0, min(n, c0 + BLOCK), T, cells, stage, stp, grid, sp, w_sum, d_num, active)
            for j in range(n_active):
                _active_cell(active[j], T, lam, cells, stage, d_num, (grid, F, sp), ws, w_sum)


# ----------------------------------------------------------------------
class Spheres:
    """The spheres of all cells and the chunk bookkeeping (arrays only;
    :class:`~meso_ddt.transient.tuberun.TubeRun` drives it). ``sp`` is the
    sphere settings vector (:func:`meso_ddt.sphere.settings`),
    ``substeps`` the explicit scheme's hydro steps per sphere step (for the
    summary)."""

    def __init__(self, n_cells, grid, sp, substeps=1):
        N = grid.N
        self.grid = grid
        self.N = N
        self.n = n_cells
        self.sp = np.ascontiguousarray(sp, dtype=np.float64)
        T0 = float(self.sp[SP_T0])
        self.T = np.full((n_cells, N), T0)
        self.lam = np.zeros((n_cells, N))
        self.cells = np.zeros((n_cells, N_CELL_COLS))
        self.cells[:, CELL_STATE] = SPHERE_SKIP if self.sp[SP_SKIP_E] >= 0 else SPHERE_ACTIVE
        self.cells[:, CELL_TPEAK] = T0
        self.cells[:, CELL_TMAX] = T0
        self.cells[:, CELL_TAVG] = T0
        self.cells[:, CELL_T_IGN] = np.nan
        self.substeps = int(substeps)
        self.stage = np.zeros((N_SG, n_cells))
        self.n_threads = get_num_threads()
        self.chunks = 0
        self.node_updates = 0
        self.kernel_time = 0.0      # wall time (s) inside sphere_chunk

    @property
    def state(self):
        """Per-cell state (SPHERE_SKIP, SPHERE_ACTIVE, SPHERE_IGNITED) as integers."""
        return self.cells[:, CELL_STATE].astype(np.int64)

    @property
    def z(self):
        from ..sphere.layout import SP_Z
        return float(self.sp[SP_Z])

    @property
    def melt(self) -> int:
        """0 (off), MELT_LATENT or MELT_CAP (:mod:`meso_ddt.sphere.layout`):
        with melting on, ``T`` holds the enthalpy ``H = T + (L_melt/c_v) f``
        (K) and the kernels are the melting twins."""
        return int(self.sp[SP_MELT])

    def temperature(self, H=None):
        """T_hat (K) of the rows ``H`` (default: ``self.T``): ``T(H) = H -
        (L_melt/c_v) f`` with melting on (:mod:`meso_ddt.sphere.melt`), the
        rows themselves without."""
        H = self.T if H is None else H
        if not self.melt:
            return H
        T_m, Lc = self.sp[SP_TM], self.sp[SP_LC]
        f = np.clip((H - T_m) / Lc, 0.0, 1.0) if Lc > 0.0 else (H > T_m).astype(float)
        return H - Lc * f

    def advance(self, rec):
        """One sphere step over the bulk steps of the StageRecord ``rec``
        (:class:`~meso_ddt.transient.bulk.StageRecord`)."""
        t0, t, h = rec.t0, rec.t, rec.h
        sg = self.stage
        sg[SG_DE] = rec.de[2]
        sg[SG_DE1] = np.minimum(np.maximum(rec.de[1], 0.0), rec.de[2])
        sg[SG_SIG0] = rec.sigma[0]
        sg[SG_SIG1] = rec.sigma[1]
        sg[SG_SIG2] = rec.sigma[2]
        self.cells[:, CELL_ETH] = rec.e_th
        self.node_updates += int(np.count_nonzero(self.cells[:, CELL_STATE] == SPHERE_ACTIVE)) * self.N
        tk = time.perf_counter()
        kernel = sphere_chunk_melt if self.melt else sphere_chunk
        kernel(self.T, self.lam, self.cells, self.stage, self.grid.g, self.sp, h, t0, self.n_threads)
        self.kernel_time += time.perf_counter() - tk
        self.chunks += 1
        self.raise_if_failed(lambda c: f"t = {t:.6e} s, h = {h:.3e} s")

    def raise_if_failed(self, when):
        """SolverFailure naming the first cell whose sphere step failed
        (``CELL_FAIL``); ``when(c)`` gives the cell's time for the message."""
        fail = self.cells[:, CELL_FAIL]
        if fail.any():
            c = int(np.flatnonzero(fail)[0])
            raise SolverFailure(f"hot-spot sphere step failed (Newton, sub-steps down to h/2^50) in cell {c} "
                                f"at {when(c)}")

    def sync(self):
        """Bring every sphere to the last bulk step: they are there already
        (a hook for the multirate spheres, :mod:`.multirate`)."""

    # diagnostics -------------------------------------------------------
    def sphere_energy(self):
        """c_v (T_avg - T0) - q lam_avg (J/kg) per cell; with melting on
        ``c_v (T_avg - T0) + L_melt f_avg - q lam_avg``, which is
        ``c_v (H_avg - T0) - q lam_avg`` (``T`` holds ``H``)."""
        w = self.grid.w
        c_v, qc, T0 = self.sp[SP_CV], self.sp[SP_QC], self.sp[SP_T0]
        return c_v * (self.T @ w - T0) - qc * c_v * (self.lam @ w)

    def r_c(self, b):
        """Localization centre radii (m) of the cells of the bulk ``b``."""
        return self.grid.r_o * np.cbrt(np.minimum(b.sigma, 1.0))



# the melting twins (meso_ddt.sphere.melt.melt_twin): T holds the enthalpy H
_active_cell_melt = melt_twin(_active_cell, "_active_cell_melt", sphere_step=sphere_step_melt)
_bookkeeping_melt = melt_twin(_bookkeeping, "_bookkeeping_melt")
sphere_chunk_melt = melt_twin(sphere_chunk, "sphere_chunk_melt", _active_cell=_active_cell_melt,
                              _bookkeeping=_bookkeeping_melt)
