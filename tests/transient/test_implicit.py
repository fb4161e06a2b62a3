"""Implicit large-time-step bulk scheme (issue 13, meso_ddt.transient.implicit;
DESIGN 3.1): its kernels against the material plug-ins and a
finite-difference Jacobian, conservation and energy bookkeeping, restart,
the steady wave (steady-history drive), the explicit scheme at the piston
face, exact Riemann problems and the smooth order."""
import dataclasses
import os
import tomllib

import numpy as np
import pytest

from exact_riemann import ExactRiemann
from helpers import CLOSURES, assert_conserved, smooth_bulk
from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.tableau import TR_BDF2
from meso_ddt.transient.implicit import ImplicitBulk, banded, cells, faces, make_opt
from meso_ddt.transient.implicit import layout as L
from meso_ddt.transient import state as st
from meso_ddt.transient.checkpoint import restore, state_of
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.drives import steady_history
from meso_ddt.transient.muscl import LIMITERS, limited_slope, slope_d
from meso_ddt.transient.bulk import SolverFailure
from meso_ddt.transient.stepper import ExplicitBulk
from meso_ddt.transient.steady_compare import SteadyReference, compare_rates, record_bulk, steady_history_case
from meso_ddt.transient.tuberun import initial_bulk

P = Params(solid="murnaghan")
MODEL = Model(P)
RS0 = P.rho_s0
U_P = 85.6
REF_RUN = os.path.join(os.path.dirname(__file__), "..", "..", "runs", "hmx_piston_85p6.toml")


def _cfg(drive, length=2e-3, dx=10e-6, order=2, equilibrium=True, closure="A", scheme="implicit", **implicit):
    return config_from_dict({"params": {"closure": closure}, "piston": {"u_p": U_P, "drive": drive},
                             "grid": {"length": length, "dx": dx},
                             "run": {"order": order, "equilibrium_phi_tilde": equilibrium, "scheme": scheme},
                             "implicit": implicit, "spheres": {"enabled": False}})


def _bulk(drive, **kw):
    b = initial_bulk(_cfg(drive, **kw))
    assert isinstance(b, ImplicitBulk)
    return b


def _e_th(b):
    return b.E - 0.5 * b.u ** 2 - b.e_cold() - b.model.B(b.phi, b.phi_tilde)


def _h_cfl(b):
    return 0.8 * b.dm / (RS0 * P.phi0 * float(MODEL.c_s(RS0)))


