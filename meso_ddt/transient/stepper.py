"""Time stepping of the bulk equations (Eqs. 1-3) in the Lagrangian mass
coordinate (DESIGN 3): the Strang step and the chunk kernel.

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
ends the chunk; :meth:`Bulk.check` turns it into a :class:`SolverFailure`.
"""
from __future__ import annotations

import numpy as np

from .._numba import njit
from .hydro import cell_state, hydro_step
from . import state as st
from .relaxation import source_step
from .state import row_length
from .state import (ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_NEWTON_FAIL, DE_STEP, E_DISS, N_ACC, N_Q, N_REC, N_S,
                    N_W, PHI, REC_E, REC_S, REC_T, S_CFL, S_COMPACTION, S_DM, S_DRIVE, S_EQUILIBRIUM,
                    S_LIMITER, S_MU_C, S_MU_TILDE, S_NEWTON_MAXIT, S_ORDER, S_P_Y, S_T_RAMP, S_U_P,
                    S_U_WALL, SIGMA, W_ITERS, W_P, W_RS, W_Z)


class SolverFailure(RuntimeError):
    """A solver could not go on (Newton failed); the run stops."""


@njit(cache=True, inline="always")
def strang_step(q, xf, t, dt, s, tab, m, w, acc):
    """One Strang step S(dt/2) H(dt) S(dt/2) from t (s); ``q[DE_STEP]``
    receives the Eq. 5 dissipation of both source halves (J/kg)."""
    N = xf.shape[0] - 1
    de = q[DE_STEP, :N]
    for i in range(N):
        de[i] = 0.0
    iters = w[W_ITERS, :N]
    # one call site of source_step for both halves: it is inlined (Numba
    # IR) with its parallel loops, and each inlined copy is compiled again
    for k in range(3):
        if k == 1:
            hydro_step(q, xf, t, dt, s, tab, m, w, acc)
        elif s[S_COMPACTION] != 0.0:
            source_step(q, 0.5 * dt, t, m, s, iters, acc)


@njit(cache=True, parallel=True)
def bulk_chunk(q, xf, t, t_stop, s, tab, m, w, acc, rec):
    """Up to ``rec.shape[1] - 1`` Strang steps from ``t`` (s), stopping at
    ``t_stop`` (the last step cut to land on it) or after a Newton failure;
    ``tab``: the piston drive's table (drive codes 0-3 of
    :func:`~meso_ddt.transient.boundaries.piston_velocity`).

    When ``rec`` has room for every cell (the spheres' chunks), after step
    ``j`` (1-based) ``rec[REC_T, j, 0]`` is the time, ``rec[REC_E, j, i]`` the dissipation since the chunk start
    (J/kg) and ``rec[REC_S, j, i]`` the cell's ``sigma``, which grows by
    Eq. 12, ``dsigma = rho_s de / P_Y`` with ``rho_s`` the mean over the
    step; row 0 is the start. Returns (t, steps taken)."""
    N = xf.shape[0] - 1
    k = rec.shape[1] - 1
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
    while t < t_stop and steps < k:
        zmax = cell_state(Vq, phi, m, P, Z)
        dt = s[S_CFL] * s[S_DM] / zmax
        last = False
        if t + dt >= t_stop:
            dt = t_stop - t
            last = True
        if record:
            for i in range(N):
                rs_old[i] = 1.0 / (phi[i] * Vq[i])
        strang_step(q, xf, t, dt, s, tab, m, w, acc)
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


# ----------------------------------------------------------------------
def make_settings(dm, mu_c, mu_tilde, cfl=0.8, order=2, limiter=1, drive=0, u_p=0.0, t_ramp=2e-6,
                  u_wall=0.0, equilibrium=True, compaction=True, P_Y=1.11e9, newton_maxit=50) -> np.ndarray:
    """The settings vector ``s`` (:mod:`~meso_ddt.transient.state`), SI units."""
    s = np.zeros(N_S)
    s[S_DM], s[S_CFL], s[S_ORDER], s[S_LIMITER] = dm, cfl, order, limiter
    s[S_DRIVE], s[S_U_P], s[S_T_RAMP], s[S_U_WALL] = drive, u_p, t_ramp, u_wall
    s[S_MU_C], s[S_MU_TILDE] = mu_c, mu_tilde
    s[S_EQUILIBRIUM], s[S_COMPACTION] = float(bool(equilibrium)), float(bool(compaction))
    s[S_P_Y], s[S_NEWTON_MAXIT] = P_Y, newton_maxit
    return s


