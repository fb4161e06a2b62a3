"""Run configs: validation before the run (one line per violation, exit
code 2), overrides, and the streamed netCDF output (DESIGN 6)."""
import os
import subprocess
import sys

import netCDF4
import numpy as np
import pytest

from meso_ddt.params import ParameterError
from meso_ddt.transient import load_config, run, run_from_toml
from meso_ddt.transient.config import config_from_dict

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REF = os.path.join(ROOT, "runs", "hmx_piston_85p6.toml")

BAD = """
[params]
phi0 = 1.4
[piston]
u_p = -5.0
drive = "teleport"
[grid]
dx = 0.0
[run]
cfl = 1.5
order = 3
"""


def test_reference_config_loads():
    cfg = load_config(REF)
    assert cfg.u_p == 85.6 and cfg.drive == "ramp" and abs(cfg.t_ramp - 20e-6) < 1e-15   # issue 4: 20 us ramp
    assert cfg.n_cells == 2000 and cfg.params.solid == "murnaghan"
    cfg2 = load_config(REF, ["piston.drive=steady-history", "grid.dx=2e-5", "params.mu_c=120"])
    assert cfg2.drive == "steady-history" and cfg2.n_cells == 1000 and cfg2.params.mu_c == 120.0


def test_every_violation_reported_at_once(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(BAD)
    with pytest.raises(ParameterError) as ei:
        load_config(p)
    errs = ei.value.errors
    for key in ("params.phi0", "piston.u_p", "piston.drive", "grid.dx", "run.cfl", "run.order"):
        assert sum(e.split(": ", 1)[1].startswith(key) and e.startswith(f"{p}:") for e in errs) == 1, (key, errs)
    for e in errs:
        assert "\n" not in e and " = " in e and "must be" in e


def test_unknown_names_and_wrong_solid():
    with pytest.raises(ParameterError) as ei:
        config_from_dict({"piston": {"u_p": 80.0, "speed": 3}, "grids": {}, "params": {"solid": "incompressible",
                                                                                     "phi_0": 0.6}})
    text = "\n".join(ei.value.errors)
    assert "piston.speed" in text and "[grids]" in text and "phi_0" in text and "params.solid" in text


def _cli(args, cwd):
    return subprocess.run([sys.executable, "-m", "meso_ddt.cli", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=120)


def test_cli_refuses_bad_config_exit_2(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(BAD)
    out = tmp_path / "out.nc"
    for cmd in ([sys.executable, "-m", "meso_ddt.cli", "run", str(p), "-o", str(out)],):
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, (cmd, r.stderr)
        assert "Traceback" not in r.stderr
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        assert len(lines) >= 6 and any("piston.u_p = -5.0" in ln for ln in lines)
        assert not out.exists()
    r = subprocess.run([sys.executable, "-m", "meso_ddt.cli", "run", REF, "--set", "run.cfl=0",
                        "-o", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "run.cfl = 0" in r.stderr and not out.exists()


def test_streamed_netcdf_and_summary(tmp_path):
    out = tmp_path / "short.nc"
    s = run_from_toml(REF, ["grid.length=2e-3", "grid.dx=2e-5", "run.front_fraction=0.4",
                            "output.frame_every=1e-6", "output.cell_stride=2", "spheres.enabled=false"],
                      str(out), progress=False)
    for k in ("D_measured", "D_steady", "phi_f", "P_s_f", "wall_time", "cells", "steps", "output"):
        assert k in s
    assert s["cells"] == 100 and s["output"] == str(out)
    with netCDF4.Dataset(out) as nc:
        assert nc.dimensions["t_frame"].isunlimited()
        assert len(nc.dimensions["cell"]) == 50
        nt = len(nc.dimensions["t_frame"])
        assert nt == s["frames"] >= 3
        for v in ("x", "phi", "phi_tilde", "rho", "u", "P", "P_s", "beta", "T", "e_diss", "e_num"):
            assert nc[v].dimensions == ("t_frame", "cell")
            assert nc[v].units and nc[v].long_name
        assert "_FillValue" not in nc["t_frame"].ncattrs() and "_FillValue" not in nc["cell"].ncattrs()
        assert nc.getncattr("u_p") == 85.6 and nc["ignited"][...] == 0       # a setting, a result
        assert nc.getncattr("Conventions") == "CF-1.11" and "[piston]" in nc.getncattr("config")
        t = nc["t_frame"][:]
        assert np.all(np.diff(t) > 0) and t[0] == 0.0
        # T = T0 + e_th/c_v with e_th = e_diss + e_num (no other heat source)
        T = nc["T"][-1, :]
        e = nc["e_diss"][-1, :] + nc["e_num"][-1, :]
        assert np.allclose(T, 300.0 + e / 1500.0, rtol=0, atol=1e-9)
        # P = phi P_s
        assert np.allclose(nc["P"][-1, :], nc["phi"][-1, :] * nc["P_s"][-1, :], rtol=1e-12)


def test_run_returns_dataset():
    ds = run({"piston": {"u_p": 85.6, "drive": "impulsive"}, "grid": {"length": 1e-3, "dx": 2e-5},
              "run": {"t_end": 1e-6}, "output": {"frame_every": 0.5e-6}, "spheres": {"enabled": False}})
    assert ds.sizes["t_frame"] == 3 and ds.sizes["cell"] == 50
    assert ds["x"].dims == ("t_frame", "cell") and int(ds.ignited) == 0
    assert float(ds.t_frame[-1]) == 1e-6
