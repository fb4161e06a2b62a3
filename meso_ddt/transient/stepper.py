"""Time stepping of the bulk equations (Eqs. 1-3) in the Lagrangian mass
coordinate: the Strang step and the chunk kernel (docs/numerics.md).

A step is ``S(dt/2) H(dt) S(dt/2)``: the compaction source step of
:mod:`~meso_ddt.transient.relaxation` (SDIRK2, Eqs. 2-3, 5) around the
hydro step of :mod:`~meso_ddt.transient.hydro` (Eq. 1, MUSCL-Hancock),
with ``dt = cfl dm / max Z`` (CFL on the solid sound speed). Per cell,
``q[DE_STEP]`` is the Eq. 5 dissipation of the last full step (both source
halves, J/kg), ``q[E_DISS]`` its running sum.

:func:`bulk_chunk` takes up to ``k`` steps and, for the hot-spot spheres,
records after each the time, the dissipation since the chunk start and
``sigma = (r_c/r_o)^3`` grown by Eq. 12 with the actual ``rho_s``. It is
the one parallel function of the bulk (the source step's cells are dealt
to the threads), called from Python. A Newton failure of the source step
ends the chunk; :meth:`ExplicitBulk.check` turns it into a
:class:`~meso_ddt.transient.bulk.SolverFailure`.

For the hot-spot spheres (:meth:`ExplicitBulk.step`) a chunk is
``substeps`` hydro steps; its :class:`~meso_ddt.transient.bulk.StageRecord`
holds the dissipation and ``sigma`` at the start, the end and the TR-BDF2
stage ``t + gamma h``, the last from a quadratic through the chunk start,
the hydro step nearest the stage and the chunk end (for a one-step chunk:
the previous hydro step, the start and the end).
"""
from __future__ import annotations

import numpy as np

from .._numba import njit
from ..tableau import TR_BDF2
from .hydro import cell_state, hydro_step
from . import state as st
from .bulk import BulkState, SolverFailure, StageRecord
from .relaxation import source_step
from .state import row_length
from .state import (ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_NEWTON_FAIL, DE_STEP, E_DISS, N_REC, N_W, PHI, REC_E,
                    REC_S, REC_T, S_CFL, S_COMPACTION, S_DM, S_P_Y, SIGMA, W_ITERS, W_P, W_RS, W_Z)


@njit(cache=True, inline="always")
def strang_step(q, xf, t, dt, s, piston_table, m, w, acc):
    """One Strang step S(dt/2) H(dt) S(dt/2) from t (s); ``q[DE_STEP]``
    receives the Eq. 5 dissipation of both source halves (J/kg)."""
    N = xf.shape[0] - 1
    de = q[DE_STEP, :N]
    for i in range(N):
        de[i] = 0.0
    iters = w[W_ITERS, :N]
    # one call site of source_step for both halves: it is inlined (Numba
    # IR) with its parallel loops, and each inlined copy is compiled again
    for part in range(3):
        if part == 1:
            hydro_step(q, xf, t, dt, s, piston_table, m, w, acc)
        elif s[S_COMPACTION] != 0.0:
            source_step(q, 0.5 * dt, t, m, s, iters, acc)


