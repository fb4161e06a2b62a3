"""Array-at-a-time kernels of the bulk step against their cell-by-cell
definitions, bit for bit: relaxation.relax_all (passes over blocks, threads)
against relaxation.relax_cell per cell, and stepper.hydro_step against the
former cell-by-cell hydro loop (kept here as the reference)."""
import math

import numpy as np
import pytest

from meso_ddt._numba import njit
from meso_ddt.material import e_cold, rho_s_of, solid_state_of
from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.transient.boundaries import piston_face, piston_velocity, wall_face
from meso_ddt.transient.muscl import limited_slope
from meso_ddt.transient import state as S
from meso_ddt.transient.hydro import cell_state, hydro_step
from meso_ddt.transient.relaxation import BLOCK, relax_all, relax_cell
from meso_ddt.transient.riemann import acoustic_flux
from meso_ddt.transient.state import make_settings

P = Params(solid="murnaghan")
MODEL = Model(P)
M = MODEL.m


def _states(n, seed=1):
    """Cells at rest (phi0, at rest: skipped), cells on and off the
    equilibrium manifold over the whole compaction range, and rho_s from
    1 to 1.04 rho_s0 -- a mix that has one-iteration cells, cells needing
    more Newton iterations and skipped cells in the same blocks."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(P.phi0, 0.97, n)
    f = MODEL.f(phi)
    # on the manifold, below it (equilibrium branch) and above it (psi below
    # its equilibrium value, down to psi = 0 and slightly below)
    pt = np.where(rng.random(n) < 0.3, f, f + rng.uniform(-0.5, 1.05, n) * (phi - f))
    rs = P.rho_s0 * rng.uniform(1.0, 1.04, n)
    rest = rng.random(n) < 0.15
    phi[rest] = P.phi0
    pt[rest] = P.phi0
    rs[rest] = P.rho_s0
    V = 1.0 / (phi * rs)
    return V, phi, pt


def _settings(mu_t, equilibrium):
    return make_settings(dm=1.0, mu_c=P.mu_c, mu_tilde=mu_t, equilibrium=equilibrium)


def _q(V, phi, pt, diss):
    q = np.zeros((S.N_Q, V.size))
    q[S.V], q[S.PHI], q[S.PHI_TILDE], q[S.DE_STEP] = V, phi, pt, diss
    return q


def _per_cell(V, phi, pt, h, m, mu_t, equilibrium):
    out = [np.empty_like(phi), np.empty_like(phi), np.empty_like(phi), np.empty(phi.size, np.int64)]
    s = _settings(mu_t, equilibrium)
    for i in range(phi.size):
        p2, q2, d, it, ok = relax_cell(V[i], phi[i], pt[i], h, m, s)
        out[0][i], out[1][i], out[2][i], out[3][i] = p2, q2, d, it if ok else -1
    return out


@pytest.mark.parametrize("n", [1, BLOCK - 1, 3 * BLOCK + 5, 2000])
@pytest.mark.parametrize("h", [1e-9, 3e-8, 1e-6])
@pytest.mark.parametrize("equilibrium", [True, False])
def test_relax_all_is_relax_cell(n, h, equilibrium):
    """Every cell gets exactly relax_cell's (phi, phi_tilde, dissipation,
    iterations); the totals follow. Large h makes Newton iterate and damp
    (the cells relax_all hands to relax_cell)."""
    V, phi, pt = _states(n)
    ref = _per_cell(V, phi, pt, h, M, P.mu_tilde, equilibrium)
    d0 = np.linspace(0.0, 1.0, n)
    q = _q(V, phi, pt, d0)
    iters = np.zeros(n)
    it_max, it_sum, fails, first = relax_all(q, h, M, _settings(P.mu_tilde, equilibrium), iters)
    assert np.array_equal(q[S.PHI], ref[0], equal_nan=True)
    assert np.array_equal(q[S.PHI_TILDE], ref[1], equal_nan=True)
    assert np.array_equal(q[S.DE_STEP], d0 + ref[2], equal_nan=True)
    assert np.array_equal(iters, ref[3])
    good = ref[3] >= 0
    assert fails == np.sum(~good)
    assert first == (np.flatnonzero(~good)[0] if fails else -1)
    assert it_sum == ref[3][good].sum()
    assert it_max == (ref[3][good].max() if good.any() else 0)
    if equilibrium and h == 1e-6 and n == 2000:
        assert ref[3].max() > 2          # the fallback was exercised
    if equilibrium and n >= BLOCK and h == 1e-9:     # skipped and one-iteration cells side by side
        assert np.sum(ref[3] == 0) > 0 and np.sum(ref[3] == 2) > 0


def test_relax_all_generic_exponents():
    """Exponents outside the unrolled powers (n = 8.3, q = 1.7): still
    relax_cell's result in every cell."""
    m = Model(P.replace(n_murnaghan=8.3, q_beta=1.7)).m
    V, phi, pt = _states(300, seed=3)
    ref = _per_cell(V, phi, pt, 1e-9, m, P.mu_tilde, True)
    q = _q(V, phi, pt, np.zeros(300))
    relax_all(q, 1e-9, m, _settings(P.mu_tilde, True), np.zeros(300))
    for a, b in zip((q[S.PHI], q[S.PHI_TILDE], q[S.DE_STEP]), ref):
        assert np.array_equal(a, b, equal_nan=True)


