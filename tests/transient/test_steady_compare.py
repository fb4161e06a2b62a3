"""Transient vs steady (DESIGN 4.5): with the steady-history drive the wave
is the steady solver's; with the default ramp it becomes it; the Eq. 5
dissipation far from the piston is the steady total; mu_tilde -> 0 gives
the equilibrium limit."""
import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from meso_ddt.params import Params
from meso_ddt.steady.endstate import end_state
from helpers import simulate
from meso_ddt.transient.drives import steady_history
from helpers import CLOSURES

P = Params(solid="murnaghan")
U_P = 85.6
ES = end_state(U_P, P)


@pytest.fixture(scope="module", params=CLOSURES)
def steady(request):
    """The steady solution at U_P for every registered closure (Murnaghan
    solid), aligned at its phi mid-level; its steady-history drive table."""
    from meso_ddt.steady import solve
    p = Params(closure=request.param, solid="murnaghan")
    es = end_state(U_P, p)
    phi_mid = 0.5 * (p.phi0 + es.phi_f)
    ds = solve(U_P, params=p, inert=True, N=8, h_max=1e-8, t_obs=60e-6)
    xi, phi = ds.xi.values[::-1], ds.phi.values[::-1]       # increasing xi
    cs = CubicSpline(xi, phi)
    i = np.argmin(np.abs(phi - phi_mid))
    xi_mid = brentq(lambda z: cs(z) - phi_mid, xi[max(i - 3, 0)], xi[min(i + 3, xi.size - 1)])
    return {"closure": request.param, "P": p, "es": es, "ds": ds, "cs": cs, "xi_mid": xi_mid,
            "xi_max": xi[-1], "table": steady_history(U_P, p)}


def _cfg(drive, dx, length, ff, closure="A", **run):
    return {"params": {"closure": closure},
            "piston": {"u_p": U_P, "drive": drive}, "grid": {"length": length, "dx": dx},
            "run": {"front_fraction": ff, "scheme": "explicit", **run}, "output": {"frame_every": 1.0},
            "spheres": {"enabled": False}}     # bulk only (the spheres: test_spheres, test_coupled_steady)


def _profile_error(b, s, steady):
    """max |phi - phi_steady| over the wave, aligned at the mid-level of phi:
    from 4 mm behind to 1.5 mm ahead of the front (steady solution's start
    is ~4.2 mm ahead)."""
    x, phi = b.x, b.phi
    xf = s["x_front"]
    sel = (x > xf - 4e-3) & (x < xf + 1.5e-3)
    return np.max(np.abs(phi[sel] - steady["cs"](x[sel] - xf + steady["xi_mid"])))


@pytest.fixture(scope="module")
def history_runs(steady):
    """Steady-history drive, 12 mm bed, front to 6 mm (toe > 4 mm from the
    wall), dx = 20 and 10 um."""
    out = {}
    for dx in (20e-6, 10e-6):
        _, s, b = simulate(_cfg("steady-history", dx, 12e-3, 0.5, steady["closure"]), keep_frames=False,
                           drive_table=steady["table"])
        out[dx] = (s, b)
    return out


@pytest.mark.slow
def test_steady_history_wave_speed_and_profile(history_runs, steady):
    errs = {}
    for dx, (s, b) in history_runs.items():
        ht, hx = s["front_history"]
        sel = (hx >= 1.7e-3) & (hx <= s["x_front"])
        D = np.polyfit(ht[sel], hx[sel], 1)[0]
        assert abs(D / steady["es"].D - 1) <= 1e-4, (dx, D)
        errs[dx] = _profile_error(b, s, steady)
    assert errs[10e-6] <= 1e-4, errs
    order = np.log2(errs[20e-6] / errs[10e-6])
    assert order >= 1.8, (errs, order)


