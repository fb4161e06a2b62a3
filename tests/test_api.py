"""The Python API (``import meso_ddt as md``): each function returns what
the command writes, bit for bit for the same inputs (a run, a steady
threshold, a tube threshold, a sweep; every variable and every attribute
but the clock's); bad input is a ParameterError listing every problem."""
import math

import numpy as np
import pytest
import xarray as xr

import meso_ddt as md
import reference_cases as rc
from helpers import SMALL_COUPLED, TINY_TUBE
from meso_ddt.cli import main

CLOCK_VARS = ("wall_time", "compile_time")        # per-run timings of a tube threshold
THRESHOLD = ["--lo", "80", "--hi", "90", "--tol", "0.5", "-N", "20"]


def _same_values(a, b, where):
    if a.dtype.kind in "fc":
        np.testing.assert_array_equal(a, b, err_msg=where)
    else:
        assert np.array_equal(a.astype(str), b.astype(str)), where


def assert_same(api: xr.Dataset, cli: xr.Dataset, where="/"):
    """Every variable equal (NaN = NaN), the same dtypes and dimensions, and
    every attribute but the clock's (reference_cases.VOLATILE)."""
    assert sorted(api.variables) == sorted(cli.variables), where
    for v in api.variables:
        assert api[v].dims == cli[v].dims and api[v].dtype == cli[v].dtype, f"{where}{v}"
        if v not in CLOCK_VARS:
            _same_values(api[v].values, cli[v].values, f"{where}{v}")
        for k in set(api[v].attrs) | set(cli[v].attrs):
            assert np.array_equal(np.asarray(api[v].attrs.get(k)), np.asarray(cli[v].attrs.get(k))), \
                f"{where}{v}: {k}"
    for k in (set(api.attrs) | set(cli.attrs)) - set(rc.VOLATILE):
        va, vb = api.attrs.get(k), cli.attrs.get(k)
        same = (isinstance(va, float) and math.isnan(va) and math.isnan(vb)) or \
            np.array_equal(np.asarray(va), np.asarray(vb))
        assert same, f"{where}: attribute {k}: {va!r} != {vb!r}"
    assert api.attrs.get("config") == cli.attrs.get("config")      # the settings, embedded


@pytest.fixture(scope="module")
def cluster(loopback):
    from dask.distributed import Client
    client = Client(loopback)                  # the session's cluster (tests/conftest.py)
    yield loopback.scheduler_address, client
    client.close()


def test_all_names_resolve():
    assert {"run", "threshold", "tube_threshold", "sweep", "steady_wave", "plot"} <= set(md.__all__)
    for name in md.__all__:
        assert getattr(md, name) is not None, name
        if callable(getattr(md, name)) and name not in ("Params", "ParameterError"):
            doc = getattr(md, name).__doc__
            assert doc and ">>>" in doc, f"{name}: a docstring with an example"


def test_run_equals_the_command(tmp_path, capsys):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL_COUPLED.format(t_end=1.0e-6))
    out = tmp_path / "cli.nc"
    assert main(["run", str(cfg), "--set", "phi0=0.66", "-q", "-o", str(out)]) == 0
    capsys.readouterr()
    ds = md.run(str(cfg), set={"params.phi0": 0.66}, progress=False)     # in memory: no file kept
    assert capsys.readouterr().err == ""                                 # progress=False: no bar
    assert sorted(tmp_path.glob("*.nc")) == [out]                         # md.run kept no file
    assert_same(ds, xr.load_dataset(out))
    assert "phi0 = 0.66" in ds.attrs["config"]
    again = md.run(str(cfg), set=["phi0=0.66"], output=tmp_path / "api.nc", progress=False)
    assert_same(again, xr.load_dataset(tmp_path / "api.nc"))
    assert_same(again, ds)


def test_steady_threshold_equals_the_command(tmp_path):
    out = tmp_path / "thr.nc"
    assert main(["threshold", *THRESHOLD, "--set", "gamma=10", "-o", str(out)]) == 0
    th = md.threshold(lo=80, hi=90, tol=0.5, N=20, gamma=10.0)
    assert_same(th, xr.load_dataset(out))
    assert float(th.u_p_lo) < float(th.u_p_threshold) < float(th.u_p_hi)


def test_steady_wave_equals_the_command(tmp_path):
    out = tmp_path / "steady.nc"
    assert main(["steady", "--up", "85.6", "--inert", "-N", "20", "-o", str(out)]) == 0
    ds = md.steady_wave(85.6, inert=True, N=20)
    assert_same(ds, xr.load_dataset(out))