# ----------------------------------------------------------------------
# the cell-by-cell hydro step as it was before the loops were vectorized
@njit
def _cell_state_ref(V, phi, m, P, Z):
    zmax = 0.0
    for i in range(V.shape[0]):
        P_s, c2 = solid_state_of(m, rho_s_of(phi[i], V[i]))
        P[i] = phi[i] * P_s
        Z[i] = math.sqrt(c2) / V[i]
        if Z[i] > zmax:
            zmax = Z[i]
    return zmax


@njit
def _hydro_ref(V, u, E, phi, xf, t, dt, dm, order, limiter, s, tab, u_wall, m, P, Z, dP, du, Pf, uf, e_num, acc):
    N = V.shape[0]
    _cell_state_ref(V, phi, m, P, Z)
    u_pist_n = piston_velocity(t, s, tab)
    u_pist_h = piston_velocity(t + 0.5 * dt, s, tab)
    lam = dt / dm
    if order >= 2:
        for i in range(N):
            if i > 0:
                Pm, um = P[i - 1], u[i - 1]
            else:
                Pm, um = P[0], 2.0 * u_pist_n - u[0]
            if i < N - 1:
                Pp, up = P[i + 1], u[i + 1]
            else:
                Pp, up = P[N - 1], 2.0 * u_wall - u[N - 1]
            dP[i] = limited_slope(P[i] - Pm, Pp - P[i], limiter)
            du[i] = limited_slope(u[i] - um, up - u[i], limiter)
    else:
        for i in range(N):
            dP[i] = 0.0
            du[i] = 0.0
    for j in range(1, N):
        iL = j - 1
        PbL = P[iL] - 0.5 * lam * Z[iL] * Z[iL] * du[iL]
        ubL = u[iL] - 0.5 * lam * dP[iL]
        PbR = P[j] - 0.5 * lam * Z[j] * Z[j] * du[j]
        ubR = u[j] - 0.5 * lam * dP[j]
        Pf[j], uf[j] = acoustic_flux(PbL + 0.5 * dP[iL], ubL + 0.5 * du[iL], Z[iL],
                                     PbR - 0.5 * dP[j], ubR - 0.5 * du[j], Z[j])
    Pb0 = P[0] - 0.5 * lam * Z[0] * Z[0] * du[0]
    ub0 = u[0] - 0.5 * lam * dP[0]
    uf[0] = u_pist_h
    Pf[0] = piston_face(u_pist_h, Pb0 - 0.5 * dP[0], ub0 - 0.5 * du[0], Z[0])
    k = N - 1
    PbN = P[k] - 0.5 * lam * Z[k] * Z[k] * du[k]
    ubN = u[k] - 0.5 * lam * dP[k]
    uf[N] = u_wall
    Pf[N] = wall_face(u_wall, PbN + 0.5 * dP[k], ubN + 0.5 * du[k], Z[k])
    for i in range(N):
        ec_old = e_cold(m, rho_s_of(phi[i], V[i]))
        eth_old = E[i] - 0.5 * u[i] * u[i] - ec_old
        V[i] += lam * (uf[i + 1] - uf[i])
        u[i] -= lam * (Pf[i + 1] - Pf[i])
        E[i] -= lam * (Pf[i + 1] * uf[i + 1] - Pf[i] * uf[i])
        ec_new = e_cold(m, rho_s_of(phi[i], V[i]))
        e_num[i] += (E[i] - 0.5 * u[i] * u[i] - ec_new) - eth_old
    for j in range(N + 1):
        xf[j] += dt * uf[j]
    acc[0] += dt * Pf[0]
    acc[1] += dt * Pf[0] * uf[0]
    acc[2] += dt * Pf[N]
    acc[3] += dt * Pf[N] * uf[N]


