"""Hot-spot spheres carried by every Lagrangian cell of the tube (issue 4,
DESIGN 1.4-1.6, 3).

Each cell ``i`` carries a sphere of ``N`` radial cells (``T_hat``,
``lam_hat``) and its own ``sigma = (r_c/r_o)^3``. The bulk is advanced by
the Strang-split hydro/source step of :mod:`~meso_ddt.transient.stepper`;
every ``k`` hydro steps (a *chunk*) the spheres take one TR-BDF2 step of
the chunk's length ``h`` with the kernel pieces the steady solver uses
(:func:`meso_ddt.sphere.trbdf2_step`, :func:`meso_ddt.sphere.deposit`):

* the Eq. 5 dissipation of the chunk (both Strang half steps of every hydro
  step, DESIGN 3) is deposited localized inside ``r <= r_c`` (Eq. 21),
  integrated exactly while ``r_c`` grows;
* Eq. 12: ``dsigma = rho_s de_s / P_Y`` per hydro step, with the actual
  ``rho_s`` (mean over the step);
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

Cells are skipped (``state`` 0) until their cumulative dissipation exceeds
``skip_e`` (J/kg): such a sphere is uniform and unforced, so the little it
receives is added uniformly (it stays uniform). A sphere that ignites
(volume-averaged ``lam >= 0.5`` or ``T_hat > T_cut``, DESIGN 1.6) is frozen
(``state`` 2): it still receives its deposits uniformly, so the energy
identity holds in every cell throughout a run.

Threads take blocks of ``BLOCK`` cells in a strided pattern (thread ``j``
of ``m`` takes blocks ``j, j + m, ...``): the wave concentrates the work in
one stretch of cells, and whole blocks keep threads off each other's cache
lines.
All kernels take arrays and floats only.
"""
from __future__ import annotations

import time

import numpy as np
from numba import get_num_threads

from .._numba import njit, prange

from ..material import B, e_cold, rho_s_of
from ..sphere import (C_STAGE, FAST, GAMMA, N_WORK, _quad_interp, factor_conduction, step_deposits,
                      trbdf2_step_f, value_range, within_bounds)
from .stepper import cell_state, strang_scratch, strang_step

# sphere states
S_SKIP, S_ACTIVE, S_IGNITED = 0, 1, 2
# per-cell diagnostics columns (diag[:, j])
D_TPEAK, D_TPEAK_TIME, D_TMAX, D_TAVG, D_LAVG, D_SRATE, D_T_IGN, D_NEWTON, D_ENUM = range(9)
N_DIAG = 9
BLOCK = 8          # cells per thread work unit


# ----------------------------------------------------------------------
@njit(cache=True)
def hydro_chunk(V, u, E, phi, pt, xf, e_diss, e_num, de_step, acc, t, t_stop, k,
                dm, cfl, order, limiter, drive, u_p, t_ramp, t_tab, u_tab, u_wall,
                m, mu_c, mu_t, equilibrium, compaction, P_Y, rec_t, rec_E, rec_S, sig):
    """Up to ``k`` Strang steps S(dt/2) H(dt) S(dt/2) (as
    :func:`~meso_ddt.transient.stepper.advance`) from ``t``, stopping at
    ``t_stop``. Records after step ``j`` (1-based) the time ``rec_t[j]``, the
    dissipation since the chunk start ``rec_E[j, i]`` (J/kg) and ``sigma``
    ``rec_S[j, i]``; row 0 is the start. ``sig`` is advanced by Eq. 12.
    Returns (t, steps taken)."""
    N = V.shape[0]
    P, Z, dP, du, Pf, uf, iters = strang_scratch(N)
    rs_old = np.empty(N)
    rec_t[0] = t
    for i in range(N):
        rec_E[0, i] = 0.0
        rec_S[0, i] = sig[i]
    steps = 0
    while t < t_stop and steps < k:
        zmax = cell_state(V, phi, m, P, Z)
        dt = cfl * dm / zmax
        last = False
        if t + dt >= t_stop:
            dt = t_stop - t
            last = True
        for i in range(N):
            rs_old[i] = 1.0 / (phi[i] * V[i])
        strang_step(V, u, E, phi, pt, xf, e_num, de_step, acc, t, dt, dm, order, limiter, drive,
                    u_p, t_ramp, t_tab, u_tab, u_wall, m, mu_c, mu_t, equilibrium, compaction,
                    P, Z, dP, du, Pf, uf, iters)
        t = t_stop if last else t + dt
        steps += 1
        rec_t[steps] = t
        for i in range(N):
            d = de_step[i]
            e_diss[i] += d
            rs = 0.5 * (rs_old[i] + 1.0 / (phi[i] * V[i]))
            sig[i] += rs * d / P_Y
            rec_E[steps, i] = rec_E[steps - 1, i] + d
            rec_S[steps, i] = sig[i]
    return t, steps