# ----------------------------------------------------------------------
# kernels
def test_slope_d_is_limited_slope_and_its_partials():
    """slope_d gives limited_slope's value bit for bit, and partials equal
    to finite differences (away from the branch switches)."""
    rng = np.random.default_rng(1)
    for lim in LIMITERS.values():
        for _ in range(400):
            a, b = rng.standard_normal(2) * 10.0 ** rng.uniform(-3, 3)
            L, La, Lb = slope_d(a, b, lim)
            assert L == limited_slope(a, b, lim)
            d = 1e-7 * max(abs(a), abs(b))
            fa = (limited_slope(a + d, b, lim) - limited_slope(a - d, b, lim)) / (2 * d)
            fb = (limited_slope(a, b + d, lim) - limited_slope(a, b - d, lim)) / (2 * d)
            if abs(fa - La) > 1e-5 * (1 + abs(La)):       # a kink inside [a - d, a + d]
                assert lim != 1 or a * b <= 0.0 or min(abs(a), abs(b)) < 2 * d
                continue
            assert np.isclose(La, fa, rtol=1e-5, atol=1e-7) and np.isclose(Lb, fb, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("closure", CLOSURES)
def test_eval_cells_is_the_material(closure):
    """Per cell, the rates and partials the Newton solve uses are those of
    the registered closure and solid (meso_ddt.model.Model): P = phi P_s,
    Eq. 2's G and Eq. 5's w on the equilibrium branch (the branch test is
    inclusive: at pt^n = f(phi) it contains beta f' G), and dG/dphi, dG/dV
    at fixed V equal finite differences of G(phi, V) with pt = f(phi)."""
    p = Params(closure=closure, solid="murnaghan")
    mo = Model(p)
    rng = np.random.default_rng(3)
    for _ in range(20):
        phi = rng.uniform(0.70, 0.95)
        rs = RS0 * rng.uniform(1.001, 1.01)
        V = 1.0 / (phi * rs)
        f = mo.f(phi)
        wk = L.scratch(1)
        wk[L.R_PT0, 0] = f
        assert cells.eval_cells(np.array([V]), np.array([phi]), np.array([f]), wk, mo.m, p.mu_c, p.mu_tilde,
                             True, True)

        def G_of(ph, v):
            r = 1.0 / (ph * v)
            return ph * (1 - ph) / p.mu_c * (mo.P_s(r) - mo.beta(ph, mo.f(ph), r))
        Ps = mo.P_s(rs)
        beta = mo.beta(phi, f, rs)
        G = G_of(phi, V)
        assert np.isclose(wk[L.R_P, 0], phi * Ps, rtol=1e-12)
        assert np.isclose(wk[L.R_G, 0], G, rtol=1e-9, atol=1e-9 * abs(G))
        assert np.isclose(wk[L.R_W, 0], V * ((Ps - beta) * G + beta * mo.fprime(phi) * G), rtol=1e-8)
        d, dv = 1e-7, 1e-8 * V
        assert np.isclose(wk[L.R_GPHI, 0], (G_of(phi + d, V) - G_of(phi - d, V)) / (2 * d), rtol=1e-5)
        assert np.isclose(wk[L.R_GV, 0], (G_of(phi, V + dv) - G_of(phi, V - dv)) / (2 * dv), rtol=1e-5)


def _stage_residual(V, u, phi, pt, g, dm, wk, up, m, limiter):
    """Residual (r_V, r_u, r_phi) of a stage at an iterate (fresh evaluation)."""
    N = V.size
    cells.eval_cells(V, phi, pt, wk, m, P.mu_c, P.mu_tilde, True, True)
    faces.eval_faces(u, wk, up, 0.0, limiter, 1.0)
    lam = g / dm
    Pf, uf = wk[L.R_PF, :N + 1], wk[L.R_UF, :N + 1]
    rV = V - wk[L.R_AV, :N] - lam * np.diff(uf)
    ru = u - wk[L.R_AU, :N] + lam * np.diff(Pf)
    rphi = phi - wk[L.R_APHI, :N] - g * wk[L.R_G, :N]
    return np.concatenate([rV, ru, rphi])


@pytest.mark.parametrize("h,limiter,closure", [(5e-9, 1, "A"), (2e-7, 1, "A"), (2e-7, 0, "A"), (2e-7, 2, "A"),
                                               (2e-7, 3, "A")] + [(2e-7, 1, c) for c in CLOSURES if c != "A"])
def test_newton_increment_is_the_jacobian_solve(h, limiter, closure):
    """The block-pentadiagonal increment (per-cell elimination of phi,
    differentiated slopes of each limiter, piston and wall faces) equals
    the solve with a finite-difference Jacobian of the stage residual."""
    mo = Model(Params(closure=closure, solid="murnaghan"))
    N = 14
    rng = np.random.default_rng(5)
    s = np.linspace(0, 1, N)
    phi = 0.70 + 0.15 * s ** 2 + 1e-3 * rng.standard_normal(N)
    rs = RS0 * (1.001 + 0.004 * s + 2e-4 * rng.standard_normal(N))
    V = 1.0 / (phi * rs)
    u = 80.0 * (1 - s) + 0.5 * rng.standard_normal(N)
    # on the equilibrium branch (pt^n < f) in the first half, off it (unloaded,
    # pt^n > f) in the second; not at the kink, where a central difference straddles it
    pt0 = mo.f(phi) + np.where(s > 0.5, 1e-4, -1e-6)
    dm = 1.2e-2
    g = TR_BDF2.d * h
    wk = L.scratch(N)
    wk[L.R_PT0, :N] = pt0
    cells.frozen_impedance(V, phi, wk, mo.m)
    faces.face_coefficients(wk, N)
    wk[L.R_AV, :N] = V * (1 + 1e-4 * rng.standard_normal(N))
    wk[L.R_AU, :N] = u + 0.1 * rng.standard_normal(N)
    wk[L.R_APHI, :N] = phi - 1e-4 * rng.uniform(size=N)
    up = 85.0
    pt = pt0.copy()
    R0 = _stage_residual(V, u, phi, pt, g, dm, wk, up, mo.m, limiter)
    cells.eliminate_cells(V, u, phi, pt, g, dm, wk, True, True, 1e-5, 1e-9)
    assert banded.solve_pentadiagonal(N, g / dm, wk)
    dx = np.concatenate([wk[L.R_INC_V, :N], wk[L.R_INC_U, :N], wk[L.R_INC_PHI, :N]])
    X = np.concatenate([V, u, phi])
    scale = np.concatenate([V * 1e-7, np.full(N, 1e-6), np.full(N, 1e-8)])
    J = np.empty((3 * N, 3 * N))
    for k in range(3 * N):
        Xp, Xm = X.copy(), X.copy()
        Xp[k] += scale[k]
        Xm[k] -= scale[k]
        Rp = _stage_residual(Xp[:N], Xp[N:2 * N], Xp[2 * N:], pt.copy(), g, dm, wk, up, mo.m, limiter)
        Rm = _stage_residual(Xm[:N], Xm[N:2 * N], Xm[2 * N:], pt.copy(), g, dm, wk, up, mo.m, limiter)
        J[:, k] = (Rp - Rm) / (2 * scale[k])
    ref = np.linalg.solve(J, -R0)
    for a, b in ((dx[:N], ref[:N]), (dx[N:2 * N], ref[N:2 * N]), (dx[2 * N:], ref[2 * N:])):
        assert np.allclose(a, b, rtol=1e-4, atol=1e-5 * np.max(np.abs(b)))


def test_stage_matches_sphere_stage():
    """The bulk's first stage ends where the sphere's TR-BDF2 stage does
    (t + GAMMA h), so de_stage is the sphere's stage deposit exactly; and
    de_step is the method's quadrature of the stage rates."""
    from meso_ddt.sphere.stage import GAMMA
    assert TR_BDF2.gamma == GAMMA
    assert np.isclose(TR_BDF2.d, TR_BDF2.gamma / 2) and np.isclose(2 * TR_BDF2.w + TR_BDF2.d, 1.0)
    b = _bulk("ramp", length=2e-3, dx=20e-6)
    b.advance(3e-6)
    t0 = b.t
    n = b.n
    w_n = b.fs[L.FS_W, :n].copy()
    b.advance(1.0, 1)
    h = b.t - t0
    w_1 = b.de_stage / (TR_BDF2.d * h) - w_n
    w_2 = b.fs[L.FS_W, :n]
    assert np.allclose(b.de_step, h * (TR_BDF2.w * (w_n + w_1) + TR_BDF2.d * w_2), rtol=1e-12, atol=1e-12)
    assert np.all(b.rho_s_stage > 0)


# ----------------------------------------------------------------------
# conservation, energy, restart
@pytest.mark.parametrize("closure", CLOSURES)
@pytest.mark.parametrize("drive,order,equilibrium", [("impulsive", 2, True), ("ramp", 2, False),
                                                     ("ramp", 1, True)])
def test_conservation_with_piston(drive, order, equilibrium, closure):
    """Mass exact; momentum change = piston impulse - wall impulse; energy
    change = piston work -- to 1e-12 with steps far beyond the CFL limit;
    e_th = e_diss + e_num cell by cell; the Eq. 5 increments are >= 0."""
    b = _bulk(drive, order=order, equilibrium=equilibrium, closure=closure)
    vol0 = b.x_f[-1] - b.x_f[0]
    b.advance(4e-6)
    assert b.acc[st.ACC_H_MAX] > 10 * _h_cfl(b)                            # large steps were taken
    assert b.acc[st.ACC_WALL_IMPULSE] > 0.0                                # the wall was loaded
    assert_conserved(b, vol0)
    assert np.max(np.abs(_e_th(b) - b.e_diss - b.e_num)) <= 1e-9 * np.max(b.e_diss)
    assert np.all(b.de_step >= 0.0) and np.all(b.de_stage >= 0.0) and np.all(b.de_stage <= b.de_step)
    assert np.all(b.e_diss >= 0.0)
    assert np.all((b.phi > 0) & (b.phi < 1))


def test_energy_residual_reference_run():
    """The reference run bulk only (runs/hmx_piston_85p6.toml: 20 us ramp,
    dx = 10 um, front to 15 mm): piston work - kinetic - stored - Eq. 5
    dissipated is <= 1e-5 of the dissipated energy; the steps average
    >= 20x the explicit CFL step, ~2 Newton increments per stage."""
    from helpers import simulate
    with open(REF_RUN, "rb") as f:
        d = tomllib.load(f)
    d["spheres"]["enabled"] = False
    d["run"]["scheme"] = "implicit"
    _, s, b = simulate(d, keep_frames=False)
    assert s["x_front"] >= 15e-3 and s["scheme"] == "implicit"
    work = b.acc[st.ACC_PISTON_WORK]
    stored = np.sum(0.5 * b.u ** 2 + b.e_cold() + b.model.B(b.phi, b.phi_tilde)) * b.dm
    diss = np.sum(b.e_diss) * b.dm
    assert abs(work - b.energy()) <= 1e-12 * work
    assert abs(work - stored - diss) <= 1e-5 * diss, (work - stored - diss) / diss
    assert abs(s["energy_residual"] - (work - stored - diss) / diss) <= 1e-9
    assert s["reject_energy"] == 0 and s["reject_newton"] == 0
    assert s["steps"] * 20 * _h_cfl(b) < b.t
    assert s["newton_per_stage"] <= 3.0


def test_energy_check_rejects_steps_that_create_energy():
    """With error tolerances so loose that they never bite, Eq. 5 at
    unresolved stage states would create energy (impulsive start); the
    total-energy check rejects those steps, and no accepted step creates
    more than eps_E of the energy it dissipates and exchanges."""
    loose = dict(atol_phi=1e-3, rtol_w=1.0, h_max=2e-6, t_grow=0.0)
    b = _bulk("impulsive", length=4e-3, dx=20e-6, **loose)
    b.advance(10e-6)
    assert b.acc[st.ACC_REJECT_ENERGY] > 0
    assert b.acc[st.ACC_ENERGY_RES_MIN] >= -b.opt[L.OPT_EPS_E]
    off = _bulk("impulsive", length=4e-3, dx=20e-6, eps_E=1e9, **loose)
    off.advance(10e-6)
    assert off.acc[st.ACC_ENERGY_RES_MIN] < -b.opt[L.OPT_EPS_E]


def test_restart_state_continues_bit_for_bit():
    """The arrays of an ImplicitBulk (state, stage rates with the FSAL rates, controller ctl,
    accounts) restored into a fresh object continue the run exactly."""
    a = _bulk("ramp", length=2e-3, dx=20e-6)
    a.advance(3e-6)
    snap = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in state_of(a).items()}
    assert {"q", "rates", "ctl", "acc", "opt"} <= set(snap)
    a.advance(6e-6)
    b = _bulk("ramp", length=2e-3, dx=20e-6)
    restore(b, snap)
    b.advance(6e-6)
    for k in ("q", "x_f", "rates", "ctl", "acc"):
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    assert a.t == b.t and a.steps == b.steps


