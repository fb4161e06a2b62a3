"""Transient hydro (DESIGN 4.4): frozen-system Riemann problems against the
exact Murnaghan solution, and the measured order on a smooth problem."""
import numpy as np
import pytest

from exact_riemann import ExactRiemann
from helpers import smooth_bulk
from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.transient.muscl import LIMITERS
from meso_ddt.transient.stepper import ExplicitBulk

P = Params(solid="murnaghan")
MODEL = Model(P)
RS0 = P.rho_s0
L = 1e-3   # m, initial length of the domain


def riemann_run(left, right, n, order, t_frac=0.5):
    """Frozen system (compaction off) on n cells: left/right (rho_s, u, phi),
    interface at the middle of the mass; boundaries move with the outer
    states, so no wave comes from them. Returns (ExplicitBulk, mass coordinates
    from the interface, time)."""
    x_f = np.linspace(0.0, L, n + 1)
    xc = 0.5 * (x_f[1:] + x_f[:-1])
    is_left = xc < 0.5 * L
    rs = np.where(is_left, left[0], right[0])
    u = np.where(is_left, left[1], right[1])
    phi = np.where(is_left, left[2], right[2])
    # equal-mass cells: rebuild the faces so that each cell holds dm
    rho = rs * phi
    M = 0.5 * L * (left[0] * left[2] + right[0] * right[2])
    dm = M / n
    m_c = (np.arange(n) + 0.5) * dm
    is_left = m_c < 0.5 * L * left[0] * left[2]
    rs = np.where(is_left, left[0], right[0])
    u = np.where(is_left, left[1], right[1])
    phi = np.where(is_left, left[2], right[2])
    rho = rs * phi
    x_f = np.concatenate([[0.0], np.cumsum(dm / rho)])
    E = 0.5 * u ** 2 + np.array([_e_cold(r) for r in rs])
    b = ExplicitBulk.of(1.0 / rho, u, E, phi, phi, x_f, MODEL, dm=dm, mu_c=P.mu_c, mu_tilde=P.mu_tilde, cfl=0.8,
                order=order, limiter=LIMITERS["vanleer"], compaction=False, drive=0, u_p=left[1],
                u_wall=right[1])
    Zmax = max(left[0] * left[2] * _c(left[0]), right[0] * right[2] * _c(right[0]))
    t = t_frac * 0.5 * L * left[0] * left[2] / (1.3 * Zmax)
    b.advance(t)
    m_int = 0.5 * L * left[0] * left[2]
    return b, m_c - m_int, t


def _c(rs):
    return np.sqrt(P.K0 / RS0 * (rs / RS0) ** (P.n_murnaghan - 1))


def _e_cold(rs):
    n = P.n_murnaghan
    eta = rs / RS0
    return P.K0 / (n * RS0) * ((eta ** (n - 1) - 1) / (n - 1) + 1 / eta - 1)


def l1_errors(left, right, n, order):
    b, m, t = riemann_run(left, right, n, order)
    ex = ExactRiemann(left, right, RS0, P.K0, P.n_murnaghan)
    rs_e, u_e, phi_e = ex.sample(m / t)
    assert np.array_equal(b.phi, phi_e)     # contact stays put in the mass coordinate
    du = max(abs(left[1] - ex.u_star), abs(right[1] - ex.u_star), 1.0)
    drs = max(abs(ex.rho_s_of(ex.P_star / left[2]) - left[0]), abs(ex.rho_s_of(ex.P_star / right[2]) - right[0]))
    e_u = np.mean(np.abs(b.u - u_e)) / du
    e_r = np.mean(np.abs(b.rho_s - rs_e)) / drs
    return e_u, e_r


CASES = {
    # shock to the right, rarefaction to the left, phi jump (contact) in between
    "shock-rarefaction-contact": ((1.02 * RS0, 0.0, 0.80), (RS0, 0.0, 0.70)),
    # colliding streams: two shocks
    "two-shocks": ((RS0, 100.0, 0.75), (RS0, -100.0, 0.75)),
    # separating streams: two rarefactions
    "two-rarefactions": ((1.01 * RS0, -40.0, 0.9), (1.01 * RS0, 40.0, 0.9)),
}


def test_exact_solver_satisfies_jump_conditions():
    """The exact solution itself: across each shock mass and momentum jumps
    hold; pressure and velocity are continuous at the contact."""
    left, right = CASES["two-shocks"]
    ex = ExactRiemann(left, right, RS0, P.K0, P.n_murnaghan)
    for side, s in ((left, -1), (right, 1)):
        rs, u, phi = side
        PK = phi * ex.P_s(rs)
        rs_star = ex.rho_s_of(ex.P_star / phi)
        VK, Vs = 1 / (phi * rs), 1 / (phi * rs_star)
        j = np.sqrt((ex.P_star - PK) / (VK - Vs))
        # Lagrangian jumps: j [V] = -s [u], j [u] = s [P]
        assert np.isclose(j * (Vs - VK), -s * (ex.u_star - u), rtol=1e-10)
        assert np.isclose(j * (ex.u_star - u), s * (ex.P_star - PK), rtol=1e-10)


@pytest.mark.parametrize("case", list(CASES))
def test_riemann_l1_convergence(case):
    """L1 errors of u and rho_s fall at the rate expected for solutions with
    discontinuities and kinks: second order ~1 (a shock is O(h) wide in L1);
    first order between 1/2 (weak, almost linear waves spread diffusively as
    sqrt(h t)) and 1 (self-steepening shocks). MUSCL is well below first order."""
    left, right = CASES[case]
    ns = [100, 200, 400, 800]
    e = {o: np.array([l1_errors(left, right, n, o) for n in ns]) for o in (1, 2)}
    r = {o: np.log2(e[o][:-1] / e[o][1:]) for o in (1, 2)}
    assert np.all(r[2][-2:].mean(axis=0) >= 0.8), (case, e[2], r[2])
    assert np.all(r[1][-2:].mean(axis=0) >= 0.5), (case, e[1], r[1])
    assert np.all(e[2][-1] < 0.4 * e[1][-1])
    assert e[2][-1].max() < 5e-3


def smooth_run(n, order=2, limiter="vanleer", compaction=True, t_end=2.0e-7):
    """The smooth problem (helpers.smooth_bulk: walls at both ends, cosine
    perturbations, compaction relaxing towards P_s = beta), explicit, to
    ``t_end`` (s)."""
    b = smooth_bulk(n, MODEL, L, order, limiter, compaction)
    b.advance(t_end)
    return b


def _coarsen(a):
    return 0.5 * (a[0::2] + a[1::2])


@pytest.mark.parametrize("compaction", [False, True])
def test_smooth_order_second_order(compaction):
    """Measured order >= 1.8 (L1, successive refinements) in second-order mode."""
    ns = [100, 200, 400, 800]
    runs = [smooth_run(n, compaction=compaction) for n in ns]
    orders = []
    for q in ("u", "phi", "rho_s"):
        vals = [getattr(b, q) for b in runs]
        e = [np.mean(np.abs(vals[k] - _coarsen(vals[k + 1]))) for k in range(len(ns) - 1)]
        if q == "phi" and not compaction:
            continue
        orders.append(np.log2(e[-2] / e[-1]))
    assert min(orders) >= 1.8, orders
