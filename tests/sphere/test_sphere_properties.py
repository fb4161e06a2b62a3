"""Property tests of the sphere kernel (hypothesis): conservation, maximum
principle, lam_hat bounds, exact deposition, for random states and steps."""
import numpy as np
from hypothesis import given, settings, strategies as st

from meso_ddt import sphere as sp
from meso_ddt.sphere.deposit import deposit, point_weights
from meso_ddt.params import Params

P = Params()


def advance(T, lam, h, dE1, dE, s0, s1, s2, g, z, maxit, tol, active, status):
    """One step of many spheres through the batched kernel (the package's
    one sub-stepping driver); no early stop at ignition (T_cut = inf)."""
    stage = np.ascontiguousarray(np.vstack([dE1, dE, s0, s1, s2]), dtype=float)
    sv = sp.settings(P, inert=(z == 0.0), T_cut=np.inf, maxit=maxit, tol=tol)
    sp.advance_spheres(T, lam, stage, h, g.g, sv, active, status)
QC = P.q / P.c_v

temps = st.lists(st.floats(250.0, 1400.0), min_size=3, max_size=3)


def _grid(N):
    return sp.make_grid(N, 13.76e-6, P.alpha)


def _step(g, T, lam, h, dE1, dE, s0, s1, s2, z):
    st_ = np.zeros(T.shape[0], dtype=np.int64)
    n = T.shape[0]
    advance(T, lam, h, np.full(n, dE1), np.full(n, dE), np.full(n, s0), np.full(n, s1), np.full(n, s2), g, z,
            30, 1e-12, np.ones(n, dtype=np.int64), st_)
    return st_


@settings(max_examples=40, deadline=None)
@given(N=st.integers(2, 60), seed=st.integers(0, 2 ** 31), log_h=st.floats(-11, -3), steps=st.integers(1, 5))
def test_no_source_no_reaction_conserves_and_stays_in_bounds(N, seed, log_h, steps):
    g = _grid(N)
    rng = np.random.default_rng(seed)
    T = 300.0 + 1000.0 * rng.random((2, N))
    lam = np.zeros_like(T)
    e0 = T @ g.w
    lo, hi = T.min(axis=1), T.max(axis=1)
    for _ in range(steps):
        assert np.all(_step(g, T, lam, 10.0 ** log_h, 0.0, 0.0, 0.01, 0.01, 0.01, 0.0) >= 0)
    # conservation to round-off: the solves are backward stable, (A + dA) T = b
    # with |dA| ~ eps |A|, and w^T A^-1 = w^T, so each step moves the energy by
    # ~eps (1 + h max(L + U)) of it (the stiffness of the step); the sum over N
    # cells adds N eps (measured: 1.7e-13 at N = 54, h = 1 ms, 3 steps; ~1e-15
    # for non-stiff steps)
    eps = np.finfo(float).eps
    np.testing.assert_allclose(T @ g.w, e0, rtol=4 * eps * (N + steps * (1.0 + 10.0 ** log_h * np.max(g.L + g.U))))
    assert np.all(T.min(axis=1) >= lo - 1e-9 * hi) and np.all(T.max(axis=1) <= hi * (1 + 1e-12))


@settings(max_examples=40, deadline=None)
@given(N=st.integers(2, 60), dE=st.floats(0.0, 5000.0), f1=st.floats(0.0, 1.0),
       s0=st.floats(1e-4, 0.5), g1=st.floats(1.0, 1.5), g2=st.floats(1.0, 1.5), log_h=st.floats(-10, -5))
def test_source_raises_energy_by_exactly_the_deposit(N, dE, f1, s0, g1, g2, log_h):
    g = _grid(N)
    T = np.full((1, N), 300.0)
    lam = np.zeros_like(T)
    s1 = s0 * g1
    s2 = s1 * g2
    assert np.all(_step(g, T, lam, 10.0 ** log_h, f1 * dE, dE, s0, s1, s2, 0.0) >= 0)
    assert abs(P.c_v * (float(T[0] @ g.w) - 300.0) - dE) <= 1e-12 * P.c_v * 300.0 + 1e-12 * dE


@settings(max_examples=30, deadline=None)
@given(T_hot=temps, N=st.integers(5, 40), log_h=st.floats(-11, -6), steps=st.integers(1, 6))
def test_reaction_keeps_lam_in_unit_interval_and_conserves_energy(T_hot, N, log_h, steps):
    g = _grid(N)
    T = np.full((3, N), 300.0)
    T[:, 0] = T_hot
    lam = np.zeros_like(T)
    e0 = sp.sphere_energy(T, lam, g.w, P.c_v, P.q)
    for _ in range(steps):
        assert np.all(_step(g, T, lam, 10.0 ** log_h, 0.0, 0.0, 0.01, 0.01, 0.01, P.z) >= 0)
    assert lam.min() >= 0.0 and lam.max() <= 1.0
    np.testing.assert_allclose(sp.sphere_energy(T, lam, g.w, P.c_v, P.q), e0, rtol=1e-10)