@njit(cache=True)
def thermal_energy(V, u, E, phi, pt, m, out):
    """Bulk thermal energy e_th = E - u^2/2 - e_cold - B (J/kg) per cell."""
    for i in range(V.shape[0]):
        out[i] = E[i] - 0.5 * u[i] * u[i] - e_cold(m, rho_s_of(phi[i], V[i])) - B(m, phi[i], pt[i])


@njit(cache=True)
def _quad_at(x1, y1, x2, y2, x):
    """Quadratic through (0, 0), (x1, y1), (x2, y2), evaluated at x."""
    return y1 * x * (x - x2) / (x1 * (x1 - x2)) + y2 * x * (x - x1) / (x2 * (x2 - x1))


@njit(cache=True)
def stage_values(rec_t, rec_E, rec_S, m, prev_dt, prev_dE, prev_dS, dE1, dE, sig0, sig1, sig2):
    """Dissipation and sigma at the TR-BDF2 stage t + GAMMA h of a chunk of
    ``m`` hydro steps (see the module docstring); clipped to the chunk's
    range (both are monotone in time)."""
    n = rec_E.shape[1]
    h = rec_t[m] - rec_t[0]
    if m >= 2:
        j = 1
        best = 1e300
        for jj in range(1, m):
            d = abs((rec_t[jj] - rec_t[0]) / h - GAMMA)
            if d < best:
                best = d
                j = jj
        th = (rec_t[j] - rec_t[0]) / h
    else:
        j = -1
        th = -prev_dt / h
    for i in range(n):
        Ef = rec_E[m, i]
        Sf = rec_S[m, i]
        S0 = rec_S[0, i]
        if j > 0:
            Ej = rec_E[j, i]
            Sj = rec_S[j, i] - S0
        else:
            Ej = -prev_dE[i]
            Sj = -prev_dS[i]
        if j < 0 and prev_dt <= 0.0:
            e1 = GAMMA * Ef
            s1 = GAMMA * (Sf - S0)
        else:
            e1 = _quad_at(th, Ej, 1.0, Ef, GAMMA)
            s1 = _quad_at(th, Sj, 1.0, Sf - S0, GAMMA)
        dE[i] = Ef
        dE1[i] = min(max(e1, 0.0), Ef)
        sig0[i] = S0
        sig2[i] = Sf
        sig1[i] = S0 + min(max(s1, 0.0), Sf - S0)