def test_hard_failure_raises_with_cell_time_and_step():
    """A step size that collapses (here: Newton allowed no increment, so
    every step that is not already converged is rejected) stops the run
    with SolverFailure naming the time, the step and the worst cell."""
    b = _bulk("impulsive", length=1e-3, dx=20e-6, max_it=1, tol_u=1e-300, tol_phi=1e-300)
    with pytest.raises(SolverFailure, match=r"t = .* s, step \d+, worst cell \d+"):
        b.advance(1e-6)
    assert b.acc[st.ACC_NEWTON_FAIL] == 1 and b.acc[st.ACC_FAIL_CELL] >= 0


def test_config_refuses_bad_scheme_and_options():
    from meso_ddt.spec import ParameterError
    with pytest.raises(ParameterError, match=r"run.scheme = 'fast' is not allowed: must be one of 'explicit', 'implicit'"):
        config_from_dict({"piston": {"u_p": 80.0}, "run": {"scheme": "fast"}})
    with pytest.raises(ParameterError, match=r"implicit.atol_phi = -1.0 is out of range"):
        config_from_dict({"piston": {"u_p": 80.0}, "implicit": {"atol_phi": -1.0}})
    with pytest.raises(ParameterError, match=r"unknown key implicit.slopes"):
        config_from_dict({"piston": {"u_p": 80.0}, "implicit": {"slopes": 0}})
    c = config_from_dict({"piston": {"u_p": 80.0}, "implicit": {"h_max": 5e-7}})
    assert {f.name for f in dataclasses.fields(c.implicit)} == set(L.OPT_NAMES) - {"slopes"}
    assert make_opt(c.implicit)[L.OPT_H_MAX] == 5e-7