@pytest.mark.slow
def test_steady_history_end_state(steady):
    """Behind the wave (cells next to the piston, which have followed the
    whole steady history for > 40 us) phi_f and P_s are the steady end state."""
    _, s, b = simulate(_cfg("steady-history", 20e-6, 14e-3, 0.65, steady["closure"]), keep_frames=False,
                       drive_table=steady["table"])
    P, ES = steady["P"], steady["es"]
    assert b.t > 40e-6
    sel = slice(3, 15)
    assert abs(b.phi[sel].mean() / ES.phi_f - 1) <= 1e-4
    assert abs(b.P_s()[sel].mean() / ES.P_s_f - 1) <= 1e-4
    # away from the piston (initially 1.5-3 mm in, > 4 mm behind the front)
    # the cells have taken up the steady total of Eq. 5 (3513.8 J/kg)
    x0 = (np.arange(b.V.size) + 0.5) * b.dm / (P.rho_s0 * P.phi0)
    far = (x0 > 1.5e-3) & (x0 < 3e-3)
    assert np.all(b.x[far] < s["x_front"] - 4e-3)
    e_total = float(steady["ds"].e_diss.values[-1])
    if steady["closure"] == "A":
        assert abs(e_total / 3513.8 - 1) < 2e-5          # DESIGN 5
    assert np.allclose(b.e_diss[far], e_total, rtol=2e-3)


@pytest.fixture(scope="module")
def ramp_run():
    """Default 2 us ramp on a 20 mm bed until the front passes 16 mm
    (dx = 20 um: the wave speed is resolved to < 1e-4 there)."""
    _, s, b = simulate(_cfg("ramp", 20e-6, 20e-3, 0.8), keep_frames=False)
    return s, b


@pytest.mark.slow
def test_ramp_wave_speed(ramp_run):
    s, b = ramp_run
    ht, hx = s["front_history"]
    sel = (hx >= 10e-3) & (hx <= 16e-3)
    assert sel.sum() > 50
    D = np.polyfit(ht[sel], hx[sel], 1)[0]
    assert abs(D / ES.D - 1) <= 2e-3, D


@pytest.mark.slow
def test_ramp_dissipation_far_from_piston(ramp_run):
    """Total Eq. 5 dissipation per unit mass in cells far from the piston
    (initially 7-10 mm into the bed: past the start-up zone, which takes
    up to 1.3x near the piston and 1.02x at 4 mm, and > 4 mm behind the
    front at the end) is the steady value, 3513.8 J/kg (DESIGN 5), within 0.2 %."""
    s, b = ramp_run
    x0 = (np.arange(b.V.size) + 0.5) * b.dm / (P.rho_s0 * P.phi0)   # initial positions
    sel = (x0 > 7e-3) & (x0 < 10e-3)
    assert np.all(b.x[sel] < s["x_front"] - 4e-3)
    assert np.allclose(b.e_diss[sel], 3513.8, rtol=2e-3), (b.e_diss[sel].min(), b.e_diss[sel].max())


def test_mu_tilde_to_zero_converges_to_equilibrium():
    """Eq. 3 with finite mu_tilde -> the limit phi_tilde = max(phi_tilde, f):
    the difference falls (about linearly) as mu_tilde falls."""
    base = _cfg("ramp", 20e-6, 4e-3, 1.0, t_end=8e-6)
    _, s0, b0 = simulate(base, keep_frames=False)
    diffs = []
    for mu in (1e-8, 1e-9, 1e-10):
        cfg = _cfg("ramp", 20e-6, 4e-3, 1.0, t_end=8e-6, equilibrium_phi_tilde=False)
        cfg["params"] = {"mu_tilde": mu}
        _, s, b = simulate(cfg, keep_frames=False)
        assert b.t == b0.t
        diffs.append((np.max(np.abs(b.phi - b0.phi)), np.max(np.abs(b.phi_tilde - b0.phi_tilde)),
                      np.max(np.abs(b.e_diss - b0.e_diss) / 3513.8)))
    diffs = np.array(diffs)
    rates = np.log10(diffs[:-1] / diffs[1:])       # per decade of mu_tilde
    assert np.all(rates >= 0.8), (diffs, rates)
    assert np.all(diffs[-1] < 2e-4), diffs