@njit(cache=True, fastmath=FAST)
def _step_track(T, lam, h, sh, dE1, dE, sig0, sig1, sig2, a, b, w, L, U, cf, im, qf, c_v, qc, z, T_a,
                T_cut, maxit, tol, wk, bufs, t0, peak, out):
    """One TR-BDF2 step of one sphere over ``[t0, t0 + h]`` in place (the
    stage pieces of :func:`meso_ddt.sphere.step_one_sphere`), after a
    uniform shift ``sh`` (K), adaptive where Newton fails (a thermal
    runaway inside the step): the rest of the step is halved (down to
    h / 2^50) and grown again after successes, with the dissipation and
    sigma interpolated quadratically through the three given points. Stops
    early once the sphere ignites (z != 0 and ``T_hat > T_cut`` or
    volume-averaged ``lam >= 0.5``, DESIGN 1.6).

    Tracks the peak centre temperature ``peak[0]`` (K) at ``peak[1]`` (s)
    from the quadratic through the centre values at t, t + GAMMA h', t + h'
    of every (sub-)step. ``out`` receives [Newton iterations, fraction of
    the step done (1, or less where it ignited), ignited flag, max T_hat,
    volume-averaged T_hat, volume-averaged lam_hat]. ``cf, im, qf``: the
    factors of ``I - C_STAGE h A`` (shared by all cells of a chunk;
    sub-steps factor their own into ``wk[12:15]``). Returns False if the
    step failed (the run then stops; ``T``, ``lam`` hold where it got)."""
    N = T.shape[0]
    dep1 = bufs[0]
    dep2 = bufs[1]
    dept = bufs[2]
    Tn = bufs[3]
    Ln = bufs[4]
    ta = 0.0
    la = 0.0
    for i in range(N):
        T[i] += sh
    t_lo, t_hi = value_range(T)
    pk = peak[0]
    pkt = peak[1]
    total = 0
    th0 = 0.0
    dth = 1.0
    ignited = False
    while th0 < 1.0:
        th1 = min(th0 + dth, 1.0)
        if 1.0 - th1 < 1e-12:
            th1 = 1.0
        thg = th0 + GAMMA * (th1 - th0)
        if th0 == 0.0 and th1 == 1.0:
            E0, Eg, Ef = 0.0, dE1, dE
            s0, sg, sf = sig0, sig1, sig2
        else:
            E0 = _quad_interp(th0, 0.0, dE1, dE)
            Eg = _quad_interp(thg, 0.0, dE1, dE)
            Ef = _quad_interp(th1, 0.0, dE1, dE)
            s0 = _quad_interp(th0, sig0, sig1, sig2)
            sg = _quad_interp(thg, sig0, sig1, sig2)
            sf = _quad_interp(th1, sig0, sig1, sig2)
        d_lo, d_hi = step_deposits(Eg - E0, Ef - E0, s0, sg, sf, a, b, c_v, dep1, dep2, dept)
        hs = (th1 - th0) * h
        if th0 == 0.0 and th1 == 1.0:
            it = trbdf2_step_f(T, lam, hs, dep1, dept, L, U, cf, im, qf, qc, z, T_a, Tn, Ln, wk, maxit, tol)
        else:
            factor_conduction(C_STAGE * hs, L, U, wk[12], wk[13], wk[14])
            it = trbdf2_step_f(T, lam, hs, dep1, dept, L, U, wk[12], wk[13], wk[14], qc, z, T_a, Tn, Ln, wk,
                               maxit, tol)
        if it < 0 or not within_bounds(t_lo, t_hi, Tn, d_lo, d_hi, z):
            dth = 0.5 * (th1 - th0)
            if dth < 1.0 / 1125899906842624.0:        # 2^-50
                return False
            continue
        total += it
        # centre peak: quadratic through (0, T0), (GAMMA, T*), (1, T1)
        v0 = T[0]
        vg = wk[6, 0]
        v1 = Tn[0]
        if v1 > pk:
            pk = v1
            pkt = t0 + th1 * h
        e1 = vg - v0
        e2 = v1 - v0
        B = (e1 - GAMMA * e2) / (GAMMA * GAMMA - GAMMA)
        A = e2 - B
        if B < 0.0:
            th = -A / (2.0 * B)
            if 0.0 < th < 1.0:
                p = v0 + A * th + B * th * th
                if p > pk:
                    pk = p
                    pkt = t0 + (th0 + th * (th1 - th0)) * h
        ta = 0.0
        la = 0.0
        for i in range(N):
            T[i] = Tn[i]
            lam[i] = Ln[i]
            ta += w[i] * Tn[i]
            la += w[i] * Ln[i]
        t_lo, t_hi = value_range(T)
        th0 = th1
        if z != 0.0 and (t_hi > T_cut or la >= 0.5):
            ignited = True
            break
        dth = min(2.0 * dth, 1.0)
    peak[0] = pk
    peak[1] = pkt
    out[0] = total
    out[1] = th0
    out[2] = 1.0 if ignited else 0.0
    out[3] = t_hi
    out[4] = ta
    out[5] = la
    return True


