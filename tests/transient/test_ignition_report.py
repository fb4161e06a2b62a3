"""Every run's ignition report is right (issue 10, DESIGN 1.6, 3, 8):
a compaction Newton failure in a coupled run stops it as in a bulk-only
run; the front arrives at a cell with its foot (``t_arr``), which is kept
in restart files and written per cell; with the steady-history drive above
~92 m/s (where hot spots ignite ahead of the front's mid-level) every
ignition beyond the start-up length is the steady wave's; ``x_face = 0``
is zero; a run that stops before its wave has formed says so and gives the
local wave speed at the igniting cell; the burnt state of an ignited
sphere is not reported as a peak temperature."""
import copy
import re

import numpy as np
import pytest
import xarray as xr

from meso_ddt.cli import main, transient_summary
from meso_ddt.output import scalars
from meso_ddt.transient import TubeRun
from meso_ddt.transient import state as st
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.drives import steady_history
from meso_ddt.transient.spheres import CELL_STATE, CELL_T_IGN, CELL_TPEAK, CELL_TPEAK_TIME, SPHERE_IGNITED
from meso_ddt.transient.zones import FOOT, WINDOW
from meso_ddt.params import Params

P = Params(solid="murnaghan")
START_UP = 1e-3          # steady-history: the wave is steady within the first mm (DESIGN 3)

# reactive, impulsive start into a 1 mm bed: every cell ignites within 1.5 us
IMPULSIVE = {"params": {"phi0": 0.655}, "piston": {"u_p": 85.6, "drive": "impulsive"},
             "grid": {"length": 1.0e-3, "dx": 2.0e-5}, "run": {"t_end": 1.5e-6},
             "spheres": {"enabled": True, "N": 20, "substeps": 5, "stop": "never"},
             "output": {"frame_every": 0.5e-6}}


def _toml(tmp_path, cfg, name="run.toml"):
    path = tmp_path / name
    path.write_text(config_from_dict(cfg).to_toml())
    return str(path)


