"""Steady wave-frame solver against the paper and DESIGN 5 (verification 3)."""
import numpy as np
import pytest

from meso_ddt.output import result, scalars
from meso_ddt.params import Params
from meso_ddt.steady import SteadySolverError, solve, threshold

MURN = Params(solid="murnaghan")


@pytest.fixture(scope="module")
def inert(steady_inert_a):
    return steady_inert_a                 # solve(85.6, inert=True), tests/conftest.py


def test_reference_values_closure_A(inert):
    a = scalars(inert)
    assert a["D"] == pytest.approx(297.50, abs=0.01)
    assert a["phi_f"] == pytest.approx(0.9196, abs=1e-4)
    assert float(inert["T"][-1]) == pytest.approx(302.36, abs=0.02)       # bulk T behind the wave
    assert float(inert.r_c[0]) == pytest.approx(0.930e-6, abs=0.0005e-6)
    assert float(inert.r_c[-1]) == pytest.approx(2.550e-6, abs=0.005e-6)
    assert a["S_hat_peak"] / 1e15 == pytest.approx(0.529, abs=0.01)       # GW/cm^3
    assert a["phi_at_S_hat_peak"] == pytest.approx(0.725, abs=0.01)       # paper: 0.73
    assert a["T_hat_peak"] == pytest.approx(731.9, abs=2.0)               # paper: 735.5


def test_path_reaches_the_end_state(inert):
    assert float(inert.phi[-1]) == pytest.approx(scalars(inert)["phi_f"], rel=1e-6)
    assert float(inert.P_s[-1]) == pytest.approx(scalars(inert)["P_s_f"], rel=1e-5)
    assert float(inert.u[-1]) == pytest.approx(85.6, rel=1e-6)
    # Eq. 25 integrated exactly: r_c^3 - r_c0^3 = r_o^3 rho_s E / P_Y
    p = Params()
    r_o = scalars(inert)["r_o"]
    lhs = inert.r_c.values ** 3 - inert.r_c.values[0] ** 3
    rhs = r_o ** 3 * p.rho_s0 * inert.e_diss.values / p.P_Y
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=1e-30)


def test_deposited_energy_equals_bulk_dissipation(inert):
    """Sphere volume average of c_v (T_hat - T0) = cumulative Eq. 5 (Eq. 20)."""
    p = Params()
    w = np.diff((np.arange(101) / 100.0) ** 3)
    sphere = p.c_v * (inert.T_hat.values @ w - p.T0)
    assert np.max(np.abs(sphere - inert.e_diss.values)) < 1e-7           # J/kg, of ~3500


def test_total_dissipation_equals_energy_jump():
    """Incompressible: e_s jump = P_s jump work minus recoverable B (Eqs. 4-6)."""
    from meso_ddt.model import Model
    p = Params()
    ds = solve(85.6, p, inert=True, record=True)
    a = scalars(ds)
    # Rankine-Hugoniot energy: e_f - e_0 = u_p^2 / 2 (piston into a bed at rest, P0 = 0)
    e_f = float(ds.e_diss[-1]) + Model(p).B(a["phi_f"], float(ds.phi_tilde[-1]))
    assert e_f == pytest.approx(0.5 * 85.6 ** 2, rel=2e-6)


def test_murnaghan_reference_values():
    ds = solve(85.6, MURN, inert=True)
    a = scalars(ds)
    assert a["D"] == pytest.approx(295.955, abs=0.001)
    assert float(ds.e_diss[-1]) == pytest.approx(3513.8, abs=0.1)
    assert a["T_hat_peak"] == pytest.approx(730.22, abs=0.05)
    assert float(ds.r_c[-1]) == pytest.approx(2.5469e-6, abs=0.0001e-6)
    # wave width, 10-90 % of the phi rise
    phi, xi = ds.phi.values, ds.xi.values
    lvl = lambda f: np.interp(a["phi_f"] * 0 + scalars(ds)["phi_f"] * f + (1 - f) * 0.655, phi, xi)
    assert lvl(0.1) - lvl(0.9) == pytest.approx(2.238e-3, abs=0.005e-3)