@njit(cache=True, fastmath=FAST)
def _bookkeeping(c0, c1, T, state, e_loc, e_got, e_th, h, t0, dE, sig2, c_v, qc, T0, skip_e, w_sum,
                 diag, fail, d_num, active):
    """Cells ``c0..c1-1``: the energy accounts of the chunk (see
    :func:`sphere_chunk`) and activation of skipped cells. Skipped and
    ignited (frozen) cells take their whole deposit uniformly (a uniform
    shift moves the max and the average by the same amount; a skipped
    sphere is uniform, lam = 0); the cells to step are listed in
    ``active[:m]`` (returned ``m``), their uniform deposit (J/kg) in
    ``d_num``."""
    N = T.shape[1]
    m = 0
    for c in range(c0, c1):
        fail[c] = 0
        d_loc = dE[c]
        # the sphere's energy now, c_v (T_avg - T0) - q lam_avg, from the
        # averages measured at the end of the last chunk (so that round-off
        # of the sphere steps cannot accumulate)
        es = c_v * (diag[c, D_TAVG] - qc * diag[c, D_LAVG] - T0)
        d_num[c] = e_th[c] - es - d_loc
        e_loc[c] += d_loc
        e_got[c] = e_th[c]
        diag[c, D_ENUM] += d_num[c]
        diag[c, D_SRATE] = d_loc / h / min(sig2[c], 1.0) if h > 0.0 else 0.0
        if state[c] == S_SKIP and e_loc[c] > skip_e:
            state[c] = S_ACTIVE
        if state[c] == S_ACTIVE:
            active[m] = c
            m += 1
            continue
        sh = (d_loc + d_num[c]) / c_v
        Tc = T[c]
        for i in range(N):
            Tc[i] += sh
        if state[c] == S_SKIP:
            diag[c, D_TMAX] = Tc[0]
            diag[c, D_TAVG] = Tc[0] * w_sum
            if Tc[0] > diag[c, D_TPEAK]:
                diag[c, D_TPEAK] = Tc[0]
                diag[c, D_TPEAK_TIME] = t0 + h
        else:
            diag[c, D_TMAX] += sh
            diag[c, D_TAVG] += sh * w_sum
    return m


@njit(cache=True, fastmath=FAST)
def _active_cell(c, T, lam, state, h, t0, dE1, dE, d_num, sig0, sig1, sig2, a, b, w, w_sum, L, U, cf,
                 im, qf, c_v, qc, z, T_a, T_cut, maxit, tol, diag, fail, wk, bufs, peak, res):
    """The sphere step of an active cell ``c`` over the chunk (see
    :func:`sphere_chunk`)."""
    N = T.shape[1]
    Tc = T[c]
    d_loc = dE[c]
    peak[0] = diag[c, D_TPEAK]
    peak[1] = diag[c, D_TPEAK_TIME]
    ok = _step_track(Tc, lam[c], h, d_num[c] / c_v, dE1[c], d_loc, sig0[c], sig1[c], sig2[c], a, b, w,
                     L, U, cf, im, qf, c_v, qc, z, T_a, T_cut, maxit, tol, wk, bufs, t0, peak, res)
    if not ok:
        fail[c] = 1
        return
    diag[c, D_NEWTON] += res[0]
    diag[c, D_TPEAK] = peak[0]
    diag[c, D_TPEAK_TIME] = peak[1]
    diag[c, D_TMAX] = res[3]
    diag[c, D_TAVG] = res[4]
    diag[c, D_LAVG] = res[5]
    if res[2] != 0.0:
        # ignited inside the step: frozen from there; the rest of the
        # step's dissipation goes in uniformly (energy identity)
        state[c] = S_IGNITED
        diag[c, D_T_IGN] = t0 + res[1] * h
        sh = (d_loc - _quad_interp(res[1], 0.0, dE1[c], d_loc)) / c_v
        for i in range(N):
            Tc[i] += sh
        diag[c, D_TMAX] += sh
        diag[c, D_TAVG] += sh * w_sum


