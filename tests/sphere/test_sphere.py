"""Hot-spot sphere kernel (DESIGN 1.4-1.5, verification 2)."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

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
R_O = 13.76e-6


def _series(r_o, a, alpha, t, dT, n_terms=300):
    """Insulated sphere, initially T0 + dT for r < a: cell averages of the
    exact T - T0 (eigenfunctions j0(l r), tan(l r_o) = l r_o) on given faces."""
    ls = np.array([brentq(lambda x: math.tan(x) - x, (k + 0.5) * math.pi - 0.5 + 1e-9,
                          (k + 0.5) * math.pi - 1e-9) / r_o for k in range(1, n_terms + 1)])
    # closed forms: int_0^a j0(l s) s^2 ds = (sin(l a) - l a cos(l a)) / l^3
    num = dT * (np.sin(ls * a) - ls * a * np.cos(ls * a)) / ls ** 3
    # int_0^r_o j0^2 s^2 ds = (r_o/2 - sin(2 l r_o)/(4 l)) / l^2
    den = (r_o / 2 - np.sin(2 * ls * r_o) / (4 * ls)) / ls ** 2
    coef = num / den * np.exp(-alpha * ls ** 2 * t)
    mean = dT * (a / r_o) ** 3

    def cell_avg(faces):
        # int j0(l r) r^2 dr = (sin(l r) - l r cos(l r)) / l^3
        F = (np.sin(np.outer(faces, ls)) - np.outer(faces, ls) * np.cos(np.outer(faces, ls))) / ls ** 3
        vol = (faces[1:] ** 3 - faces[:-1] ** 3) / 3
        return mean + (np.diff(F, axis=0) @ coef) / vol
    return cell_avg


def _conduct(N, t_end, n_steps, a):
    g = sp.make_grid(N, R_O, P.alpha)
    T = np.where(g.r < a, 400.0, 300.0)[None, :].copy()
    lam = np.zeros_like(T)
    h = t_end / n_steps
    z0 = np.zeros(1)
    one = np.ones(1, dtype=np.int64)
    st = np.zeros(1, dtype=np.int64)
    for _ in range(n_steps):
        advance(T, lam, h, z0, z0, z0 + 0.5, z0 + 0.5, z0 + 0.5, g, 0.0, 20, 1e-12, one, st)
        assert st[0] >= 0
    return g, T[0]


def test_hot_core_cooling_matches_series_solution():
    a = 0.3 * R_O
    t = 0.02 * R_O ** 2 / P.alpha
    errs = []
    for N in (25, 50, 100):
        g, T = _conduct(N, t, 400, a)
        avg = _series(R_O, a, P.alpha, t, 100.0)(g.r_faces)   # FV unknowns are cell averages
        errs.append(np.abs(T - 300.0 - avg).max())
    assert errs[-1] < 0.05            # K, out of a 100 K initial excess
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(order > 1.7), (errs, order)


def test_conduction_conserves_energy_to_roundoff():
    rng = np.random.default_rng(1)
    g = sp.make_grid(100, R_O, P.alpha)
    T = (300 + 500 * rng.random(100))[None, :]
    lam = np.zeros_like(T)
    e0 = float(T[0] @ g.w)
    z0 = np.zeros(1)
    st = np.zeros(1, dtype=np.int64)
    for h in (1e-9, 1e-7, 1e-5, 1e-3):
        advance(T, lam, h, z0, z0, z0 + 0.1, z0 + 0.1, z0 + 0.1, g, 0.0, 20, 1e-12, np.ones(1, dtype=np.int64), st)
    assert abs(float(T[0] @ g.w) - e0) < 1e-12 * e0
    assert T.min() >= 300.0 - 1e-9 and T.max() <= 800.0   # maximum principle


@pytest.mark.parametrize("s1,s2", [(1e-3, 1e-3), (1e-3, 2e-3), (0.05, 0.3), (0.9, 1.4), (1.0, 1.0)])
def test_deposit_total_equals_dissipation(s1, s2):
    g = sp.make_grid(100, R_O, P.alpha)
    out = np.empty(100)
    dE = 123.456
    deposit(dE, s1, s2, g.a, g.b, P.c_v, out)
    assert float(out @ g.w) * P.c_v == pytest.approx(dE, rel=1e-13)
    assert out.min() >= 0.0
    # nothing lands outside the final r_c (Eq. 21)
    outside = g.a >= min(s2, 1.0)
    assert np.all(out[outside] == 0.0)


def test_deposit_over_growth_is_the_integral_of_point_weights():
    g = sp.make_grid(60, R_O, P.alpha)
    s1, s2, dE = 0.01, 0.02, 10.0
    out = np.empty(60)
    deposit(dE, s1, s2, g.a, g.b, P.c_v, out)
    # midpoint rule over many sub-intervals of the linear growth sigma(E)
    ref = np.zeros(60)
    w = np.empty(60)
    M = 20000
    for s in s1 + (np.arange(M) + 0.5) * (s2 - s1) / M:
        point_weights(s, g.a, g.b, w)
        ref += w * dE / M / P.c_v
    np.testing.assert_allclose(out, ref, rtol=1e-6, atol=1e-9)


def test_reactive_step_conserves_total_energy_and_bounds_lam():
    g = sp.make_grid(50, R_O, P.alpha)
    T = np.full((3, 50), 300.0)
    T[:, :5] = [[700.0], [800.0], [1300.0]]
    lam = np.zeros_like(T)
    e0 = sp.sphere_energy(T, lam, g.w, P.c_v, P.q)
    st = np.zeros(3, dtype=np.int64)
    z3 = np.zeros(3)
    for k in range(200):
        advance(T, lam, 2e-9, z3, z3, z3 + 0.01, z3 + 0.01, z3 + 0.01, g, P.z, 30, 1e-13,
                np.ones(3, dtype=np.int64), st)
        assert np.all(st >= 0)
        if k == 0:
            first = lam.max(axis=1)
    e1 = sp.sphere_energy(T, lam, g.w, P.c_v, P.q)
    np.testing.assert_allclose(e1, e0, rtol=1e-11)
    assert lam.min() >= 0.0 and lam.max() <= 1.0
    assert first[2] > first[1] > first[0] > 0.0     # hotter reacts faster
    assert np.all(lam[1:, 0] == 1.0)                # 800 K runs away within 0.4 us, 1300 K at once


def test_batched_cells_equal_single_sphere_runs():
    g = sp.make_grid(40, R_O, P.alpha)
    rng = np.random.default_rng(3)
    T = 300 + 400 * rng.random((8, 40))
    lam = 0.1 * rng.random((8, 40))
    dE = rng.random(8) * 50
    s0 = 0.001 + 0.01 * rng.random(8)
    Tb, Lb = T.copy(), lam.copy()
    st = np.zeros(8, dtype=np.int64)
    advance(Tb, Lb, 1e-8, 0.6 * dE, dE, s0, s0 * 1.2, s0 * 1.3, g, P.z, 30, 1e-12, np.ones(8, dtype=np.int64), st)
    for c in range(8):
        t1, l1 = T[c:c + 1].copy(), lam[c:c + 1].copy()
        advance(t1, l1, 1e-8, 0.6 * dE[c:c + 1], dE[c:c + 1], s0[c:c + 1], s0[c:c + 1] * 1.2,
                s0[c:c + 1] * 1.3, g, P.z, 30, 1e-12, np.ones(1, dtype=np.int64), st[:1])
        np.testing.assert_array_equal(t1[0], Tb[c])
        np.testing.assert_array_equal(l1[0], Lb[c])
