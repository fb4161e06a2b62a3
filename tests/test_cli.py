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


# -- one command-line grammar ---------------------------------------------------
REF = "runs/hmx_piston_85p6.toml"


def test_set_takes_both_spellings_everywhere(capsys):
    for spelling in ("phi0=0.7", "params.phi0=0.7"):
        assert main(["validate", REF, "--set", spelling]) == 0
        assert main(["steady", "--inert", "-N", "8", "--set", spelling]) == 0
    out = capsys.readouterr().out.splitlines()
    steady = [ln for ln in out if "wave speed D" in ln]
    assert len(steady) == 2 and steady[0] == steady[1]
    assert main(["steady", "--inert", "-N", "8"]) == 0
    assert [ln for ln in capsys.readouterr().out.splitlines() if "wave speed D" in ln] != steady[:1]


def test_set_mistakes_are_reported_on_the_command_line(capsys):
    assert main(["validate", REF, "--set", "grid.ddx=1e-5", "--set", "grid.dx=abc", "--set", "piston.up=3",
                 "--set", "grdi.dx=1", "--set", "nonsense"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 5, err
    expect = ["--set grid.ddx=1e-5: unknown key grid.ddx (did you mean grid.dx?)",
              "--set grid.dx=abc: grid.dx = 'abc' is not a finite number",
              "--set piston.up=3: unknown key piston.up (did you mean piston.u_p?)",
              "--set grdi.dx=1: unknown section [grdi] (did you mean grid?)",
              "--set nonsense: must be SECTION.KEY=VALUE or NAME=VALUE"]
    for needle in expect:
        assert any(e.startswith(f"meso-ddt: error: {needle}") for e in err), (needle, err)
    assert not any("hmx_piston_85p6.toml:" in e for e in err)        # not a line of the file


def test_every_unknown_key_gets_a_hint_at_its_line(tmp_path, capsys):
    f = tmp_path / "typo.toml"
    f.write_text("[piston]\nup = 80.0\n[grid]\nddx = 1e-5\n")
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"{f}:2: unknown key piston.up (did you mean piston.u_p?)" in err
    assert f"{f}:4: unknown key grid.ddx (did you mean grid.dx?)" in err


def test_sweep_file_errors_carry_their_line(tmp_path, capsys):
    f = tmp_path / "bad_sweep.toml"
    f.write_text('[solver]\nN = 20\n[[sweep]]\nname = "a"\nvalues.gama = [1, 2]\n'
                 '[[sweep]]\nname = "b"\nlabel = "x"\nvalues.R = []\n[[sweep]]\nname = "1c"\nvalues.R = [1e-6]\n')
    assert main(["validate", str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3, err
    assert f"{f}:5: sweep 'a': unknown parameter 'gama' (did you mean 'gamma'?)" in err[0]
    assert f"{f}:9: sweep 'b'.values.R is empty" in err[1]
    assert f"{f}:11: [[sweep]] #3: name = '1c' is not allowed" in err[2]


def test_run_requires_its_output_and_says_so_in_its_usage(capsys):
    with pytest.raises(SystemExit):
        main(["run", "-h"])
    usage = " ".join(capsys.readouterr().out.split("positional")[0].split())
    assert " -o OUTPUT " in usage and "[-o OUTPUT]" not in usage
    assert main(["run", REF]) == 2
    assert "the following arguments are required: -o/--output" in capsys.readouterr().err


def test_sweep_takes_workers_and_counts_in_words(tmp_path, capsys):
    cfg = tmp_path / "one.toml"
    cfg.write_text('[solver]\nN = 8\ntol = 2.0\nlo = 60.0\nhi = 120.0\n[[sweep]]\nname = "g"\n'
                   'values.gamma = [12]\n')
    assert main(["validate", str(cfg)]) == 0
    out = capsys.readouterr().out
    assert "(1 point in 1 sweep: g)" in out and "model: incompressible solid, closure A" in out
    assert main(["sweep", str(cfg), "--workers", "1", "-q", "-o", str(tmp_path / "one.nc")]) == 0
    out = capsys.readouterr().out
    assert "model: incompressible solid, closure A" in out and "1 of 1 point done" in out


def test_plot_of_a_threshold_file_says_what_it_plots(tmp_path, capsys):
    thr = tmp_path / "thr.nc"
    assert main(["threshold", "-N", "8", "--lo", "80", "--hi", "95", "--tol", "2", "-o", str(thr)]) == 0
    out = capsys.readouterr().out
    assert "model: incompressible solid, closure A" in out
    assert main(["plot", str(thr), "-o", str(tmp_path / "thr.png")]) == 2
    err = capsys.readouterr().err
    assert "is a steady threshold file: it holds numbers only" in err
    assert "draws steady, transient, sweep and tube-threshold files" in err


def test_run_summary_says_why_it_stopped_and_names_the_model(tmp_path, capsys):
    from helpers import TINY_TUBE
    cfg = tmp_path / "tiny.toml"
    cfg.write_text(TINY_TUBE)
    assert main(["run", str(cfg), "--set", "phi0=0.66", "-q", "-o", str(tmp_path / "tiny.nc")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "stopped: first ignition beyond the face (stop = beyond-face)"
    assert out[1].startswith("model: murnaghan solid, closure A")
    assert out[2].startswith("note: closure A is calibrated at phi0 = 0.655 (this run: phi0 = 0.66)")
    assert not any("nan K" in ln for ln in out)
    peaks = [ln for ln in out if ln.startswith("peak centre T_hat")]
    assert len(peaks) == 1 and peaks[0].endswith("none reached the steady wave")
    assert main(["run", str(cfg), "--set", "run.t_end=2e-7", "-q", "-o", str(tmp_path / "short.nc")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "stopped: t = run.t_end = 0.2 us" and not out[2].startswith("note:")


def test_steady_summary_names_the_model(capsys):
    assert main(["steady", "--inert", "-N", "8", "--solid", "murnaghan", "--set", "phi0=0.6"]) == 0
    out = capsys.readouterr().out
    assert "model: murnaghan solid, closure A" in out and "calibrated at phi0 = 0.655" in out


def test_transient_sweep_table_without_a_threshold_column():
    from meso_ddt.studies import summary_table
    pt = {"dims": "u_p", "data": [90.0]}
    ds = xr.Dataset({v: ("u_p", [x]) for v, x in (("wall_time", 1.0), ("ignited", 1.0), ("ignition_time", 2e-5),
                                                  ("ignition_x0", 4e-3), ("ignition_distance", 3e-3),
                                                  ("u_piston_at_ignition", 90.0),
                                                  ("D_local_over_D_steady", 1.01))},
                    coords={"u_p": pt["data"]}, attrs={"study": "transient"})
    ds["ignition_zone"] = ("u_p", np.array(["start-up"], dtype=object))
    ds["error"] = ("u_p", np.array([""], dtype=object))
    text = summary_table(xr.DataTree.from_dict({"/": xr.Dataset(), "/pop": ds}))
    head, row = text.splitlines()
    assert "u_p_thr" not in head and "dist_mm" in head and "x0_mm" in head
    assert "   4.000    3.000 " in row
    text = summary_table(xr.DataTree.from_dict({"/": xr.Dataset(),
                                                "/pop": ds.assign(u_p_threshold=("u_p", [85.5]))}))
    assert "u_p_thr" in text.splitlines()[0] and "85.500" in text


def test_size_classes_on_the_command_line(tmp_path, capsys):
    """--set size_classes=R:w,R:w (docs/size_classes.md): the summary
    lists the classes, the file holds them on size_class with R and w
    as coordinates; a bad class is one line naming it."""
    out = tmp_path / "classes.nc"
    assert main(["steady", "--inert", "-N", "8", "--set", "size_classes=60e-6:0.75,5e-6:0.25",
                 "--set", "partition=surface", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "size classes (surface)" in text and "class 1: R = 5 um, w = 0.25, share 3.2000" in text
    ds = xr.open_dataset(out)
    assert ds["class_T_hat_peak"].dims == ("size_class",) and ds["class_T_hat_peak"].attrs["units"] == "K"
    assert list(ds["R"].values) == [60e-6, 5e-6] and "R" in ds.coords and "w" in ds.coords
    assert int(ds["ignited_class"]) == -1
    assert main(["steady", "--inert", "-N", "8", "--set", "size_classes=60e-6:0.75,5e-6"]) == 2
    err = capsys.readouterr().err
    assert "class '5e-6' is not R:w" in err and len(err.strip().splitlines()) == 1
