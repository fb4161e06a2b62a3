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


# ----------------------------------------------------------------------
# the acoustic flux with unequal impedances, and the first step of both
# schemes across a strong impedance jump (issue 25 §6: swapping Z_L and Z_R
# in acoustic_flux passed every convergence test; these catch it)
def test_acoustic_flux_unequal_impedances():
    """u_L = u_R, Z_L = 1, Z_R = 3: P* = (3 P_L + P_R)/4 and
    u* = u + (P_L - P_R)/4; mirrored (Z_L = 3, Z_R = 1): P* = (P_L + 3 P_R)/4.
    In general the face state lies on both acoustic characteristics:
    P* - P_L = -Z_L (u* - u_L), P* - P_R = Z_R (u* - u_R)."""
    from meso_ddt.transient.riemann import acoustic_flux
    P_L, P_R, u = 7.0e6, 3.0e6, 12.5
    Ps, us = acoustic_flux(P_L, u, 1.0, P_R, u, 3.0)
    assert Ps == pytest.approx((3 * P_L + P_R) / 4, rel=1e-15)
    assert us == pytest.approx(u + (P_L - P_R) / 4, rel=1e-15)
    Ps, us = acoustic_flux(P_L, u, 3.0, P_R, u, 1.0)
    assert Ps == pytest.approx((P_L + 3 * P_R) / 4, rel=1e-15)
    assert us == pytest.approx(u + (P_L - P_R) / 4, rel=1e-15)
    rng = np.random.default_rng(25)
    for _ in range(20):
        P_L, P_R = rng.uniform(-1e8, 1e9, 2)
        u_L, u_R = rng.uniform(-300.0, 300.0, 2)
        Z_L, Z_R = 10.0 ** rng.uniform(5.0, 7.5, 2)
        Ps, us = acoustic_flux(P_L, u_L, Z_L, P_R, u_R, Z_R)
        scale = abs(P_L) + abs(P_R) + (Z_L + Z_R) * (abs(u_L) + abs(u_R))
        assert abs(Ps - P_L + Z_L * (us - u_L)) < 1e-14 * scale
        assert abs(Ps - P_R - Z_R * (us - u_R)) < 1e-14 * scale


# impedance ratio ~3 at the contact (phi 0.9 | 0.3), the high side on either
# hand; a weak pressure jump (the acoustic solver near exact) or a weak
# velocity jump
IMPEDANCE = {
    "high-Z-left, pressure jump": ((1.001 * RS0, 0.0, 0.9), (RS0, 0.0, 0.3)),
    "high-Z-right, pressure jump": ((1.001 * RS0, 0.0, 0.3), (RS0, 0.0, 0.9)),
    "high-Z-left, velocity jump": ((RS0, 2.0, 0.9), (RS0, -2.0, 0.3)),
    "high-Z-right, velocity jump": ((RS0, 2.0, 0.3), (RS0, -2.0, 0.9)),
}


