"""The console script a user runs (issue 12 §4): `meso-ddt sweep` as the
installed command, on its own loopback LocalCluster, gives the library's
thresholds for the same points."""
import os
import shutil
import subprocess

import numpy as np

from meso_ddt.studies import compute_point, load_config, open_sweeps

SWEEP = """
[solver]
N = 50
tol = 0.05
[[sweep]]
name = "g"
values.gamma = [4, 12]
"""


def test_installed_sweep_command_matches_the_library(tmp_path):
    exe = shutil.which("meso-ddt")
    assert exe, "the meso-ddt console script is not on PATH (pip install '.[test]')"
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP)
    out = tmp_path / "sweep.nc"
    p = subprocess.run([exe, "sweep", str(cfg), "-o", str(out)], capture_output=True, text=True,
                       timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 0, p.stderr
    ds = open_sweeps(str(out))["g"]
    thr = ds.u_p_threshold.values
    assert np.all(np.isfinite(thr)) and np.all(ds.u_p_lo.values < ds.u_p_hi.values)
    assert np.all(ds.u_p_hi.values - ds.u_p_lo.values <= 0.05)
    # the installed command and the library agree point for point (the same
    # deterministic bisection): nothing differs between the two paths
    conf = load_config(str(cfg))
    for i in range(2):
        ref = compute_point(conf.sweeps[0].point((i,)), conf.solver)
        assert thr[i] == ref["u_p_threshold"], (i, thr[i], ref)
