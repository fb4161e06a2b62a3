"""The ignition map (README, "Transient studies"): a 2-D transient sweep of
piston speed by ramp acceleration on a small tube whose base gives no
acceleration (the swept one replaces its ramp time). Every map cell is the
single run at that speed and acceleration, the hatched region is exactly
the runs that did not ignite, the file passes the CF checker, and
``meso-ddt plot`` draws the map (filled contours, hatched regions)."""
import copy

import numpy as np
import pytest

from meso_ddt import tomlio
from meso_ddt.studies import open_sweeps, run_sweeps
from helpers import TINY_TUBE, cf_errors, group_as_file

BASE = TINY_TUBE + 'x_face = 5.0e-4\nstop = "beyond-face"\n[output]\nframe_every = 1.0\nprofiles = false\n'
SPEEDS, ACCELS = (60.0, 100.0), (1.0e7, 5.0e7)   # one corner does not ignite, two ignite in the ramp
SWEEP = f"""
title = "tiny ignition map"
base = "base.toml"
[[sweep]]
name = "map"
values."piston.u_p" = {list(SPEEDS)}
values."piston.accel" = {list(ACCELS)}
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory, loopback):
    """The map swept on the session's cluster (tests/conftest.py; the
    package's own LocalCluster is tests/studies/test_transient_sweep.py's)."""
    d = tmp_path_factory.mktemp("imap")
    (d / "base.toml").write_text(BASE)
    (d / "map.toml").write_text(SWEEP)
    out = d / "map.nc"
    run_sweeps(str(d / "map.toml"), str(out), progress=False, scheduler=loopback.scheduler_address)
    return d, out


def _single(u_p, accel):
    """The summary of the run at one speed and acceleration, run alone."""
    from meso_ddt.transient.tuberun import TubeRun, as_config
    data = copy.deepcopy(tomlio.loads(BASE))
    data["piston"].update(u_p=u_p, accel=accel)
    run = TubeRun(as_config(data), keep_frames=False)
    run.run()
    return run.summary


def test_each_map_cell_is_the_single_run(swept):
    from meso_ddt.mapplot import map_fields
    _, out = swept
    ds = open_sweeps(str(out))["map"]
    assert ds["ignited"].dims == ("u_p", "accel") and ds["error"].values.tolist() == [["", ""], ["", ""]]
    f = map_fields(ds)
    seen, ramp = set(), set()
    for i, u in enumerate(SPEEDS):
        for j, a in enumerate(ACCELS):
            s = _single(u, a)
            seen.add(bool(s["ignited"]))
            assert f["no_ignition"][j, i] == (not s["ignited"])
            if s["ignited"]:
                assert f["x0"][j, i] == s["ignition_x0"] and f["t"][j, i] == s["ignition_time"]
                assert f["ramp"][j, i] == (s["u_piston_at_ignition"] < u * (1 - 1e-6))
                assert f["ramp"][j, i] == (s["ignition_time"] < u / a)     # the ramp's end, t_ramp = u_p/accel
                ramp.add(bool(f["ramp"][j, i]))
            else:
                assert np.isnan(f["x0"][j, i]) and not f["ramp"][j, i]
    assert seen == {True, False} and ramp == {True, False}     # the map has every region


def test_the_sweep_group_is_a_cf_file(swept, tmp_path):
    _, out = swept
    assert cf_errors(group_as_file(out, "map", tmp_path / "map_group.nc")) == []


def test_plot_draws_the_map_with_contours_and_the_hatched_region(swept):
    from matplotlib.contour import ContourSet

    from meso_ddt.plotting import figure_for_file, plot_file
    d, out = swept
    fig = figure_for_file(str(out))
    panels = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    assert len(panels) == 2
    for a in panels:
        sets = [c for c in a.collections if isinstance(c, ContourSet)]
        data = [c for c in sets if c.filled and list(c.hatches) == [None]]
        assert len(data) == 1 and sum(len(p.vertices) for p in data[0].get_paths()) > 0   # the data, drawn
        assert any(c.filled and list(c.hatches) == ["\\\\"] for c in sets)      # ignites in the ramp
        assert any(c.filled and list(c.hatches) == ["//"] for c in sets)          # no ignition
        assert a.get_yscale() == "log" and "acceleration" in a.get_ylabel()
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("no ignition" in t for t in labels)
    png = plot_file(str(out), str(d / "map.png"))
    assert (d / "map.png").stat().st_size > 10_000 and png.endswith("map.png")


def test_a_sweep_sets_the_ramp_by_one_key(tmp_path):
    from meso_ddt.params import ParameterError
    from meso_ddt.studies import load_config
    (tmp_path / "base.toml").write_text(BASE)
    (tmp_path / "both.toml").write_text(SWEEP + '[sweep.set]\n"piston.t_ramp" = 2.0e-6\n')
    with pytest.raises(ParameterError) as e:
        load_config(str(tmp_path / "both.toml"))
    assert any("piston.accel and piston.t_ramp are both set" in m for m in e.value.errors)
    (tmp_path / "one.toml").write_text(SWEEP)
    cfg = load_config(str(tmp_path / "one.toml"))
    assert cfg.sweeps[0].shape == (2, 2) and cfg.sweeps[0].dim_names == ("u_p", "accel")