def _first_step(left, right, scheme, frac, n=40):
    """n equal-mass cells, the contact on the middle face, advanced over
    ``frac`` of the time a wave takes to cross a cell (one step; the
    waves stay inside the two cells at the contact). Returns the errors of
    u and V in those two cells against the cell averages of the exact
    Riemann solution, relative to their exact change, and the error of the
    acoustic star pressure against the exact one (relative to P* - P_L)."""
    M = 0.5 * L * (left[0] * left[2] + right[0] * right[2])
    dm = M / n
    k = n // 2
    m_c = (np.arange(n) + 0.5) * dm
    lf = np.arange(n) < k
    rs = np.where(lf, left[0], right[0])
    u = np.where(lf, left[1], right[1])
    phi = np.where(lf, left[2], right[2])
    x_f = np.concatenate([[0.0], np.cumsum(dm / (rs * phi))])
    E = 0.5 * u ** 2 + np.array([_e_cold(r) for r in rs])
    b = ExplicitBulk.of(1.0 / (rs * phi), u, E, phi, phi, x_f, MODEL, dm=dm, mu_c=P.mu_c, mu_tilde=P.mu_tilde, cfl=0.8,
                order=2, limiter=LIMITERS["vanleer"], compaction=False, drive=0, u_p=left[1], u_wall=right[1])
    if scheme == "implicit":
        from meso_ddt.transient.implicit import ImplicitBulk
        b = ImplicitBulk.from_state(b, {"cfl_max": 1.0})
    Z = [s[2] * s[0] * _c(s[0]) for s in (left, right)]
    t = frac * dm / max(Z)
    b.advance(t)
    assert b.steps == 1
    ex = ExactRiemann(left, right, RS0, P.K0, P.n_murnaghan)
    m_int = k * dm
    errs = []
    for j, side in ((k - 1, -1), (k, 1)):
        # the exact state differs from the initial one within the waves'
        # reach of the contact only: average over that span finely
        span = 1.5 * max(Z) * t
        ms = m_int + side * span * (np.arange(20000) + 0.5) / 20000
        rs_e, u_e, phi_e = ex.sample((ms - m_int) / t)
        w = span / dm
        u_avg = (1 - w) * u[j] + w * np.mean(u_e)
        V0 = 1.0 / (rs[j] * phi[j])
        V_avg = (1 - w) * V0 + w * np.mean(1.0 / (phi_e * rs_e))
        errs += [(b.u[j] - u_avg) / (u_avg - u[j]), (b.V[j] - V_avg) / (V_avg - V0)]
    # the acoustic star state (Z of the initial states) against the exact
    # one, relative to the jumps into it from each side
    P_L, P_R = left[2] * ex.P_s(left[0]), right[2] * ex.P_s(right[0])
    zs = Z[0] + Z[1]
    P_ac = (Z[1] * P_L + Z[0] * P_R + Z[0] * Z[1] * (left[1] - right[1])) / zs
    u_ac = (Z[0] * left[1] + Z[1] * right[1] + P_L - P_R) / zs
    e_ac = max(abs(P_ac - ex.P_star) / abs(ex.P_star - p) for p in (P_L, P_R))
    e_ac = max(e_ac, max(abs(u_ac - ex.u_star) / abs(ex.u_star - v) for v in (left[1], right[1])))
    return np.abs(errs), e_ac


@pytest.mark.parametrize("case", list(IMPEDANCE))
def test_first_step_across_impedance_jump_explicit(case):
    """The explicit scheme's first step from Riemann data is Godunov's with
    the acoustic solver (the limited slopes vanish): the two cells at the
    contact take the cell averages of the exact solution, to within the
    acoustic solver's own error (its star state against the exact one,
    ~1e-3 here) - a swap of the impedances errs by the ratio Z_R/Z_L ~ 3."""
    e, e_ac = _first_step(*IMPEDANCE[case], "explicit", 0.05)
    assert e_ac < 1e-2
    assert e.max() < 1.2 * e_ac + 2e-4, (e, e_ac)


@pytest.mark.parametrize("case", list(IMPEDANCE))
def test_first_step_across_impedance_jump_implicit(case):
    """The implicit scheme's first step from Riemann data: its stage states
    move within the step, so its face fluxes are those of the initial
    states to O(h) only. The summed error of the two contact cells against
    the exact cell averages is a floor plus a part linear in h: measured
    over h = 0.04, 0.02, 0.01 of a cell crossing, that part's order is
    about 1 and the floor (Richardson) within the acoustic solver's own
    error, as the explicit step's - a swap of the impedances leaves an
    O(1) error that does not fall."""
    left, right = IMPEDANCE[case]
    runs = [_first_step(left, right, "implicit", f) for f in (0.04, 0.02, 0.01)]
    S = np.array([e.sum() for e, _ in runs])
    e_ac = runs[0][1]
    order = np.log2((S[0] - S[1]) / (S[1] - S[2]))
    floor = 2 * S[2] - S[1]
    assert 0.8 <= order <= 1.5, (S, order)
    assert abs(floor) < 4 * 1.2 * e_ac + 1e-3, (S, floor, e_ac)
    assert S[-1] < 3e-2, S