# ----------------------------------------------------------------------
# against the steady wave (steady-history drive)
@pytest.fixture(scope="module")
def steady_ref():
    return SteadyReference(U_P, P), steady_history(U_P, P)


def test_steady_history_against_steady_solution(steady_ref):
    """Steady-history drive, 12 mm bed, front to 7 mm, dx = 20 um: D (front
    at 1.7-6 mm) within 1e-5 of steady; per cell (initially 0.2-3 mm in)
    the Eq. 5 rate peak and the cumulative total within 2e-4 of the steady
    solution (same windows: meso_ddt.transient.steady_compare). The
    explicit Strang scheme is at ~1e-3 here (DESIGN 3.1). Energy residual
    <= 1e-5 of the dissipation."""
    ref, table = steady_ref
    dx = 20e-6
    N = int(round(12e-3 / dx))
    x0 = (np.arange(N) + 0.5) * dx
    cells = np.flatnonzero((x0 > 0.2e-3) & (x0 < 3e-3))
    b, t, x, e = record_bulk(steady_history_case(dx, 12e-3, 7 / 12), cells, table)
    sel = (x >= 1.7e-3) & (x <= 6e-3)
    assert sel.sum() > 50
    D = np.polyfit(t[sel], x[sel], 1)[0]
    assert abs(D / ref.D - 1) <= 1e-5, D / ref.D - 1
    c = compare_rates(t, e, x0[cells], ref)
    assert c["peak_err"].max() <= 2e-4, c["peak_err"].max()
    assert c["total_err"].max() <= 2e-4, c["total_err"].max()
    assert abs(b.energy_residual()) <= 2e-5
    assert b.steps * 10 * _h_cfl(b) < b.t          # large steps: >= 10x the CFL step on average


