"""The run object, meso_ddt.transient.tuberun.TubeRun: what a finished run
hands back and writes."""
import numpy as np
import pytest
import xarray as xr

from helpers import TINY_TUBE
from meso_ddt.output import result
from meso_ddt.transient import TubeRun, run

BULK = {"piston": {"u_p": 85.6, "drive": "ramp", "t_ramp": 2e-7}, "grid": {"length": 1e-3, "dx": 2e-5},
        "output": {"frame_every": 0.25e-6}, "spheres": {"enabled": False}}


def _frames_end_at_stop(ds, t_stop):
    t = ds["t_frame"].values
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert t[-1] == t_stop == result(ds, "t_end")


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_last_frame_is_at_the_stop_time(tmp_path, scheme):
    """A run to t_end = 1.1 us with frames every 0.25 us: frames at
    0, 0.25, ..., 1 us and a last one at 1.1 us (not a multiple of the
    cadence), in the Dataset returned and in the file written."""
    cfg = {**BULK, "run": {"t_end": 1.1e-6, "scheme": scheme}}
    out = str(tmp_path / "run.nc")
    ds = TubeRun(cfg, output=out).run()
    _frames_end_at_stop(ds, 1.1e-6)
    np.testing.assert_allclose(ds["t_frame"].values[:-1], 0.25e-6 * np.arange(5), rtol=1e-12)
    with xr.open_dataset(out) as f:
        _frames_end_at_stop(f, 1.1e-6)
        assert f.sizes["t_frame"] == ds.sizes["t_frame"] == 6


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_last_frame_is_at_the_ignition_stop(tmp_path, scheme):
    """A coupled run stopped by its first ignition beyond the face (no
    t_end): the last frame is at the run's end time, the time of that
    ignition's step."""
    toml = tmp_path / "run.toml"
    toml.write_text(TINY_TUBE.replace("[run]\n", f'[run]\nscheme = "{scheme}"\n')
                    + 'x_face = 5.0e-4\nstop = "beyond-face"\n[output]\nframe_every = 2.5e-7\n')
    out = str(tmp_path / "run.nc")
    TubeRun(str(toml), output=out, keep_frames=False).run()
    with xr.open_dataset(out) as f:
        assert int(result(f, "ignited")) == 1
        t_ign = float(result(f, "ignition_time"))
        _frames_end_at_stop(f, float(result(f, "t_end")))
        assert f["t_frame"].values[-2] < t_ign <= f["t_frame"].values[-1]


def test_run_returns_dataset():
    ds = run({"piston": {"u_p": 85.6, "drive": "impulsive"}, "grid": {"length": 1e-3, "dx": 2e-5},
              "run": {"t_end": 1e-6}, "output": {"frame_every": 0.5e-6}, "spheres": {"enabled": False}})
    assert ds.sizes["t_frame"] == 3 and ds.sizes["cell"] == 50
    assert ds["x"].dims == ("t_frame", "cell") and int(ds.ignited) == 0
    assert float(ds.t_frame[-1]) == 1e-6