@njit(cache=True, parallel=True)
def bulk_chunk(q, xf, t, t_stop, s, piston_table, m, w, acc, rec):
    """Up to ``rec.shape[1] - 1`` Strang steps from ``t`` (s), stopping at
    ``t_stop`` (the last step cut to land on it) or after a Newton failure;
    ``piston_table``: the piston drive's table (drive codes 0-3 of
    :func:`~meso_ddt.transient.boundaries.piston_velocity`).

    When ``rec`` has room for every cell (the spheres' chunks), after step
    ``j`` (1-based) ``rec[REC_T, j, 0]`` is the time, ``rec[REC_E, j, i]`` the dissipation since the chunk start
    (J/kg) and ``rec[REC_S, j, i]`` the cell's ``sigma``, which grows by
    Eq. 12, ``dsigma = rho_s de / P_Y`` with ``rho_s`` the mean over the
    step; row 0 is the start. Returns (t, steps taken)."""
    N = xf.shape[0] - 1
    n_max = rec.shape[1] - 1
    record = rec.shape[2] >= N
    P_Y = s[S_P_Y]
    Vq, phi, e_diss, de, sig = q[st.V, :N], q[PHI, :N], q[E_DISS, :N], q[DE_STEP, :N], q[SIGMA, :N]
    rs_old = w[W_RS, :N]
    P = w[W_P, :N]
    Z = w[W_Z, :N]
    if record:
        rec[REC_T, 0, 0] = t
        for i in range(N):
            rec[REC_E, 0, i] = 0.0
            rec[REC_S, 0, i] = sig[i]
    steps = 0
    while t < t_stop and steps < n_max:
        zmax = cell_state(Vq, phi, m, P, Z)
        dt = s[S_CFL] * s[S_DM] / zmax
        last = False
        if t + dt >= t_stop:
            dt = t_stop - t
            last = True
        if record:
            for i in range(N):
                rs_old[i] = 1.0 / (phi[i] * Vq[i])
        strang_step(q, xf, t, dt, s, piston_table, m, w, acc)
        t = t_stop if last else t + dt
        steps += 1
        if record:
            rec[REC_T, steps, 0] = t
            for i in range(N):
                d = de[i]
                e_diss[i] += d
                rs = 0.5 * (rs_old[i] + 1.0 / (phi[i] * Vq[i]))
                sig[i] += rs * d / P_Y
                rec[REC_E, steps, i] = rec[REC_E, steps - 1, i] + d
                rec[REC_S, steps, i] = sig[i]
        else:
            for i in range(N):
                e_diss[i] += de[i]
        if acc[ACC_NEWTON_FAIL] > 0.0:
            break
    return t, steps


@njit(cache=True)
def front_position(xf, phi, level):
    """Lab position (m) of the rightmost crossing of phi = level, linear in
    the cell centres; the piston face position if no cell reaches it."""
    N = phi.shape[0]
    i = N - 1
    while i >= 0 and phi[i] < level:
        i -= 1
    if i < 0:
        return xf[0]
    xc = 0.5 * (xf[i] + xf[i + 1])
    if i == N - 1:
        return xc
    xn = 0.5 * (xf[i + 1] + xf[i + 2])
    s = (phi[i] - level) / (phi[i] - phi[i + 1])
    return xc + s * (xn - xc)


GAMMA = TR_BDF2.gamma


@njit(cache=True)
def _quad_at(x1, y1, x2, y2, x):
    """Quadratic through (0, 0), (x1, y1), (x2, y2), evaluated at x."""
    return y1 * x * (x - x2) / (x1 * (x1 - x2)) + y2 * x * (x - x1) / (x2 * (x2 - x1))


@njit(cache=True)
def stage_values(rec, n_steps, prev, de, sigma):
    """Dissipation since the chunk start and sigma at the TR-BDF2 stage ends
    (rows k = 0, 1, 2 of ``de`` and ``sigma``; stage 1 at t + gamma h) of a
    chunk of ``n_steps`` hydro steps (records ``rec`` of :func:`bulk_chunk`;
    see the module docstring); the stage values clipped to the chunk's
    range (both are monotone in time). ``prev``: the last hydro step of the
    previous chunk (row 0 its dt in column 0, row 1 its dE, row 2 its
    dsigma), used by one-step chunks."""
    rec_t = rec[REC_T, :, 0]
    rec_E = rec[REC_E]
    rec_S = rec[REC_S]
    prev_dt = prev[0, 0]
    n = de.shape[1]
    h = rec_t[n_steps] - rec_t[0]
    if n_steps >= 2:
        j = 1
        best = 1e300
        for jj in range(1, n_steps):
            d = abs((rec_t[jj] - rec_t[0]) / h - GAMMA)
            if d < best:
                best = d
                j = jj
        th = (rec_t[j] - rec_t[0]) / h
    else:
        j = -1
        th = -prev_dt / h
    for i in range(n):
        Ef = rec_E[n_steps, i]
        Sf = rec_S[n_steps, i]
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
        de[0, i] = 0.0
        de[1, i] = min(max(e1, 0.0), Ef)
        de[2, i] = Ef
        sigma[0, i] = S0
        sigma[1, i] = S0 + min(max(s1, 0.0), Sf - S0)
        sigma[2, i] = Sf


