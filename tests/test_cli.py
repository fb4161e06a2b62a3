"""The meso-ddt command line: summaries, netCDF files, one-line errors."""
import os
import stat
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from meso_ddt.cli import main


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "meso_ddt.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_steady_writes_cf_netcdf(tmp_path, capsys):
    out = tmp_path / "steady.nc"
    assert main(["steady", "--up", "85.6", "--inert", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "wave speed D          297.501 m/s" in text
    ds = xr.open_dataset(out)
    assert ds.attrs["Conventions"] == "CF-1.11"
    assert ds.attrs["source"].startswith("meso_ddt ")
    assert "[params]" in ds.attrs["config"]
    for name in ("phi", "u", "P", "P_s", "beta", "T", "lam", "r_c", "S_hat", "T_hat", "lam_hat", "T_hat_max"):
        assert name in ds, name
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds.T_hat.dims == ("xi", "r")
    assert "_FillValue" not in ds.xi.encoding or ds.xi.encoding["_FillValue"] is None
    assert int(ds.ignited) == 0 and ds.attrs["u_p"] == 85.6          # a result, a setting
    assert float(ds.T_hat_peak) == pytest.approx(float(ds.T_hat_centre.max()), abs=1.0)
    assert ds.T_hat_peak.dims == () and ds.T_hat_peak.attrs["units"] == "K"
    assert np.all(np.diff(ds.t_particle.values) > 0) and np.all(np.diff(ds.xi.values) < 0)


def test_threshold_file(tmp_path, capsys):
    out = tmp_path / "thr.nc"
    assert main(["threshold", "--lo", "80", "--hi", "90", "-o", str(out)]) == 0
    ds = xr.open_dataset(out)
    assert float(ds.u_p_lo) < float(ds.u_p_threshold) < float(ds.u_p_hi)
    assert float(ds.u_p_hi) - float(ds.u_p_lo) <= 0.01
    for name in ("u_p_threshold", "u_p_lo", "u_p_hi", "D", "phi_f", "P_s_f"):
        assert ds[name].dims == () and ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    assert "ignition threshold: u_p = " in capsys.readouterr().out


@pytest.mark.parametrize("args,needle", [
    (["steady", "--up", "-5"], "u_p = '-5' is out of range: must be > 0 m/s"),
    (["steady", "--set", "phi0=1.0"], "phi0 = 1.0 is out of range: must be (0, 1)"),
    (["steady", "--set", "gammma=3"], "unknown parameter 'gammma' (did you mean 'gamma'?)"),
    (["steady", "-o", "/nonexistent-dir/x.nc"], "output = '/nonexistent-dir/x.nc': directory"),
    (["threshold", "--set", "R=-1"], "R = -1.0 is out of range"),
])
def test_bad_input_is_one_line_exit_2(args, needle):
    r = _cli(*args)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert needle in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_every_bad_setting_is_reported():
    r = _cli("steady", "--set", "phi0=1.5", "--set", "gamma=0", "--set", "bogus=1")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 3
    assert any("phi0" in l for l in lines) and any("gamma" in l for l in lines) and any("bogus" in l for l in lines)


def test_an_output_that_is_not_a_regular_file_is_refused_and_left_alone(tmp_path, capsys):
    """-o /dev/null (or any device, FIFO, ...) is an I/O error naming the
    path, exit 2; the atomic writer's rename must never replace it."""
    fifo = tmp_path / "pipe.nc"
    os.mkfifo(fifo)
    assert main(["steady", "--up", "85.6", "--inert", "-N", "8", "-o", str(fifo)]) == 2
    assert "is not a regular file" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_validate_recognises_sweep_configurations(capsys):
    assert main(["validate", "runs/fig7.toml"]) == 0
    assert "valid sweep of steady ignition thresholds (83 points in 4 sweeps" in capsys.readouterr().out
    assert main(["validate", "runs/pop_plot.toml"]) == 0
    assert "valid sweep of transient tube runs (13 points" in capsys.readouterr().out
    assert main(["validate", "runs/hmx_piston_85p6.toml"]) == 0
    assert "solid murnaghan, closure A" in capsys.readouterr().out


def test_steady_ignition_time_is_from_the_start_of_compaction(capsys):
    assert main(["steady", "--up", "86", "-N", "50"]) == 0
    line = [ln for ln in capsys.readouterr().out.splitlines() if "IGNITED" in ln][0]
    assert "us after compaction starts" in line and "the front, phi's mid-level, passes at" in line


def test_threshold_takes_the_steady_solver_options(capsys):
    assert main(["threshold", "-N", "50", "--tol", "0.5", "--lo", "60", "--hi", "120",
                 "--solver", "T_cut=1800", "--solver", "t_obs=1e-4"]) == 0
    assert "ignition threshold" in capsys.readouterr().out
    assert main(["threshold", "--solver", "T_cutt=1", "--solver", "t_obs=-1"]) == 2
    err = capsys.readouterr().err
    assert "did you mean 'T_cut'" in err