def test_grid_convergence_in_N():
    """Inert peak T_hat converges at second order in the radial cells."""
    T = np.array([result(solve(85.6, inert=True, N=N, rtol=1e-6, atol=1e-5, record=False), "T_hat_peak")
                  for N in (50, 100, 200)])
    order = np.log2((T[1] - T[0]) / (T[2] - T[1]))
    assert 1.8 < order < 2.3, (T, order)
    # Richardson extrapolation: the N = 100 value is within 0.5 K of the limit
    assert abs(T[2] + (T[2] - T[1]) / 3 - T[1]) < 0.5


def test_numba_and_scipy_paths_agree_inert(inert):
    sp = solve(85.6, inert=True, method="scipy", record=False)
    assert scalars(sp)["T_hat_peak"] == pytest.approx(scalars(inert)["T_hat_peak"], abs=0.5)
    assert scalars(sp)["S_hat_peak"] == pytest.approx(scalars(inert)["S_hat_peak"], rel=2e-3)


@pytest.mark.slow
def test_numba_and_scipy_thresholds_agree():
    nb = threshold(tol=0.005)
    sc = threshold(tol=0.005, lo=85.0, hi=86.5, method="scipy")
    assert sc.u_p_threshold == pytest.approx(nb.u_p_threshold, abs=0.02)


def test_reference_thresholds(steady_threshold_a):
    assert steady_threshold_a.u_p_threshold == pytest.approx(85.59, abs=0.05)
    assert threshold(Params(R=2.5e-6)).u_p_threshold == pytest.approx(385.7, abs=1.0)


def test_murnaghan_threshold():
    assert threshold(MURN).u_p_threshold == pytest.approx(85.79, abs=0.02)


def test_threshold_bracket_is_honest(steady_threshold_a):
    r = steady_threshold_a                # threshold(tol=0.01): tol's default
    assert r.u_p_hi - r.u_p_lo <= 0.01
    assert result(solve(r.u_p_hi, record=False), "ignited") == 1
    assert result(solve(r.u_p_lo, record=False), "ignited") == 0


def test_threshold_does_not_depend_on_T_cut():
    a = threshold(T_cut=1500.0, lo=85.0, hi=86.5, tol=0.005)
    b = threshold(T_cut=2500.0, lo=85.0, hi=86.5, tol=0.005)
    assert abs(a.u_p_threshold - b.u_p_threshold) <= 0.005


def test_ignition_is_sustained_combustion():
    ds = solve(86.0, T_cut=3000.0)
    assert scalars(ds)["ignited"] == 1
    ds_lo = solve(85.4)
    assert scalars(ds_lo)["ignited"] == 0
    assert float(ds_lo["lam"].max()) < 1e-2          # a quenched hot spot leaves lam tiny


def test_step_failure_raises_instead_of_no_ignition():
    # steps may not shrink below 0.1 us: the hot spot's runaway cannot be followed
    with pytest.raises(SteadySolverError, match="step failure"):
        solve(86.0, h_min=1e-7, h0=1e-7, record=False)
    with pytest.raises(SteadySolverError, match="step failure"):
        threshold(h_min=1e-7, h0=1e-7, lo=80.0, hi=90.0)


def test_dense_murnaghan_bed_threshold_stays_below_the_highest_admissible_speed():
    """phi0 = 0.9 with the Murnaghan solid: the default bracket (hi = 1000
    m/s) lies beyond D = 0.95 c_s0; the bisection caps it at the highest
    admissible speed instead of failing (issue 12 §3)."""
    from meso_ddt.model import Model
    from meso_ddt.steady import end_state, threshold
    from meso_ddt.steady.problem import max_speed
    p = Params(solid="murnaghan", phi0=0.9)
    u_max = max_speed(p)
    assert end_state(u_max, p).D == pytest.approx(0.95 * float(Model(p).c_s(p.rho_s0)), rel=1e-9)
    assert u_max < 1000.0
    r = threshold(p, N=50, tol=0.5)
    assert r.u_p_hi - r.u_p_lo <= 0.5 and r.u_p_hi < u_max
    assert max_speed(Params()) == float("inf")          # incompressible: no bound