def test_tube_threshold_equals_the_command(tmp_path, cluster, capsys):
    address, client = cluster
    cfg = tmp_path / "tube.toml"
    cfg.write_text(TINY_TUBE)
    out = tmp_path / "tube.nc"
    assert main(["tube-threshold", str(cfg), "--lo", "40", "--hi", "80", "--tol", "15", "--x-min", "5e-4",
                 "--scheduler", address, "-q", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("model: murnaghan solid, closure A\n") and "mm from the piston then)" in text
    tt = md.tube_threshold(str(cfg), lo=40, hi=80, tol=15, x_min=5e-4, client=client, progress=False)
    assert_same(tt, xr.load_dataset(out))
    assert 40 < float(tt.u_p_threshold) < 80


def test_sweep_equals_the_command(tmp_path, cluster):
    address, client = cluster
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(rc.SWEEP)
    out = tmp_path / "sweep.nc"
    assert main(["sweep", str(cfg), "--scheduler", address, "-q", "-o", str(out)]) == 0
    tree = md.sweep(str(cfg), client=client, progress=False)
    assert isinstance(tree, xr.DataTree)
    cli = xr.load_datatree(out)
    assert sorted(tree.children) == sorted(cli.children) == ["g"]
    assert_same(tree.to_dataset(), cli.to_dataset())
    assert_same(tree["g"].to_dataset(), cli["g"].to_dataset(), "/g/")
    fig = md.plot(tree)
    assert fig.axes


def test_errors_list_every_problem(tmp_path):
    cfg = tmp_path / "small.toml"
    cfg.write_text(SMALL_COUPLED.format(t_end=1.0e-6))
    with pytest.raises(md.ParameterError) as e:
        md.run(str(cfg), set={"grid.ddx": 1e-5, "phi0": 2.0, "piston.up": 1.0}, output="/nonexistent/x.nc")
    err = e.value.errors
    assert len(err) == 4, err
    assert any("unknown key grid.ddx (did you mean grid.dx?)" in m for m in err)
    assert any("unknown key piston.up (did you mean piston.u_p?)" in m for m in err)
    assert any("phi0 = 2.0 is out of range" in m for m in err)
    assert any("/nonexistent" in m for m in err)
    with pytest.raises(md.ParameterError, match="restart = 'r.nc' needs output="):
        md.run(str(cfg), restart="r.nc")
    with pytest.raises(md.ParameterError) as e:
        md.threshold(lo=90, hi=80, tol=-1, N=1, phi0=1.5)
    assert len(e.value.errors) == 4, e.value.errors        # phi0; then tol, N, the bracket
    with pytest.raises(md.ParameterError) as e:
        md.threshold(lo=90, hi=80, tol=-1, N=1, method="fortran")
    assert len(e.value.errors) == 4, e.value.errors
    with pytest.raises(md.ParameterError) as e:
        md.tube_threshold(str(cfg), workers=0, tol=0, set=["grid.dx=abc"])
    assert len(e.value.errors) == 3 and any(m.startswith("set") or "grid.dx" in m for m in e.value.errors)
    with pytest.raises(md.ParameterError) as e:
        md.sweep({"solver": {"N": 1}, "sweep": [{"name": "a", "values": {"gama": [1.0]}}]},
                 workers=2, scheduler="tcp://127.0.0.1:1")
    assert len(e.value.errors) == 3, e.value.errors


def test_plot_of_a_dataset_and_of_a_threshold_file(tmp_path):
    ds = md.steady_wave(85.6, inert=True, N=20)
    fig = md.plot(ds, output=tmp_path / "steady.png")
    assert fig.axes and (tmp_path / "steady.png").stat().st_size > 10_000
    md.threshold(lo=80, hi=90, tol=0.5, N=20, output=tmp_path / "thr.nc")
    with pytest.raises(md.ParameterError, match="is a steady threshold file: it holds numbers only.*"
                                                "draws steady, transient, sweep and tube-threshold files"):
        md.plot(tmp_path / "thr.nc")


def test_the_progress_bar_redraws_in_a_notebook_and_is_off_when_asked():
    import io

    from meso_ddt.progress import Progress

    class OutStream(io.StringIO):          # as ipykernel's stream: not a tty, redrawn by the front end
        pass
    OutStream.__module__ = "ipykernel.iostream"
    nb, log = OutStream(), io.StringIO()
    for stream in (nb, log):
        bar = Progress("run", stream=stream, every=0.0)
        for k in range(5):
            bar.update(k / 4, f"step {k}", force=True)
        bar.close()
    assert nb.getvalue().count("\r") == 5 and nb.getvalue().endswith("\n")
    assert "\r" not in log.getvalue() and log.getvalue().count("\n") == 5
    off = io.StringIO()
    Progress("run", enabled=False, stream=off).update(0.5, "x")
    assert off.getvalue() == ""