# ----------------------------------------------------------------------
# start-up: the piston face against the explicit scheme
@pytest.mark.slow
@pytest.mark.parametrize("drive", ["impulsive", "ramp"])
def test_face_layer_dissipation_matches_explicit(drive):
    """Impulsive start (280 MPa face shock) and 2 us ramp: the Eq. 5
    dissipation of the first cell and of the first 0.1 mm of material at
    t = 20 us is within 5 % of the explicit scheme at the same dx (20 um),
    deeper layers within 0.5 %."""
    res = {}
    for scheme in ("explicit", "implicit"):
        cfg = {"piston": {"u_p": U_P, "drive": drive, "t_ramp": 2e-6}, "grid": {"length": 8e-3, "dx": 20e-6},
               "run": {"t_end": 20e-6, "front_fraction": 1.0, "scheme": scheme}, "spheres": {"enabled": False}}
        b = initial_bulk(config_from_dict(cfg))
        b.advance(20e-6)
        x0 = (np.arange(b.n) + 0.5) * 20e-6
        res[scheme] = [b.e_diss[0], b.e_diss[x0 < 1e-4].mean(), b.e_diss[(x0 > 1e-4) & (x0 < 1e-3)].mean(),
                       b.e_diss[(x0 > 1e-3) & (x0 < 2e-3)].mean()]
    r = np.array(res["implicit"]) / np.array(res["explicit"]) - 1
    assert np.all(np.abs(r[:2]) <= 0.05), r
    assert np.all(np.abs(r[2:]) <= 5e-3), r


