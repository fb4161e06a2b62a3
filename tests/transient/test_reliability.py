"""Restart bit for bit, crash safety (SIGINT, SIGTERM, kill -9), and the
health check on the state (issue 6)."""
import os
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import xarray as xr

from meso_ddt.cli import main
from meso_ddt.output import scalars

from helpers import SMALL_COUPLED

SMALL = SMALL_COUPLED + "checkpoint_every = 1.0e-6\n"


def _cfg(tmp_path, name, t_end, text=SMALL):
    f = tmp_path / name
    f.write_text(text.format(t_end=t_end))
    return str(f)


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_restart_is_bit_for_bit(tmp_path, scheme):
    text = SMALL.replace("[run]\n", f'[run]\nscheme = "{scheme}"\n')
    straight = str(tmp_path / "a.nc")
    assert main(["run", _cfg(tmp_path, "a.toml", 2e-6, text), "-q", "-o", straight]) == 0
    part = str(tmp_path / "b.nc")
    assert main(["run", _cfg(tmp_path, "b.toml", 1e-6, text), "-q", "-o", part]) == 0
    assert os.path.isfile(part + ".restart.nc")
    with xr.open_dataset(part) as ds:
        assert ds.sizes["t_frame"] == 5
        assert ds.attrs["scheme"] == scheme
    assert main(["run", _cfg(tmp_path, "b2.toml", 2e-6, text), "-q", "-o", part,
                 "--restart", part + ".restart.nc"]) == 0
    with xr.open_dataset(straight) as a, xr.open_dataset(part) as b:
        assert a.sizes == b.sizes and a.sizes["t_frame"] == 9
        for name in list(a.variables):
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        for k in ("ignited", "steps", "D_measured", "wave_formed", "sphere_steps"):
            np.testing.assert_equal(scalars(a)[k], scalars(b)[k], err_msg=k)     # nan == nan


def test_restart_of_another_config_is_refused(tmp_path, capsys):
    part = str(tmp_path / "b.nc")
    assert main(["run", _cfg(tmp_path, "b.toml", 5e-7), "-q", "-o", part]) == 0
    other = _cfg(tmp_path, "c.toml", 2e-6, SMALL.replace("u_p = 85.6", "u_p = 90.0"))
    assert main(["run", other, "-q", "-o", part, "--restart", part + ".restart.nc"]) == 2
    assert "another configuration" in capsys.readouterr().err


def test_nan_stops_the_run_and_keeps_the_last_good_frame(tmp_path, monkeypatch):
    from meso_ddt.transient import tuberun

    orig = tuberun.TubeRun._health

    def poisoned(self, full=True):       # the chunk's state, poisoned before its check
        if self.bulk.t > 6e-7:
            self.bulk.phi[7] = np.nan
        return orig(self, full)

    monkeypatch.setattr(tuberun.TubeRun, "_health", poisoned)
    out = str(tmp_path / "nan.nc")
    with pytest.raises(tuberun.HealthError) as e:
        tuberun.TubeRun(_cfg(tmp_path, "n.toml", 2e-6), output=out, keep_frames=False).run()
    msg = str(e.value)
    assert msg.startswith("phi = nan in cell 7 at t = ") and ", step " in msg
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] == 3                     # frames at 0, 0.25, 0.5 us
        assert np.all(np.isfinite(ds.phi.values))
        assert "HealthError" in ds.attrs["status"]


LONG = SMALL.replace("length = 2.0e-3", "length = 6.0e-3").replace("dx = 2.0e-5", "dx = 1.0e-5") \
    .replace("N = 20", "N = 60").replace("substeps = 5", "substeps = 2")


def _start(tmp_path, out):
    cfg = _cfg(tmp_path, "long.toml", 4e-5, LONG)
    p = subprocess.Popen([sys.executable, "-m", "meso_ddt.cli", "run", cfg, "-o", out],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = threading.Event()
    err = []

    def reader():
        buf = ""
        while True:
            ch = p.stderr.read(1)
            if not ch:
                break
            buf += ch
            err.append(ch)
            if ch == "s" and buf.endswith(" us"):
                m = re.search(r"\bt =\s+([0-9.]+) us$", buf[-40:])
                if m and float(m.group(1)) >= 1.0:
                    seen.set()
    th = threading.Thread(target=reader, daemon=True)
    th.start()
    assert seen.wait(120), "".join(err)
    return p, err, th


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_writes_a_final_frame_and_closes(tmp_path, sig):
    out = str(tmp_path / "sig.nc")
    p, err, th = _start(tmp_path, out)
    p.send_signal(sig)
    p.wait(60)
    th.join(5)
    assert p.returncode == 130, "".join(err)
    assert "Traceback" not in "".join(err)
    with xr.open_dataset(out) as ds:
        t = ds.t_frame.values
        assert t.size >= 5 and np.all(np.diff(t) > 0)
        regular = np.isclose(t / 2.5e-7, np.round(t / 2.5e-7), rtol=0, atol=1e-6)
        assert np.all(regular[:-1])
        # the final frame is the state where the run stopped: off the frame
        # grid, unless the interrupted chunk happened to end on a frame time
        assert t[-1] == float(ds.t_end)
        assert ds.attrs["status"].startswith("interrupted by SIG")


def test_kill_9_leaves_a_readable_file(tmp_path):
    out = str(tmp_path / "k.nc")
    p, err, th = _start(tmp_path, out)
    time.sleep(0.5)
    p.kill()
    p.wait(60)
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] >= 4
        assert np.all(np.isfinite(ds.phi.values))