def test_newton_failure_in_a_coupled_run_is_a_solver_failure(tmp_path, monkeypatch, capsys):
    """From 0.6 us on the source step's Newton may take one iteration: the
    cells that need more fail. The run stops with a one-line solver
    failure naming the cell, time and step (exit 1), the frames before it
    kept and the file closed with the reason."""
    from meso_ddt.transient.stepper import ExplicitBulk
    orig = ExplicitBulk.step

    def one_iteration(self, t_stop):
        if self.t > 0.6e-6:
            self.s[st.S_NEWTON_MAXIT] = 1
        return orig(self, t_stop)

    monkeypatch.setattr(ExplicitBulk, "step", one_iteration)
    out = str(tmp_path / "fail.nc")
    # the explicit scheme's source step (the implicit one's hard failure: test_implicit.py)
    cfg = dict(IMPULSIVE, run=dict(IMPULSIVE["run"], scheme="explicit"))
    assert main(["run", _toml(tmp_path, cfg), "-q", "-o", out]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    m = re.search(r"solver failure: compaction source step: Newton did not converge in cell (\d+) "
                  r"at t = ([0-9.e+-]+) s, step (\d+)", err)
    assert m, err
    assert 0 <= int(m.group(1)) < 50 and float(m.group(2)) > 0.6e-6 and int(m.group(3)) > 0
    with xr.open_dataset(out) as ds:
        assert list(ds.t_frame.values) == [0.0, 0.5e-6]          # the last good frame is kept
        assert np.isfinite(ds.phi.values).all()
        assert ds.attrs["status"].startswith("stopped: SolverFailure: compaction source step")


@pytest.fixture(scope="module", params=[(95.0, "explicit"), (110.0, "explicit"), (95.0, "implicit"),
                                        (110.0, "implicit")], ids=lambda p: f"{p[0]:g}-{p[1]}")
def steady_history_run(request):
    """Steady-history drive on a 6 mm bed (dx = 20 um, N = 20), front to
    3 mm; no stop at ignition; both bulk schemes (the implicit one's
    mid-level front forms with 2e-3 of speed deviation in its first
    WINDOW/2, which the zones leave out: zones.IgnitionLog.events)."""
    u, scheme = request.param
    cfg = {"params": {"solid": "murnaghan"}, "piston": {"u_p": u, "drive": "steady-history"},
           "grid": {"length": 6e-3, "dx": 20e-6}, "run": {"front_fraction": 0.5, "scheme": scheme},
           "spheres": {"N": 20, "stop": "never"}, "output": {"frame_every": 1.0, "profiles": False}}
    r = TubeRun(cfg, keep_frames=False, drive_table=steady_history(u, P))
    r.run()
    return u, r


def test_steady_history_ignitions_beyond_start_up_are_the_steady_waves(steady_history_run):
    u, r = steady_history_run
    s = r.summary
    t_ign = r.spheres.cells[:, CELL_T_IGN]
    x0 = r.log.x0
    far = np.isfinite(t_ign) & (x0 > START_UP)
    assert far.sum() > 50                                   # 1 mm to ~3 mm ignite
    zones = r.log.cell_zones(t_ign)
    assert np.all(zones[far] == 2), x0[far & (zones != 2)]
    assert s["n_ignited_steady"] >= far.sum()
    # the foot reached every igniting cell before it ignited
    assert np.all(r.log.t_arr[far] < t_ign[far])
    if u == 110.0:
        # the case of the issue: these hot spots ignite ahead of the mid-level
        ht, hx = s["front_history"]
        assert np.all(np.interp(t_ign[far], ht, hx) < x0[far])


def test_t_arr_is_the_arrival_of_the_foot(steady_history_run):
    """t_arr is where phi crosses phi0 + FOOT (phi_f - phi0); the foot
    travels at the steady D (within 0.5 %: it is a low level of the toe and
    settles more slowly than the mid-level)."""
    u, r = steady_history_run
    t_arr, x0 = r.log.t_arr, r.log.x0
    reached = np.isfinite(t_arr)
    n = int(reached.sum())
    assert 150 < n < t_arr.size and reached[:n].all()        # a prefix: beyond 3 mm, short of the wall
    assert np.all(np.diff(t_arr[reached]) >= 0.0)
    assert r.phi_foot == pytest.approx(P.phi0 + FOOT * (r.es.phi_f - P.phi0), rel=1e-14)
    assert np.all(r.bulk.phi[reached] > r.phi_foot) and np.all(r.bulk.phi[~reached] <= r.phi_foot)
    sel = reached & (x0 > START_UP)
    D_foot = np.polyfit(t_arr[sel], x0[sel], 1)[0]
    assert abs(D_foot / r.es.D - 1.0) < 5e-3, D_foot / r.es.D


def test_t_arr_survives_a_restart(tmp_path):
    """Checkpoint at 0.5 us and restart: t_arr (file and run) equals the
    straight run's, bit for bit; cells arrive both before and after the
    checkpoint. Both runs have the same checkpoint_every, as a restart
    requires: the implicit steps land on the restart-file times (they do
    not land on frames, docs/numerics.md)."""
    cfg = copy.deepcopy(IMPULSIVE)
    cfg["output"]["checkpoint_every"] = 0.5e-6
    straight = str(tmp_path / "a.nc")
    a = TubeRun(cfg, output=straight, keep_frames=False)
    a.run()
    part = str(tmp_path / "b.nc")
    first = copy.deepcopy(cfg)
    first["run"]["t_end"] = 0.5e-6
    TubeRun(first, output=part, keep_frames=False).run()
    b = TubeRun(cfg, output=part, keep_frames=False, restart=part + ".restart.nc")
    b.run()
    t = a.log.t_arr
    assert np.isfinite(t).all() and (t < 0.5e-6).sum() > 5 and (t > 0.5e-6).sum() > 5
    np.testing.assert_array_equal(b.log.t_arr, t)
    with xr.open_dataset(straight) as da, xr.open_dataset(part) as db:
        assert da.t_arr.dims == ("cell",) and da.t_arr.attrs["units"] == "s"
        np.testing.assert_array_equal(da.t_arr.values, t)
        np.testing.assert_array_equal(db.t_arr.values, t)
    for k in ("ignition_zone", "ignition_cell", "u_piston_at_ignition", "D_local_over_D_steady",
              "n_ignited_startup", "t_steady"):
        np.testing.assert_equal(b.summary[k], a.summary[k], err_msg=k)


def test_x_face_zero_means_no_face_layer():
    """x_face = 0: the piston-face cell's ignition is no face ignition
    (before, 0 became 4 R)."""
    cfg = copy.deepcopy(IMPULSIVE)
    cfg["spheres"].update(x_face=0.0, stop="any")
    r = TubeRun(cfg)
    ds = r.run()
    s = r.summary
    assert r.log.x_face == 0.0 and s["x_face"] == 0.0 and ds.attrs["x_face"] == 0.0          # a setting: an attribute
    assert s["first_ignition_cell"] == 0 and s["first_ignition_zone"] == "start-up"
    assert s["face_ignited"] == 0 and s["ignited"] == 1 and s["ignition_cell"] == 0
    # the default is still 4 R
    assert TubeRun(IMPULSIVE, keep_frames=False).log.x_face == pytest.approx(4 * Params().R)


def test_ignition_record_names(tmp_path):
    """The per-ignition figures a tube-threshold study reads (DESIGN 8), in
    the summary, the Dataset and the file: time from the piston start,
    distance from the piston, x0, zone, piston speed then, local D/D_steady."""
    out = str(tmp_path / "imp.nc")
    r = TubeRun(IMPULSIVE, output=out)
    ds = r.run()
    s = r.summary
    names = ("ignition_time", "ignition_distance", "ignition_x0", "ignition_zone", "u_piston_at_ignition",
             "D_local_over_D_steady")
    with xr.open_dataset(out) as f:
        for k in names:
            assert k in s and k in scalars(ds) and k in scalars(f), k
            assert scalars(f)[k] == scalars(ds)[k] == s[k], k
        for k in names:          # results are 0-d variables with units, the zone name an attribute
            assert (k in f.variables and f[k].dims == () and f[k].attrs["units"]) != (k == "ignition_zone"), k
        np.testing.assert_array_equal(f.t_arr.values, ds.t_arr.values)
    assert s["u_piston_at_ignition"] == 85.6                    # impulsive: full speed from t = 0
    assert 0.0 < s["ignition_time"] < 1.5e-6 and s["ignition_x0"] > s["x_face"]
    assert s["ignition_distance"] > 0.0
    # overdriven by the impulsive start: D/D_steady > 1 (DESIGN 3)
    assert s["D_local_over_D_steady"] > 1.05
    assert s["ignition_D_local"] == pytest.approx(s["D_local_over_D_steady"] * s["D_steady"], rel=1e-12)


@pytest.fixture(scope="module")
def early_stop():
    """95 m/s with a 20 us ramp: a hot spot ignites while the wave is still
    being driven up (the issue's run, on a 6 mm bed, dx = 20 um, N = 20)."""
    cfg = {"params": {"solid": "murnaghan"}, "piston": {"u_p": 95.0, "drive": "ramp", "t_ramp": 2e-5},
           "grid": {"length": 6e-3, "dx": 20e-6}, "run": {"front_fraction": 0.75},
           "spheres": {"N": 20}, "output": {"frame_every": 1.0, "profiles": False}}
    r = TubeRun(cfg, keep_frames=False)
    r.run()
    return r


def test_early_stop_says_the_wave_had_not_formed(early_stop):
    r = early_stop
    s = dict(r.summary)
    ht, hx = s.pop("front_history")
    assert s["ignited"] == 1 and s["wave_formed"] == 0
    # the fit window of the wave speed reaches back into the ramp
    sel = (hx >= 0.5 * s["x_front"]) & (hx <= s["x_front"])
    assert ht[sel].min() < 2e-5
    assert np.isnan(s["D_measured"]) and np.isnan(s["D_rel_error"])
    text = transient_summary(s)
    assert "the wave had not formed" in text and "no wave speed measured" in text
    assert "wave speed D =" not in text and "phi_f = nan" not in text
    # local wave speed at the igniting cell: the mid-level front's slope
    # around the ignition time (an independent least-squares fit)
    assert s["ignition_D_local_level"] == "mid-level"
    t_ign = s["ignition_time"]
    near = (ht >= t_ign - 0.5 * WINDOW) & (ht <= t_ign + 0.5 * WINDOW) & np.array(r.log.hist_in)
    D_fit = np.polyfit(ht[near], hx[near], 1)[0]
    assert s["ignition_D_local"] == pytest.approx(D_fit, rel=2e-3)
    assert 0.5 < s["D_local_over_D_steady"] < 1.0               # still being driven up
    assert (f"at the igniting cell {s['ignition_cell']}: local wave speed {s['ignition_D_local']:.1f} m/s"
            in text)
    assert f"D/D_steady = {s['D_local_over_D_steady']:.4f}" in text


def test_ignited_spheres_are_no_peaks(early_stop):
    """An ignited sphere ends on the burnt state of the step that crossed
    T_cut; the peaks per zone are those of the spheres that did not ignite,
    and the ignited ones are counted instead."""
    r = early_stop
    s = r.summary
    d = r.spheres.cells
    ignited = d[:, CELL_STATE] == SPHERE_IGNITED
    assert ignited.sum() == s["n_ignited_cells"] > 0
    T_cut = r.cfg.spheres.T_cut
    assert np.all(d[ignited, CELL_TPEAK] > T_cut)                    # what used to be reported
    zones = r.log.cell_zones(np.where(ignited, d[:, CELL_T_IGN], d[:, CELL_TPEAK_TIME]))
    assert s["n_ignited_face"] + s["n_ignited_startup"] + s["n_ignited_steady"] == ignited.sum()
    for k, name in enumerate(("face", "startup", "steady")):
        sel = (zones == k) & ~ignited
        if sel.any():
            assert s[f"T_hat_peak_{name}"] == d[sel, CELL_TPEAK].max() < T_cut
    assert s["T_hat_peak_startup"] < T_cut
    text = transient_summary({k: v for k, v in s.items() if k != "front_history"})
    assert "peak centre T_hat of the spheres that did not ignite" in text
    assert f"ignited spheres: {s['n_ignited_cells']}" in text


def test_transient_figure_leaves_ignited_spheres_out():
    """The hot-spot map and history of a transient file leave out the
    ignited spheres (their burnt state, 4000-4800 K, would dominate) and mark
    where each ignited."""
    from meso_ddt.plotting import fig_transient
    cfg = copy.deepcopy(IMPULSIVE)
    cfg["output"]["frame_every"] = 0.25e-6
    ds = TubeRun(cfg).run()
    ignited = (ds.sphere_state.values == 2).any(axis=0)
    assert ignited.sum() > 10 and float(ds.T_hat_max.max()) > 3000.0
    fig = fig_transient(ds)
    ax_map, ax_hist = fig.axes[2], fig.axes[3]            # panels (c) and (d)
    bed_max = ax_hist.lines[0].get_ydata()
    assert np.nanmax(bed_max) < float(ds.attrs["T_cut"])
    # a small star per ignited cell but those the large stars of the first ignitions mark
    marked = {int(ds[k]) for k in ("first_ignition_cell", "ignition_cell") if int(ds[k]) >= 0}
    stars = [ln for ln in ax_map.lines if ln.get_label() == "ignited (first frame)"]
    assert len(stars) == 1 and len(stars[0].get_xdata()) == ignited.sum() - len(marked)
