"""Run configs: validation before the run (one line per violation, exit
code 2) and overrides (DESIGN 6). The streamed netCDF output is
tests/transient/test_writer.py's, the run itself test_tuberun.py's."""
import os
import subprocess
import sys

import pytest

from meso_ddt.params import ParameterError
from meso_ddt.transient import load_config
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