def test_mu_tilde_to_zero_converges_to_equilibrium():
    """Eq. 3 with finite mu_tilde (pt a Newton unknown, eliminated per cell
    with phi) -> the limit pt = max(pt^n, f(phi)): the difference falls
    about linearly with mu_tilde (steps ~100 mu_tilde and more: L-stable)."""
    def run(equilibrium, mu=None):
        d = {"piston": {"u_p": U_P, "drive": "ramp"}, "grid": {"length": 4e-3, "dx": 20e-6},
             "run": {"front_fraction": 1.0, "equilibrium_phi_tilde": equilibrium, "scheme": "implicit"},
             "spheres": {"enabled": False}}
        if mu is not None:
            d["params"] = {"mu_tilde": mu}
        b = initial_bulk(config_from_dict(d))
        b.advance(8e-6)
        return b
    b0 = run(True)
    diffs = []
    for mu in (1e-8, 1e-9, 1e-10):
        b = run(False, mu)
        assert b.t == b0.t
        diffs.append((np.max(np.abs(b.phi - b0.phi)), np.max(np.abs(b.phi_tilde - b0.phi_tilde)),
                      np.max(np.abs(b.e_diss - b0.e_diss) / 3513.8)))
    diffs = np.array(diffs)
    rates = np.log10(diffs[:-1] / diffs[1:])
    assert np.all(rates >= 0.8), (diffs, rates)
    assert np.all(diffs[-1] < 2e-4), diffs


# ----------------------------------------------------------------------
# frozen-system Riemann problems and smooth order (compaction off / walls)
L_R = 1e-3


def _c(rs):
    return float(MODEL.c_s(rs))