class ExplicitBulk(BulkState):
    """The bulk advanced by the explicit scheme (``[run] scheme =
    "explicit"``): :func:`bulk_chunk`'s Strang steps at the CFL step, with
    its step scratch ``w``; ``substeps`` hydro steps make one sphere step
    (:meth:`step`)."""

    name = "explicit"
    CHUNK = 50      # steps per kernel call of advance()

    def __init__(self, q, x_f, s, model, piston_table=None, substeps=1):
        super().__init__(q, x_f, s, model, piston_table)
        n = self.n
        self.w = np.zeros((N_W, row_length(n + 1)))
        self.rec = np.zeros((N_REC, self.CHUNK + 1, 1))
        self.substeps = int(substeps)
        self.sphere_rec = np.zeros((N_REC, self.substeps + 1, row_length(n)))
        self.prev = np.zeros((3, n))

    @classmethod
    def for_run(cls, q, x_f, s, model, piston_table, cfg):
        """The bulk of a run of config ``cfg`` (its sphere substeps)."""
        return cls(q, x_f, s, model, piston_table, substeps=int(cfg.spheres.substeps))

    def advance(self, t_stop, max_steps=10 ** 9):
        """Advance to ``t_stop`` (s) or by ``max_steps``; returns steps taken."""
        n = 0
        while self.t < t_stop and n < max_steps:
            rec = self.rec if max_steps - n >= self.CHUNK else np.zeros((N_REC, max_steps - n + 1, 1))
            t, k = bulk_chunk(self.q, self.x_f, self.t, float(t_stop), self.s, self.piston_table, self.model.m,
                              self.w, self.acc, rec)
            self.t = t
            self.steps += k
            n += k
            self.check()
        return n

    def step(self, t_stop):
        """``substeps`` Strang steps (fewer to land on ``t_stop``), recorded:
        their :class:`~meso_ddt.transient.bulk.StageRecord` (rho_s at the
        stage is not produced: NaN), or None if no step was taken."""
        t0 = self.t
        rs0 = self.rho_s
        rec = self.sphere_rec
        t, m = bulk_chunk(self.q, self.x_f, t0, float(t_stop), self.s, self.piston_table, self.model.m, self.w,
                          self.acc, rec)
        self.t = t
        self.steps += m
        self.check()
        if m == 0:
            return None
        n = self.n
        de = np.empty((3, n))
        sigma = np.empty((3, n))
        stage_values(rec, m, self.prev, de, sigma)
        self.prev[0, 0] = rec[REC_T, m, 0] - rec[REC_T, m - 1, 0]
        self.prev[1] = rec[REC_E, m, :n] - rec[REC_E, m - 1, :n]
        self.prev[2] = rec[REC_S, m, :n] - rec[REC_S, m - 1, :n]
        rho_s = np.full((3, n), np.nan)
        rho_s[0] = rs0
        rho_s[2] = self.rho_s
        return StageRecord(t0, t, de, sigma, rho_s, self.thermal_energy())

    def check(self):
        """Raise :class:`SolverFailure` if a source step's Newton failed."""
        if self.acc[ACC_NEWTON_FAIL] > 0:
            raise SolverFailure(
                f"compaction source step: Newton did not converge in cell {int(self.acc[ACC_FAIL_CELL])} "
                f"at t = {self.acc[ACC_FAIL_TIME]:.6e} s, step {self.steps} "
                f"({int(self.acc[ACC_NEWTON_FAIL])} cell updates failed)")



def warm_bulk(model, cls=ExplicitBulk) -> BulkState:
    """A tiny bed at rest (8 cells, piston at 10 m/s) to compile kernels on."""
    p = model.params
    n = 8
    rho0 = p.rho_s0 * p.phi0
    return cls.of(np.full(n, 1.0 / rho0), np.zeros(n), np.zeros(n), np.full(n, p.phi0), np.full(n, p.phi0),
                  np.linspace(0.0, 1e-4, n + 1), model, dm=rho0 * 1e-4 / n, mu_c=p.mu_c,
                  mu_tilde=p.mu_tilde, u_p=10.0)


def warm(model) -> None:
    """Compile (or load) the bulk kernels for a model: a few steps of a
    tiny bed."""
    warm_bulk(model).advance(1e-9, 2)
