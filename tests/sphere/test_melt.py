"""Melting in the hot-spot sphere (docs/melting.md): the enthalpy form
``H = T + (L_melt/c_v) f`` of the sphere kernel against exact solutions
(a uniformly heated sphere without conduction, the planar two-phase
Neumann problem), the energy identities with ``L f`` to round-off, and
``melt = "off"`` / ``L_melt = 0`` bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import erfc

from meso_ddt import Params
from meso_ddt.params import ParameterError
from meso_ddt.sphere import layout as L
from meso_ddt.sphere import make_grid, settings
from meso_ddt.sphere.driver import sphere_step_melt
from meso_ddt.sphere.grid import make_slab_grid
from meso_ddt.sphere.linalg import factor_conduction
from meso_ddt.sphere.melt import T_of_H, melt_fraction
from meso_ddt.sphere.stage import C_STAGE, GAMMA
from meso_ddt.steady import solve

LATENT = Params(melt="latent")


class Stepper:
    """Fixed steps of the melting sphere driver on grid ``g`` with a
    deposit at the rate ``e_rate`` (J kg-1 s-1) spread over the whole
    sphere (``r_c = r_o``)."""

    def __init__(self, g, sp, h, e_rate=0.0):
        n = g.N
        self.g, self.sp = g, sp
        self.F = np.empty((3, n))
        self.wk = np.empty((L.N_WORK, n))
        self.bufs = np.empty((L.N_BUF, n))
        self.res = np.zeros(L.N_RES)
        self.stp = np.zeros(L.N_STP)
        self.stp[L.STP_H] = h
        self.stp[L.STP_DE1] = GAMMA * h * e_rate
        self.stp[L.STP_DE] = h * e_rate
        self.stp[[L.STP_SIG0, L.STP_SIG1, L.STP_SIG2]] = 1.0
        factor_conduction(C_STAGE * h, g.g, self.F)

    def step(self, H, lam):
        self.res[L.RES_PEAK] = -np.inf
        assert sphere_step_melt(H, lam, self.stp, self.g.g, self.F, self.sp, self.wk, self.bufs, self.res)


def test_params_ranges():
    assert Params().melt == "off"
    with pytest.raises(ParameterError, match="melt = 'liquid' is not allowed"):
        Params(melt="liquid")
    with pytest.raises(ParameterError, match="L_melt"):
        Params(L_melt=-1.0)
    assert Params(dTm_dP=6e-8).T_m == pytest.approx(553.0 + 6e-8 * 3 * 0.37e9)


def test_T_of_H_is_piecewise_linear_and_reversible():
    Lc = 157.0
    for H, T, f in [(500.0, 500.0, 0.0), (553.0, 553.0, 0.0), (600.0, 553.0, 47.0 / Lc),
                    (553.0 + Lc, 553.0, 1.0), (800.0, 800.0 - Lc, 1.0)]:
        assert T_of_H(H, 553.0, Lc) == T
        assert melt_fraction(H, 553.0, Lc) == pytest.approx(f, rel=1e-15)
        assert T + Lc * f == pytest.approx(H, rel=1e-15)


@pytest.mark.parametrize("dTm_dP", [0.0, 6e-8])
def test_plateau_at_T_melt_lasts_rho_L_over_S_hat(dTm_dP):
    """k = 0, uniform deposit at a constant rate: every cell heats at
    S_hat/(rho c_v), stays at T_m (T_melt + dTm_dP P_Y) for exactly
    rho L_melt / S_hat, then heats again; the temperature follows the exact
    piecewise-linear history at every step to round-off."""
    p = Params(melt="latent", k=0.0, dTm_dP=dTm_dP)
    g = make_grid(8, 13.76e-6, p.alpha)
    e_rate = 1.0e8                           # J kg-1 s-1, S_hat = rho_s0 e_rate
    S_hat = p.rho_s0 * e_rate
    h = 1.0e-4
    st = Stepper(g, settings(p, inert=True, max_level=0, melt_ok=True), h, e_rate)
    H = np.full(g.N, p.T0)
    lam = np.zeros(g.N)
    t1 = p.c_v * (p.T_m - p.T0) / e_rate     # reaches T_melt
    t2 = t1 + p.rho_s0 * p.L_melt / S_hat    # leaves it
    T_hist = []
    for n in range(1, 101):
        st.step(H, lam)
        t = n * h
        exact = p.T0 + e_rate * min(t, t1) / p.c_v + e_rate * max(t - t2, 0.0) / p.c_v
        T = [T_of_H(x, p.T_m, p.L_melt / p.c_v) for x in H]
        assert np.ptp(T) == 0.0
        assert T[0] == pytest.approx(exact, abs=1e-9)
        T_hist.append(T[0])
    T_hist = np.array(T_hist)
    t = h * np.arange(1, 101)
    on = T_hist == p.T_m
    assert on.sum() == math.floor(t2 / h) - math.ceil(t1 / h) + 1    # the steps inside the plateau
    # the ends from the heating lines before and after it
    j0 = np.flatnonzero(on)[0] - 1
    j1 = np.flatnonzero(on)[-1] + 1
    start = t[j0] + (p.T_m - T_hist[j0]) * p.c_v / e_rate
    end = t[j1] - (T_hist[j1] - p.T_m) * p.c_v / e_rate
    assert end - start == pytest.approx(p.rho_s0 * p.L_melt / S_hat, rel=1e-10)


@pytest.mark.parametrize("melt_rate", [0.0, 10.0])
def test_melt_rate_scales_the_reaction_in_molten_material(melt_rate):
    """k = 0, no deposit: over one short step a molten cell reacts
    melt_rate times as fast as with melt_rate = 1, a half-molten one
    (1 + melt_rate)/2 times, a solid one as fast."""
    base = Params(melt="latent", k=0.0, T_melt=900.0, q=1500.0)     # heat release 1 K per unit lam
    Lc = base.L_melt / base.c_v
    H0 = np.array([890.0, base.T_m + 0.5 * Lc, 910.0 + Lc])     # solid, half molten, molten
    g = make_grid(3, 13.76e-6, 0.0)
    h = 1e-8 / (C_STAGE * base.z * math.exp(-base.T_a / 890.0))   # ch k ~ 1e-8: lam linear in k
    dlam = {}
    for m in (1.0, melt_rate):
        p = base.replace(melt_rate=m)
        st = Stepper(g, settings(p, max_level=0, melt_ok=True), h)
        H, lam = H0.copy(), np.zeros(3)
        st.step(H, lam)
        dlam[m] = lam
    ratio = dlam[melt_rate] / dlam[1.0]
    assert dlam[1.0].min() > 0.0
    assert ratio == pytest.approx([1.0, 0.5 * (1.0 + melt_rate), melt_rate], rel=1e-5)


def _neumann_lambda(Lc, T1, T_m, T2):
    """Root of Lc sqrt(pi) lam = exp(-lam^2) [(T1 - T_m)/erfc(-lam) - (T_m - T2)/erfc(lam)]
    (Carslaw & Jaeger 11.2; equal properties in both phases)."""
    return brentq(lambda x: Lc * math.sqrt(math.pi) * x - math.exp(-x * x) * (
        (T1 - T_m) / erfc(-x) - (T_m - T2) / erfc(x)), 1e-9, 10.0)


def _stefan_error(n_per_ro, steps=800):
    """Planar two-phase Neumann problem on a slab with ``n_per_ro`` cells per
    r_o of the default sphere (100 is the default resolution): liquid at
    T1 on the left half, solid at T2 on the right. Returns the largest
    relative error of the front X = 2 lam sqrt(alpha t) (from the molten
    volume) over the last three quarters of the run, and the relative
    change of the energy sum w H."""
    p = LATENT
    Lc = p.L_melt / p.c_v
    T1, T2 = 1500.0, 400.0
    lam_s = _neumann_lambda(Lc, T1, p.T_m, T2)
    dx0 = 13.76e-6 / 100
    X_end = 40.0 * dx0                               # the front moves 40 default cells
    t_end = (X_end / (2.0 * lam_s)) ** 2 / p.alpha
    half = 4.0 * dx0 * math.ceil((X_end + 5.0 * math.sqrt(p.alpha * t_end)) / (4.0 * dx0))
    N = int(round(2.0 * half / 13.76e-6 * n_per_ro))
    g = make_slab_grid(N, 2.0 * half, p.alpha)
    h = t_end / steps
    st = Stepper(g, settings(p, inert=True, max_level=20, melt_ok=True), h)
    H = np.where(g.r < half, T1 + Lc, T2)
    lam = np.zeros(N)
    E0 = H @ g.w
    err = 0.0
    for n in range(1, steps + 1):
        st.step(H, lam)
        if n > steps // 4:
            f = np.array([melt_fraction(x, p.T_m, Lc) for x in H])
            X = 2.0 * half * (f @ g.w) - half
            X_exact = 2.0 * lam_s * math.sqrt(p.alpha * n * h)
            err = max(err, abs(X - X_exact) / X_exact)
    return err, abs(H @ g.w - E0) / E0


def test_neumann_melt_front():
    """Front to 1 % at the default resolution, converging with N, and the
    energy of the slab (zero flux at both ends) unchanged to round-off."""
    errs = {}
    for n in (100, 200, 400):
        errs[n], dE = _stefan_error(n)
        assert dE < 1e-12
    assert errs[100] < 0.01
    assert errs[400] < errs[200] < errs[100]


def _energy_defect(ds, p):
    """c_v (T + Lc f_melt) - q lam - (c_v T0 + e_diss - e_withheld) along the path (J/kg)."""
    e = p.c_v * ds["T"].values + p.L_melt * ds["f_melt"].values - p.q * ds["lam"].values
    return e - (p.c_v * p.T0 + ds["e_diss"].values - ds["e_withheld"].values)


@pytest.mark.parametrize("p", [LATENT, Params(melt="cap"), Params(melt="latent", melt_rate=10.0)],
                         ids=["latent", "cap", "latent_rate10"])
def test_steady_energy_identity_with_latent_heat(p):
    ds = solve(85.6, p)
    assert ds["f_melt"].max() > 0.0
    assert np.abs(_energy_defect(ds, p)).max() < 1e-10 * p.c_v * p.T0
    if p.melt == "cap":
        assert ds["e_withheld"].values[-1] > 0.0
    else:
        assert ds["e_withheld"].values[-1] == 0.0


def test_latent_melts_and_refreezes():
    ds = solve(85.6, LATENT, inert=True)
    assert float(ds["f_melt_peak"]) > 0.0 and float(ds["r_melt_peak"]) > 0.0
    assert ds["f_melt"].values[-1] == 0.0 and ds["r_melt"].values[-1] == 0.0
    assert float(ds["T_hat_peak"]) < float(solve(85.6, inert=True, record=False)["T_hat_peak"])
    # the overview draws the molten radius on the T_hat(xi, r) map
    from meso_ddt.figures.steady import fig_steady
    labels = [ln.get_label() for ln in fig_steady(ds).axes[6].get_lines()]
    assert any("molten radius" in s for s in labels)


def test_cap_pins_the_centre_at_T_melt():
    ds = solve(85.6, Params(melt="cap"), inert=True)
    assert float(ds["T_hat_peak"]) == pytest.approx(553.0, abs=0.05)


def _forced_melt_path(u_p, p, inert, N=40):
    """The melting twin of the steady kernel with melting forced on (the
    settings would run latent with L_melt = 0 as off): (status, scalars)."""
    from meso_ddt.steady import path
    from meso_ddt.steady.solver import _options, setup
    o = _options(N, {})
    prob = setup(u_p, p, N, o.start_offset)
    sp = settings(p, inert=inert, T_cut=o.T_cut, max_level=0, melt_ok=True)
    sp[L.SP_MELT] = L.MELT_LATENT
    ct = np.zeros(path.N_CT)
    ct[path.CT_T_INIT], ct[path.CT_PHI_START], ct[path.CT_PHI_MID] = p.T0, prob.phi_start, prob.phi_mid
    ct[path.CT_T_OBS], ct[path.CT_H0], ct[path.CT_H_MIN], ct[path.CT_H_MAX] = o.t_obs, o.h0, o.h_min, o.h_max
    ct[path.CT_MAX_STEPS], ct[path.CT_JH] = o.max_steps, o.jh
    status, scal, *_ = path.march_melt(prob.grid.g, sp, prob.bc, prob.model.m, ct)
    return status, scal


def test_L_melt_zero_is_the_model_without_melting():
    """melt = latent with L_melt = 0 (and melt_rate = 1) runs as off, bit
    for bit; the melting kernels themselves, forced on, agree with it to
    the solver tolerances (inert peak; reactive: the same outcome, ignition
    at the same time)."""
    zero = Params(melt="latent", L_melt=0.0)
    for inert in (True, False):
        off = solve(85.6, N=40, inert=inert)
        same = solve(85.6, zero, N=40, inert=inert)
        for v in off.data_vars:
            np.testing.assert_array_equal(off[v].values, same[v].values, err_msg=v)
        status, scal = _forced_melt_path(85.6, zero, inert)
        assert bool(status in (1, 2)) == bool(off["ignited"])
        if inert:
            assert scal[2] == pytest.approx(float(off["T_hat_peak"]), rel=1e-5)
        else:
            assert scal[7] == pytest.approx(float(off["t_ignition"]), rel=1e-3)


def test_settings_refuse_melting_without_the_twins():
    with pytest.raises(ParameterError, match="melt = 'latent' is not available"):
        settings(LATENT)


@pytest.mark.slow
@pytest.mark.parametrize("R, u_inert", [(25e-6, 85.6), (50e-6, 61.3)], ids=["25um", "50um"])
def test_numba_and_scipy_paths_agree_latent(R, u_inert):
    """The Numba path against the independent SciPy path (method of lines
    on the enthalpy form, BDF, the cap factor at each instant): the inert
    centre peak, and the threshold bracket (SciPy quiet 0.1 m/s below it,
    igniting 0.1 m/s above) at two grain sizes."""
    from meso_ddt.steady import ignites, threshold
    p = Params(melt="latent", R=R)
    nb = solve(u_inert, p, inert=True, record=False)
    sc = solve(u_inert, p, inert=True, record=False, method="scipy")
    assert float(nb["T_hat_peak"]) > p.T_m
    assert float(sc["T_hat_peak"]) == pytest.approx(float(nb["T_hat_peak"]), abs=0.5)
    assert float(sc["f_melt_peak"]) == pytest.approx(float(nb["f_melt_peak"]), rel=0.05)
    r = threshold(p, lo=0.5 * u_inert, hi=2.0 * u_inert)
    assert not ignites(r.u_p_lo - 0.1, p, method="scipy")
    assert ignites(r.u_p_hi + 0.1, p, method="scipy")


def test_melt_state_is_the_outer_edge_of_the_melt():
    """melt_state: the volume-averaged melt fraction, and the molten radius
    placed in the outermost melting cell by volume (a molten ball of three
    cells and a quarter of the fourth: r_m^3 = r_3^3 + (r_4^3 - r_3^3)/4)."""
    from meso_ddt.sphere.melt import melt_state
    g = make_grid(10, 1.0, 1.0)
    Lc = 100.0
    H = np.full(10, 300.0)
    H[:3] = 700.0                    # molten
    H[3] = 553.0 + 0.25 * Lc         # a quarter molten
    f_avg, r_m = melt_state(H, g.a, g.b, 553.0, Lc)
    assert f_avg == pytest.approx(g.b[2] + 0.25 * g.w[3], rel=1e-14)
    assert r_m == pytest.approx((g.a[3] + 0.25 * g.w[3]) ** (1.0 / 3.0), rel=1e-14)
    assert melt_state(np.full(10, 300.0), g.a, g.b, 553.0, Lc) == (0.0, 0.0)