def _riemann_l1(left, right, n, **options):
    """L1 errors of u and rho_s (relative to the wave strengths) on n
    equal-mass cells, interface in the middle, boundaries moving with the
    outer states, at half the time the fastest wave needs to reach them."""
    M = 0.5 * L_R * (left[0] * left[2] + right[0] * right[2])
    dm = M / n
    m_c = (np.arange(n) + 0.5) * dm
    m_int = 0.5 * L_R * left[0] * left[2]
    lf = m_c < m_int
    rs = np.where(lf, left[0], right[0])
    u = np.where(lf, left[1], right[1])
    phi = np.where(lf, left[2], right[2])
    x_f = np.concatenate([[0.0], np.cumsum(dm / (rs * phi))])
    E = 0.5 * u ** 2 + MODEL.e_cold(rs)
    slopes = options.pop("slopes", 1.0)
    b0 = ExplicitBulk.of(1.0 / (rs * phi), u, E, phi, phi, x_f, MODEL, dm=dm, mu_c=P.mu_c, mu_tilde=P.mu_tilde, cfl=0.8,
                 order=2, limiter=LIMITERS["vanleer"], compaction=False, drive=0, u_p=left[1], u_wall=right[1])
    b = ImplicitBulk.from_state(b0, options)
    b.opt[L.OPT_SLOPES] = slopes
    Zmax = max(left[0] * left[2] * _c(left[0]), right[0] * right[2] * _c(right[0]))
    t = 0.5 * m_int / (1.3 * Zmax)
    b.advance(t)
    ex = ExactRiemann(left, right, RS0, P.K0, P.n_murnaghan)
    rs_e, u_e, phi_e = ex.sample((m_c - m_int) / t)
    assert np.array_equal(b.phi, phi_e)
    du = max(abs(left[1] - ex.u_star), abs(right[1] - ex.u_star), 1.0)
    drs = max(abs(ex.rho_s_of(ex.P_star / left[2]) - left[0]), abs(ex.rho_s_of(ex.P_star / right[2]) - right[0]))
    return np.mean(np.abs(b.u - u_e)) / du, np.mean(np.abs(b.rho_s - rs_e)) / drs


RIEMANN = {
    "shock-rarefaction-contact": ((1.02 * RS0, 0.0, 0.80), (RS0, 0.0, 0.70)),
    "two-shocks": ((RS0, 100.0, 0.75), (RS0, -100.0, 0.75)),
    "two-rarefactions": ((1.01 * RS0, -40.0, 0.9), (1.01 * RS0, 40.0, 0.9)),
}


@pytest.mark.parametrize("case", list(RIEMANN))
def test_riemann_l1_convergence(case):
    """At one CFL step (cfl_max = 1; the error control does not see the
    acoustics) the implicit scheme converges as the explicit one does
    (tests/transient/test_riemann.py): L1 rate >= 0.8, below 5e-3 at 800 cells and
    < 0.4x its first-order form. At 4 CFL steps it converges at the rate
    of a second-order time integrator smearing a discontinuity at a fixed
    Courant number (-> 2/3), no slower than 0.6."""
    left, right = RIEMANN[case]
    ns = [100, 200, 400, 800]
    e2 = np.array([_riemann_l1(left, right, n, cfl_max=1.0) for n in ns])
    e1 = np.array([_riemann_l1(left, right, n, cfl_max=1.0, slopes=0.0) for n in ns])
    e4 = np.array([_riemann_l1(left, right, n, cfl_max=4.0, t_grow=0.0) for n in ns])
    r2 = np.log2(e2[:-1] / e2[1:])
    r4 = np.log2(e4[:-1] / e4[1:])
    assert np.all(r2[-2:].mean(axis=0) >= 0.8), (e2, r2)
    assert e2[-1].max() < 5e-3
    assert np.all(e2[-1] < 0.4 * e1[-1])
    assert np.all(r4[-2:].mean(axis=0) >= 0.6), (e4, r4)


def test_smooth_second_order():
    """Walls at both ends, smooth cosine perturbation, compaction relaxing:
    L1 order >= 1.8 in u, phi and rho_s with the step a fixed multiple
    (2) of the CFL step (step control off: error norm, energy check)."""
    runs = []
    for n in (100, 200, 400, 800):
        b = ImplicitBulk.from_state(smooth_bulk(n, MODEL, L_R),
                                      dict(cfl_max=2.0, t_grow=0.0, atol_phi=1.0, rtol_w=1e9, eps_E=1e9))
        b.advance(2e-7)
        runs.append(b)
    orders = []
    for q in ("u", "phi", "rho_s"):
        vals = [getattr(b, q) for b in runs]
        e = [np.mean(np.abs(vals[k] - 0.5 * (vals[k + 1][0::2] + vals[k + 1][1::2]))) for k in range(3)]
        orders.append(np.log2(e[-2] / e[-1]))
    assert min(orders) >= 1.8, orders