@pytest.mark.parametrize("N", [1, 2, 3, 257])
@pytest.mark.parametrize("order,limiter", [(2, 0), (2, 1), (2, 2), (2, 3), (1, 1)])
@pytest.mark.parametrize("n_exp", [9.0, 7.3])
def test_hydro_step_is_cell_by_cell(N, order, limiter, n_exp):
    """hydro_step (vectorized loops) equals the cell-by-cell loop bit for bit
    on a rough state (all limiter branches), every limiter and order, the
    Murnaghan exponent on and off the fast path."""
    rng = np.random.default_rng(N + 10 * limiter)
    m = Model(P.replace(n_murnaghan=n_exp)).m
    phi = rng.uniform(P.phi0, 0.95, N)
    V = 1.0 / (phi * P.rho_s0 * rng.uniform(1.0, 1.03, N))
    u = rng.uniform(0.0, 90.0, N)
    E = 0.5 * u * u + rng.uniform(0.0, 2e4, N)
    xf = np.concatenate([[0.0], np.cumsum(V * 1e-2)])
    dt, dm = 2e-9, 1e-2
    s = make_settings(dm=dm, mu_c=P.mu_c, mu_tilde=P.mu_tilde, order=order, limiter=limiter, drive=1, u_p=85.6,
                      t_ramp=2e-5)
    tab = np.zeros((2, 2))
    # the package's step on the named state
    q = np.zeros((S.N_Q, N))
    q[S.V], q[S.U], q[S.E], q[S.PHI], q[S.E_NUM] = V, u, E, phi, 0.25
    xq = xf.copy()
    w = np.zeros((S.N_W, N + 1))
    acc = np.zeros(S.N_ACC)
    hydro_step(q, xq, 3e-6, dt, s, tab, m, w, acc)
    # the reference loop on separate arrays
    st = [a.copy() for a in (V, u, E, phi, xf)]
    sc = [np.empty(N), np.empty(N), np.zeros(N), np.zeros(N), np.empty(N + 1), np.empty(N + 1)]
    e_num = np.full(N, 0.25)
    acc_r = np.zeros(S.N_ACC)
    _hydro_ref(st[0], st[1], st[2], st[3], st[4], 3e-6, dt, dm, order, limiter, s, tab, 0.0, m, *sc, e_num, acc_r)
    new = [q[S.V], q[S.U], q[S.E], q[S.PHI], xq, w[S.W_PF], w[S.W_UF], q[S.E_NUM], acc]
    for a, b in zip(new, st + [sc[4], sc[5], e_num, acc_r]):
        assert np.array_equal(a, b)
    Pa, Za, Pb, Zb = np.empty(N), np.empty(N), np.empty(N), np.empty(N)
    assert cell_state(V, phi, m, Pa, Za) == _cell_state_ref(V, phi, m, Pb, Zb)
    assert np.array_equal(Pa, Pb) and np.array_equal(Za, Zb)
