"""Ignition in the tube (issue 4, DESIGN 1.6, 3): with the steady-history
drive the transient threshold for cells beyond 1 mm is the steady
solver's (Murnaghan, N = 100: 85.79 m/s); an impulsive start at that
speed overheats the hot spots near the piston; sub-stepping and cell
skipping do not change peaks or thresholds."""
import numpy as np
import pytest

from meso_ddt.params import Params
from helpers import simulate
from meso_ddt.transient.drives import steady_history
from meso_ddt.transient.spheres import CELL_TMAX, CELL_TPEAK
from meso_ddt.transient.threshold import ignites, threshold

P = Params(solid="murnaghan")
STEADY_THRESHOLD = 85.79          # steady solver, Murnaghan, N = 100 (85.792)
BRACKET = (85.74, 85.84)


def _base(dx, k=20, skip=True, length=8e-3, scheme="explicit"):
    """8 mm bed, front to 4.8 mm: the cells 1-2.5 mm from the piston have
    passed their ignition window (ignition comes ~2.7 us after the front)."""
    return {"piston": {"drive": "steady-history"}, "grid": {"length": length, "dx": dx},
            "run": {"front_fraction": 0.6, "scheme": scheme},
            "spheres": {"N": 100, "substeps": k, "skip": skip}}


@pytest.fixture(scope="module")
def steady_threshold():
    from meso_ddt.steady import threshold as st
    r = st(P, N=100, tol=0.002, lo=85.7, hi=85.9)
    return r.u_p_threshold


@pytest.fixture(scope="module")
def threshold_20um():
    return threshold(_base(20e-6), *BRACKET, tol=0.005, x_face=1e-3)


def test_transient_threshold_20um(threshold_20um, steady_threshold):
    assert steady_threshold == pytest.approx(STEADY_THRESHOLD, abs=0.005)
    r = threshold_20um
    assert r.u_p_hi - r.u_p_lo <= 0.005
    assert abs(r.u_p_threshold - steady_threshold) <= 0.05, (r.u_p_threshold, steady_threshold)


def test_implicit_threshold_20um(steady_threshold):
    """The implicit scheme (issue 13): the tube threshold beyond 1 mm at
    dx = 20 um is the steady one within 0.02 m/s (explicit: 0.05 m/s)."""
    r = threshold(_base(20e-6, scheme="implicit"), *BRACKET, tol=0.005, x_face=1e-3)
    assert r.u_p_hi - r.u_p_lo <= 0.005
    assert abs(r.u_p_threshold - STEADY_THRESHOLD) <= 0.02, r.u_p_threshold
    assert abs(r.u_p_threshold - steady_threshold) <= 0.02, (r.u_p_threshold, steady_threshold)


@pytest.mark.slow
def test_transient_threshold_10um(steady_threshold):
    r = threshold(_base(10e-6), *BRACKET, tol=0.005, x_face=1e-3)
    assert abs(r.u_p_threshold - steady_threshold) <= 0.02, (r.u_p_threshold, steady_threshold)


def test_substeps_and_skipping_keep_the_threshold(threshold_20um):
    """The plain path (one sphere step per hydro step, no skipping) and
    k = 50 with skipping: thresholds (bisection to 0.0025 m/s around the
    k = 20 one) within 0.005 m/s of each other and of k = 20."""
    r = threshold_20um
    lo, hi = r.u_p_threshold - 0.01, r.u_p_threshold + 0.01
    thr = {}
    for k, skip in ((1, False), (50, True)):
        t = threshold(_base(20e-6, k, skip), lo, hi, tol=0.0025, x_face=1e-3, check_bracket=False)
        assert lo < t.u_p_threshold < hi
        thr[k] = t.u_p_threshold
    assert abs(thr[50] - thr[1]) <= 0.005, thr
    assert abs(r.u_p_threshold - thr[1]) <= 0.005, (r.u_p_threshold, thr)


def test_substeps_and_skipping_keep_the_peak():
    """Inert, steady-history: peak centre T_hat of every cell within 0.05 K
    of the plain path for k = 20 and 50 with skipping."""
    tab = steady_history(85.6, P)
    peaks = {}
    for k, skip in ((1, False), (20, True), (50, True)):
        cfg = {"piston": {"u_p": 85.6, "drive": "steady-history"}, "grid": {"length": 6e-3, "dx": 20e-6},
               "run": {"front_fraction": 0.6, "scheme": "explicit"},
               "spheres": {"N": 100, "inert": True, "substeps": k, "skip": skip},
               "output": {"frame_every": 1.0, "profiles": False}}
        _, s, b = simulate(cfg, keep_frames=False, drive_table=tab)
        # cells whose peak the wave has passed (1 mm behind the front)
        done = b.x < s["x_front"] - 1e-3
        peaks[(k, skip)] = (b.spheres.cells[:, CELL_TPEAK].copy(), done)
    ref, done = peaks[(1, False)]
    assert ref[done].min() > 700.0 and done.sum() > 50
    for key, (pk, _) in peaks.items():
        assert np.max(np.abs(pk - ref)[done]) <= 0.05, (key, np.max(np.abs(pk - ref)[done]))


@pytest.mark.slow
def test_impulsive_start_overheats_near_piston(steady_threshold):
    """Reactive, impulsive drive at the steady threshold speed: the cells
    near the piston reach a higher peak T_hat than the steady wave gives
    (the start-up overshoot is physical); they ignite."""
    from meso_ddt.steady import solve
    u = round(steady_threshold, 2)
    T_steady = float(solve(u, params=P, inert=True, N=40).T_hat_peak)
    cfg = {"piston": {"u_p": u, "drive": "impulsive"}, "grid": {"length": 3e-3, "dx": 20e-6},
           "run": {"t_end": 6e-6}, "spheres": {"N": 40, "stop": "never"},
           "output": {"frame_every": 1.0, "profiles": False}}
    _, s, b = simulate(cfg, keep_frames=False)
    x0 = (np.arange(b.V.size) + 0.5) * 20e-6
    near = x0 < 0.5e-3
    d = b.spheres.cells
    hottest = np.maximum(d[:, CELL_TPEAK], d[:, CELL_TMAX])      # an ignited sphere is frozen at > T_cut
    assert np.all(hottest[near] > T_steady + 100.0)
    assert s["first_ignition_zone"] == "face"
    # beyond the face the wave that heated them was still forming
    assert s["ignition_zone"] == "start-up"
    assert not np.isfinite(s["t_steady"]) or s["t_steady"] > 1e-6


def test_steady_history_ignition_is_the_steady_waves(steady_threshold):
    """Above the threshold with the steady-history drive the wave is steady
    (|D/D_steady - 1| <= 1e-3) within the first 2 mm, and hot spots it
    passed from then on ignite as steady-wave ignition."""
    cfg = _base(20e-6)
    cfg["piston"]["u_p"] = round(steady_threshold + 0.3, 2)
    cfg["spheres"]["stop"] = "never"
    cfg["output"] = {"frame_every": 1.0, "profiles": False}
    _, s, b = simulate(cfg, keep_frames=False)
    assert s["x_front_steady"] < 2e-3, s["x_front_steady"]
    assert s["n_ignited_steady"] > 0                # a steady-wave hot spot ignited
    assert s["T_hat_peak_steady"] < 1500.0          # peaks: spheres that did not ignite
    assert s["ignition_zone"] in ("start-up", "steady-wave")