class Bulk:
    """Bulk state of a tube run (``q``, faces ``x_f``), its settings ``s``,
    the drive table ``tab``, the model (:class:`meso_ddt.model.Model`) and
    the accounts ``acc``; :meth:`advance` calls :func:`bulk_chunk`.

    Rows of ``q`` read as attributes (``b.V``, ``b.phi``, ``b.e_diss``, ...,
    views of the first ``b.n`` entries; the rows are padded,
    :func:`~meso_ddt.transient.state.row_length`); ``b.t`` (s) and
    ``b.steps`` count the run."""

    scheme = "explicit"
    CHUNK = 50      # steps per kernel call of advance()

    def __init__(self, q, x_f, s, model, tab=None):
        self.x_f = np.ascontiguousarray(x_f, dtype=np.float64)
        n = self.x_f.size - 1
        self.q = np.zeros((N_Q, row_length(n)))
        self.q[:, :n] = q
        self.s = np.ascontiguousarray(s, dtype=np.float64)
        self.tab = np.zeros((2, 2)) if tab is None else np.ascontiguousarray(tab, dtype=np.float64)
        self.model = model
        self.n = n
        self.w = np.zeros((N_W, row_length(n + 1)))
        self.acc = np.zeros(N_ACC)
        self.acc[ACC_FAIL_CELL] = -1.0
        self.rec = np.zeros((N_REC, self.CHUNK + 1, 1))
        self.t = 0.0
        self.steps = 0

    @classmethod
    def of(cls, V, u, E, phi, phi_tilde, x_faces, model, sigma=0.0, tab=None, **settings):
        """A Bulk from its fields (arrays, SI) and :func:`make_settings` keywords."""
        n = np.size(V)
        q = np.zeros((N_Q, n))
        for row, a in ((st.V, V), (st.U, u), (st.E, E), (st.PHI, phi), (st.PHI_TILDE, phi_tilde),
                       (st.SIGMA, sigma)):
            q[row] = a
        return cls(q, x_faces, make_settings(**settings), model, tab)

    def __getattr__(self, name):
        row = ROWS.get(name)
        if row is None or name.startswith("__"):
            raise AttributeError(name)
        return self.__dict__["q"][row, : self.__dict__["n"]]

    @property
    def dm(self):
        return float(self.s[S_DM])

    def advance(self, t_stop, max_steps=10 ** 9):
        """Advance to ``t_stop`` (s) or by ``max_steps``; returns steps taken."""
        n = 0
        while self.t < t_stop and n < max_steps:
            rec = self.rec if max_steps - n >= self.CHUNK else np.zeros((N_REC, max_steps - n + 1, 1))
            t, k = bulk_chunk(self.q, self.x_f, self.t, float(t_stop), self.s, self.tab, self.model.m,
                              self.w, self.acc, rec)
            self.t = t
            self.steps += k
            n += k
            self.check()
        return n

    def check(self):
        """Raise :class:`SolverFailure` if a source step's Newton failed."""
        if self.acc[ACC_NEWTON_FAIL] > 0:
            raise SolverFailure(
                f"compaction source step: Newton did not converge in cell {int(self.acc[ACC_FAIL_CELL])} "
                f"at t = {self.acc[ACC_FAIL_TIME]:.6e} s, step {self.steps} "
                f"({int(self.acc[ACC_NEWTON_FAIL])} cell updates failed)")

    # diagnostics -------------------------------------------------------
    @property
    def x(self):
        """Cell-centre positions (m)."""
        return 0.5 * (self.x_f[:-1] + self.x_f[1:])

    @property
    def rho(self):
        return 1.0 / self.V

    @property
    def rho_s(self):
        return 1.0 / (self.phi * self.V)

    def P_s(self):
        """Solid pressure per cell (Pa)."""
        return self.model.P_s(self.rho_s)

    def e_cold(self):
        """Cold energy per cell (J/kg)."""
        return self.model.e_cold(self.rho_s)

    def momentum(self):
        """Total momentum per unit area (Pa s)."""
        return float(np.sum(self.u) * self.dm)

    def energy(self):
        """Total energy per unit area (J m-2)."""
        return float(np.sum(self.E) * self.dm)


ROWS = {"V": st.V, "u": st.U, "E": st.E, "phi": st.PHI, "phi_tilde": st.PHI_TILDE, "sigma": st.SIGMA,
        "e_diss": st.E_DISS, "e_num": st.E_NUM, "de_step": st.DE_STEP}


def warm_bulk(model) -> Bulk:
    """A tiny bed at rest (8 cells, piston at 10 m/s) to compile kernels on."""
    p = model.params
    n = 8
    rho0 = p.rho_s0 * p.phi0
    return Bulk.of(np.full(n, 1.0 / rho0), np.zeros(n), np.zeros(n), np.full(n, p.phi0), np.full(n, p.phi0),
                   np.linspace(0.0, 1e-4, n + 1), model, dm=rho0 * 1e-4 / n, mu_c=p.mu_c,
                   mu_tilde=p.mu_tilde, u_p=10.0)


def warm(model) -> None:
    """Compile (or load) the bulk kernels for a model: a few steps of a
    tiny bed."""
    warm_bulk(model).advance(1e-9, 2)
