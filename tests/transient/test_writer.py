"""The frame writer, meso_ddt.transient.writer: the netCDF file a run
streams (unlimited t_frame, the schema of meso_ddt.output), its profiles on
their own cadence, and the internal restart file beside it."""
import os

import netCDF4
import numpy as np
import xarray as xr

import reference_cases as rc
from meso_ddt.output import scalars
from meso_ddt.transient import run_from_toml

REF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "runs", "hmx_piston_85p6.toml")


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


def test_profiles_have_their_own_cadence_and_the_restart_file_says_internal(tmp_path):
    """Frames every 0.25 us, profiles every 0.5 us: the profiles are those of
    the frames at 0, 0.5 and 1 us (their volume average is the frame's T)."""
    from meso_ddt.transient import TubeRun
    from meso_ddt.transient.checkpoint import INTERNAL
    cfg = rc._merge(rc.TRANSIENT["coupled_reactive"], run={"t_end": 1.0e-6},
                    output={"frame_every": 0.25e-6, "profile_every": 0.5e-6, "checkpoint_every": 1.0e-6})
    out = str(tmp_path / "p.nc")
    run = TubeRun(cfg, output=out)
    mem = run.run()
    with xr.open_dataset(out) as f:
        np.testing.assert_allclose(f.t_frame.values, [0, 0.25e-6, 0.5e-6, 0.75e-6, 1.0e-6], rtol=0, atol=1e-12)
        assert f.sizes["t_profile"] == 3
        assert set(f.t_profile.values) <= set(f.t_frame.values)
        at = f.sel(t_frame=f.t_profile.values)
        w = run.spheres.grid.w
        np.testing.assert_allclose(f.T_hat.values.astype(float) @ w, at["T"].values, rtol=1e-6)
        for v in ("T_hat", "lam_hat", "t_profile", "sphere_state", "T_hat_max"):
            np.testing.assert_array_equal(f[v].values, mem[v].values.astype(f[v].dtype), err_msg=v)
        assert scalars(f)["t_end"] == scalars(mem)["t_end"]
    with netCDF4.Dataset(out + ".restart.nc") as nc:
        assert nc.getncattr("comment") == INTERNAL and "Conventions" not in nc.ncattrs()


# a writer of 4 cells, then SIGKILL: what a crash leaves (issue 22)
_KILLED = r'''
import os, signal, sys, time
import numpy as np
from meso_ddt.transient import writer
from meso_ddt.transient.fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS
w = writer.FrameWriter(sys.argv[1], np.arange(4), "t")
def frame(i):
    f = {k: np.full(4, float(i)) for k in CELL_FIELDS + CELL_VARS}
    w.write(1e-7 * i, f, {k: float(i) for k in FRAME_SCALARS})
for i in range(3):
    frame(i)
time.sleep(4 * writer.SYNC_EVERY + 1.0)   # longer than the cadence: these three are on disk
for i in range(3, 50):
    frame(i)
os.kill(os.getpid(), signal.SIGKILL)      # no close, no exit handlers
'''


def test_a_killed_writer_keeps_the_frames_of_before_its_cadence(tmp_path):
    """Frames handed to the writer more than SYNC_EVERY s before a kill -9
    are in the file, whole, and the file opens; later ones may be lost."""
    import signal
    import subprocess
    import sys
    out = str(tmp_path / "killed.nc")
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    p = subprocess.run([sys.executable, "-c", _KILLED, out], cwd=root, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=root), timeout=120)
    assert p.returncode == -signal.SIGKILL, p.stderr
    with xr.open_dataset(out) as ds:
        n = ds.sizes["t_frame"]
        assert 3 <= n <= 50
        np.testing.assert_array_equal(ds.phi.values, np.repeat(np.arange(n, dtype=float)[:, None], 4, axis=1))
        np.testing.assert_array_equal(ds.x_front.values, np.arange(n, dtype=float))
