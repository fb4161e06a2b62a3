"""Sweeps of transient tube runs on Dask (issue 10 §3): any section.key
of a run configuration, the same results on a LocalCluster and through a
scheduler address, a failed point recorded, resume computing only the
missing points."""
import numpy as np
import pytest


from meso_ddt.params import ParameterError  # noqa: E402
from meso_ddt.studies import load_config, open_sweeps, run_sweeps, summary_table  # noqa: E402
from helpers import TINY_TUBE, cf_errors, group_as_file  # noqa: E402

BASE = TINY_TUBE + "x_face = 5.0e-4\n"          # [spheres] is its last table
SWEEP = """
title = "tiny transient sweep"
base = "base.toml"
[[sweep]]
name = "pop"
values."piston.u_p" = [40.0, 60.0, 100.0]
[[sweep]]
name = "grid"
values.piston.u_p = [60.0, 100.0]
values.grid.dx = [2.0e-5, 3.0e-5]
"""
THRESHOLD = """
base = "base.toml"
[solver]
threshold = true
lo = 60.0
hi = 80.0
tol = 5.0
[[sweep]]
name = "face"
values."spheres.x_face" = {X_FACE}
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("tsweep")
    (d / "base.toml").write_text(BASE)
    (d / "sweep.toml").write_text(SWEEP)
    return d


@pytest.fixture(scope="module")
def address(loopback):
    return loopback.scheduler_address          # the session's cluster (tests/conftest.py)


def test_config_is_checked_at_once(files):
    (files / "bad.toml").write_text('base = "base.toml"\n[[sweep]]\nname = "x"\n'
                                    'values."piston.u_pp" = [1.0]\nvalues."grid.dx" = [-1.0]\n')
    with pytest.raises(ParameterError) as e:
        load_config(str(files / "bad.toml"))
    assert any("piston.u_pp" in m for m in e.value.errors)
    assert any("grid.dx" in m and "out of range" in m for m in e.value.errors)


def test_local_cluster_and_scheduler_address_agree(files, address, tmp_path):
    cfg = str(files / "sweep.toml")
    a = run_sweeps(cfg, str(tmp_path / "a.nc"), progress=False, n_workers=2)
    b = run_sweeps(cfg, str(tmp_path / "b.nc"), scheduler=address, progress=False)
    assert a.attrs["n_done"] == b.attrs["n_done"] == 7 and a.attrs["n_failed"] == 0
    for name in ("pop", "grid"):
        da, db = a[name].to_dataset(), b[name].to_dataset()
        for v in da.data_vars:
            if v in ("wall_time", "compile_time"):      # clocks: the first run compiles, the second loads
                continue
            x, y = da[v].values, db[v].values
            if x.dtype.kind == "f":
                np.testing.assert_array_equal(x, y, err_msg=v)
            else:
                assert list(x.ravel()) == list(y.ravel()), v
    for g in ("pop", "grid"):                       # each sweep group a CF file of its own
        assert cf_errors(group_as_file(tmp_path / "a.nc", g, tmp_path / f"{g}.nc")) == [], g
    pop = open_sweeps(str(tmp_path / "a.nc"))["pop"]
    assert pop["u_p"].attrs["units"] == "m s-1" and pop["u_p"].attrs["config_key"] == "piston.u_p"
    assert pop["ignited"].values.tolist() == [0.0, 1.0, 1.0]
    # the first ignition beyond x_face is beyond it, and comes sooner at the higher speed
    x0 = pop["ignition_x0"].values
    assert np.isnan(x0[0]) and np.all(x0[1:] >= 5e-4)
    assert pop["ignition_time"].values[2] < pop["ignition_time"].values[1]
    assert "piston" not in summary_table(str(tmp_path / "a.nc")).splitlines()[0]
    # meso-ddt plot draws the run-to-ignition map of a transient sweep
    from meso_ddt.plotting import file_kind, plot_file
    assert file_kind(str(tmp_path / "a.nc")) == "sweep"
    png = plot_file(str(tmp_path / "a.nc"), str(tmp_path / "pop.png"))
    assert (tmp_path / "pop.png").stat().st_size > 10_000 and png.endswith("pop.png")


def test_a_failed_point_is_recorded_and_resume_computes_only_the_missing(files, address, tmp_path):
    cfg = files / "thr.toml"
    cfg.write_text(THRESHOLD.replace("{X_FACE}", "[2.9e-3, 5.0e-4]"))
    out = str(tmp_path / "thr.nc")
    t = run_sweeps(str(cfg), out, scheduler=address, progress=False)
    ds = t["face"].to_dataset()
    err = [str(e) for e in ds["error"].values]
    assert cf_errors(group_as_file(out, "face", tmp_path / "face.nc")) == []     # NaN points, an error text
    assert err[0] == "" and "lo = 60 m/s ignites" in err[1]      # x_face 0.5 mm: the bracket is too high
    assert 60.0 < float(ds["u_p_threshold"].values[0]) < 80.0
    assert float(ds["u_p_hi"].values[0] - ds["u_p_lo"].values[0]) <= 5.0
    cfg.write_text(THRESHOLD.replace("{X_FACE}", "[2.9e-3, 5.0e-4, 2.5e-3]"))
    t2 = run_sweeps(str(cfg), out, scheduler=address, progress=False)
    assert t2.attrs["n_computed"] == 1 and t2.attrs["n_done"] == 3
    d2 = t2["face"].to_dataset()
    assert float(d2["u_p_threshold"].values[0]) == float(ds["u_p_threshold"].values[0])