@njit(cache=True, parallel=True)
def sphere_chunk(T, lam, state, e_loc, e_got, e_th, h, t0, dE1, dE, sig0, sig1, sig2,
                 a, b, w, L, U, c_v, qc, z, T_a, T0, skip_e, T_cut, maxit, tol, diag, fail, n_threads):
    """Advance every cell's sphere over one chunk of length ``h`` (s) from ``t0``.

    ``e_loc``: cumulative Eq. 5 dissipation (J/kg, updated here by ``dE``);
    ``e_got``: bulk thermal energy at the last chunk end (J/kg); ``e_th``:
    bulk thermal energy now. The localized deposit is ``dE``; the rest of
    ``e_th`` minus the sphere's energy is deposited uniformly (the
    numerical dissipation of the hydro step, plus the round-off of the
    previous sphere step; summed in ``diag[:, D_ENUM]``). ``state``: 0
    skipped, 1 active, 2 ignited (frozen). ``diag`` per cell: see ``D_*``.
    ``fail[c] = 1`` where the step failed. Threads take blocks of
    ``BLOCK`` cells round-robin.
    """
    n, N = T.shape
    cf = np.empty(N)
    im = np.empty(N)
    qf = np.empty(N)
    factor_conduction(C_STAGE * h, L, U, cf, im, qf)
    w_sum = 0.0
    for i in range(N):
        w_sum += w[i]
    d_num = np.empty(n)
    for th in prange(n_threads):
        wk = np.empty((N_WORK, N))
        bufs = np.empty((5, N))
        peak = np.empty(2)
        res = np.empty(6)
        active = np.empty(BLOCK, dtype=np.int64)
        for blk in range(th, (n + BLOCK - 1) // BLOCK, n_threads):
            c0 = blk * BLOCK
            m = _bookkeeping(c0, min(n, c0 + BLOCK), T, state, e_loc, e_got, e_th, h, t0, dE, sig2, c_v,
                             qc, T0, skip_e, w_sum, diag, fail, d_num, active)
            for j in range(m):
                _active_cell(active[j], T, lam, state, h, t0, dE1, dE, d_num, sig0, sig1, sig2, a, b, w,
                             w_sum, L, U, cf, im, qf, c_v, qc, z, T_a, T_cut, maxit, tol, diag, fail,
                             wk, bufs, peak, res)


# ----------------------------------------------------------------------
class Spheres:
    """The spheres of all cells and the chunk bookkeeping (arrays only;
    :mod:`~meso_ddt.transient.run` drives it)."""

    def __init__(self, n_cells, grid, params, sigma0, inert=False, skip=True, skip_e=1e-3,
                 T_cut=1500.0, k=1, maxit=25, tol=1e-10):
        N = grid.N
        p = params
        self.grid = grid
        self.N = N
        self.n = n_cells
        self.T = np.full((n_cells, N), float(p.T0))
        self.lam = np.zeros((n_cells, N))
        self.state = np.full(n_cells, S_SKIP if skip else S_ACTIVE, dtype=np.int64)
        self.sig = np.full(n_cells, float(sigma0))
        self.e_loc = np.zeros(n_cells)
        self.e_got = np.zeros(n_cells)
        self.e_th = np.zeros(n_cells)
        self.diag = np.zeros((n_cells, N_DIAG))
        self.diag[:, D_TPEAK] = p.T0
        self.diag[:, D_TMAX] = p.T0
        self.diag[:, D_TAVG] = p.T0
        self.diag[:, D_T_IGN] = np.nan
        self.fail = np.zeros(n_cells, dtype=np.int64)
        self.c_v, self.qc, self.T_a, self.T0 = float(p.c_v), float(p.q / p.c_v), float(p.T_a), float(p.T0)
        self.z = 0.0 if inert else float(p.z)
        self.P_Y = float(p.P_Y)
        self.skip_e = float(skip_e) if skip else -1.0
        self.T_cut = float(T_cut)
        self.k = int(k)
        self.maxit, self.tol = int(maxit), float(tol)
        self.rec_t = np.zeros(self.k + 1)
        self.rec_E = np.zeros((self.k + 1, n_cells))
        self.rec_S = np.zeros((self.k + 1, n_cells))
        self.prev_dt = 0.0
        self.prev_dE = np.zeros(n_cells)
        self.prev_dS = np.zeros(n_cells)
        self.bufs = [np.zeros(n_cells) for _ in range(5)]
        self.n_threads = get_num_threads()
        self.chunks = 0
        self.node_updates = 0
        self.kernel_time = 0.0      # wall time (s) inside sphere_chunk

    def advance_chunk(self, b, t_stop):
        """k hydro steps of the Bulk ``b`` (or fewer, to land on t_stop) and
        one sphere step over them. Returns the hydro steps taken."""
        t0 = b.t
        t, m = hydro_chunk(b.V, b.u, b.E, b.phi, b.phi_tilde, b.x_f, b.e_diss, b.e_num, b.de_step, b.acc,
                           b.t, float(t_stop), self.k, b.dm, b.cfl, b.order, b.limiter, b.drive, b.u_p,
                           b.t_ramp, b.t_tab, b.u_tab, b.u_wall, b.model.m, b.mu_c, b.mu_tilde,
                           b.equilibrium, b.compaction, self.P_Y, self.rec_t, self.rec_E, self.rec_S,
                           self.sig)
        b.t = t
        b.steps += m
        if m == 0:
            return 0
        dE1, dE, s0, s1, s2 = self.bufs
        stage_values(self.rec_t, self.rec_E, self.rec_S, m, self.prev_dt, self.prev_dE, self.prev_dS,
                     dE1, dE, s0, s1, s2)
        self.prev_dt = self.rec_t[m] - self.rec_t[m - 1]
        self.prev_dE[:] = self.rec_E[m] - self.rec_E[m - 1]
        self.prev_dS[:] = self.rec_S[m] - self.rec_S[m - 1]
        thermal_energy(b.V, b.u, b.E, b.phi, b.phi_tilde, b.model.m, self.e_th)
        g = self.grid
        h = t - t0
        self.node_updates += int(np.count_nonzero(self.state == S_ACTIVE)) * self.N
        tk = time.perf_counter()
        sphere_chunk(self.T, self.lam, self.state, self.e_loc, self.e_got, self.e_th, h, t0,
                     dE1, dE, s0, s1, s2, g.a, g.b, g.w, g.L, g.U, self.c_v, self.qc, self.z, self.T_a,
                     self.T0, self.skip_e, self.T_cut, self.maxit, self.tol, self.diag, self.fail,
                     self.n_threads)
        self.kernel_time += time.perf_counter() - tk
        self.chunks += 1
        if self.fail.any():
            c = int(np.flatnonzero(self.fail)[0])
            raise RuntimeError(f"hot-spot sphere step failed (Newton, sub-steps down to h/2^50) in cell {c} "
                               f"at t = {t:.6e} s, h = {h:.3e} s")
        return m

    # diagnostics -------------------------------------------------------
    def sphere_energy(self):
        """c_v (T_avg - T0) - q lam_avg (J/kg) per cell."""
        w = self.grid.w
        return self.c_v * (self.T @ w - self.T0) - self.qc * self.c_v * (self.lam @ w)

    @property
    def r_c(self):
        return self.grid.r_o * np.cbrt(np.minimum(self.sig, 1.0))
