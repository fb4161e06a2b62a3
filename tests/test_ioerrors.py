"""A full disk or a failing write (ENOSPC simulated at each write: frame,
restart file, sweep file) is reported as what it is, keeps what was
written and resumes from it; every command refuses an unwritable output
before any work (docs/reliability.md)."""
import errno
import os

import numpy as np
import pytest
import xarray as xr

from meso_ddt.cli import main
from meso_ddt.output import scalars

from helpers import SMALL_COUPLED

SMALL = SMALL_COUPLED + "checkpoint_every = 1.0e-6\n"
ENOSPC = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def _cfg(tmp_path, name, t_end, text=SMALL):
    f = tmp_path / name
    f.write_text(text.format(t_end=t_end))
    return str(f)


def _fail_on_call(monkeypatch, owner, name, n, exc=ENOSPC):
    """Make ``owner.name`` raise ``exc`` on its ``n``-th call (1-based) and after."""
    orig = getattr(owner, name)
    calls = [0]

    def wrapped(*a, **kw):
        calls[0] += 1
        if calls[0] >= n:
            raise exc
        return orig(*a, **kw)

    monkeypatch.setattr(owner, name, wrapped)
    return calls


def _same_files(a_path, b_path):
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        assert a.sizes == b.sizes
        for name in list(a.variables):
            np.testing.assert_array_equal(a[name].values, b[name].values, err_msg=name)
        for k in ("ignited", "steps", "D_measured", "wave_formed", "sphere_steps"):
            np.testing.assert_equal(scalars(a)[k], scalars(b)[k], err_msg=k)


@pytest.fixture(scope="module")
def straight(tmp_path_factory):
    """The uninterrupted run to 2 us (9 frames)."""
    d = tmp_path_factory.mktemp("straight")
    out = str(d / "a.nc")
    assert main(["run", _cfg(d, "a.toml", 2e-6), "-q", "-o", out]) == 0
    return out


def _fail_after_writing(monkeypatch, n):
    """FrameWriter.write writes its ``n``-th frame, then raises (as a sync
    that finds the disk full does: the frame may be in the file, in part)."""
    from meso_ddt.transient import writer
    orig, calls = writer.FrameWriter.write, [0]

    def wrapped(self, *a, **kw):
        calls[0] += 1
        orig(self, *a, **kw)
        if calls[0] >= n:
            raise ENOSPC

    monkeypatch.setattr(writer.FrameWriter, "write", wrapped)


@pytest.mark.parametrize("when", ["before", "after"])
def test_full_disk_at_a_frame_keeps_frames_and_restart_file_and_resumes(when, tmp_path, capsys, monkeypatch,
                                                                        straight):
    from meso_ddt.transient import writer
    cfg = _cfg(tmp_path, "b.toml", 2e-6)
    out = str(tmp_path / "b.nc")
    with monkeypatch.context() as m:                     # frame 7 (t = 1.75 us) fails
        if when == "before":
            _fail_on_call(m, writer.FrameWriter, "write", 8)
        else:
            _fail_after_writing(m, 8)
        assert main(["run", cfg, "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "solver failure" not in err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out} at t = 1.75 us; "
                          f"kept: 7 frames (t = 0 to 1.5 us) in {out} and the restart file "
                          f"{out}.restart.nc (t = 1 us); to go on, free space")
    assert err.rstrip().endswith(f"run: meso-ddt run {cfg} -q -o {out} --restart {out}.restart.nc")
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] == (7 if when == "before" else 8)
        assert np.all(np.isfinite(ds.phi.values[:7]))
        assert ds.attrs["status"].startswith("stopped: no space left on device")
    with xr.open_dataset(out + ".restart.nc") as ds:    # the restart file opens too
        assert "internal state dump" in ds.attrs["comment"]
    assert main(["run", cfg, "-q", "-o", out, "--restart", out + ".restart.nc"]) == 0
    _same_files(straight, out)


def test_full_disk_at_the_restart_file_keeps_the_previous_one(tmp_path, capsys, monkeypatch, straight):
    from meso_ddt.transient import checkpoint
    cfg = _cfg(tmp_path, "c.toml", 2e-6)
    out = str(tmp_path / "c.nc")
    saves, orig_save, orig_put = [0], checkpoint.save, checkpoint._put

    def save(*a, **kw):
        saves[0] += 1
        return orig_save(*a, **kw)

    def put(group, name, value):                # the disk fills inside the second restart file
        if saves[0] == 2 and name == "T":
            raise ENOSPC
        return orig_put(group, name, value)

    monkeypatch.setattr(checkpoint, "save", save)
    monkeypatch.setattr(checkpoint, "_put", put)
    assert main(["run", cfg, "-q", "-o", out]) == 1
    monkeypatch.undo()
    assert saves[0] == 2
    err = capsys.readouterr().err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out}.restart.nc at t = 2 us; "
                          f"kept: 9 frames (t = 0 to 2 us) in {out} and the restart file {out}.restart.nc "
                          f"(t = 1 us)")
    assert not [f for f in os.listdir(tmp_path) if ".part" in f]    # no half-written file left
    from meso_ddt.transient.checkpoint import load
    groups, loop, _ = load(out + ".restart.nc")                     # the good one, intact
    assert groups["bulk"]["t"] == pytest.approx(1e-6) and loop["frames_written"] == 5
    assert main(["run", cfg, "-q", "-o", out, "--restart", out + ".restart.nc"]) == 0
    _same_files(straight, out)


def test_a_netcdf_error_on_a_full_disk_is_mapped_to_enospc(tmp_path, capsys, monkeypatch):
    """netCDF reports a full disk as RuntimeError("NetCDF: HDF error"):
    the free space tells what it was."""
    import shutil
    from collections import namedtuple

    from meso_ddt.transient import writer
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda d: usage(3 << 20, 3 << 20, 4096))
    _fail_on_call(monkeypatch, writer.FrameWriter, "write", 3, RuntimeError("NetCDF: HDF error"))
    out = str(tmp_path / "d.nc")
    cfg = _cfg(tmp_path, "d.toml", 2e-6, SMALL_COUPLED)
    assert main(["run", cfg, "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out} at t = 0.5 us; "
                          f"kept: 2 frames (t = 0 to 0.25 us) in {out}; no restart file "
                          f"(set output.checkpoint_every to write one): a rerun starts at t = 0")


def test_interrupted_run_names_its_restart_file_and_the_resume_command(tmp_path, capsys, monkeypatch):
    from meso_ddt.transient import tuberun
    cfg = _cfg(tmp_path, "e.toml", 2e-6)
    out = str(tmp_path / "e.nc")
    orig = tuberun.TubeRun.step_chunk

    def ctrl_c_late(self):
        r = orig(self)
        if self.bulk.t > 1.6e-6:
            import signal
            signal.raise_signal(signal.SIGINT)
        return r

    monkeypatch.setattr(tuberun.TubeRun, "step_chunk", ctrl_c_late)
    assert main(["run", cfg, "-q", "-o", out]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("meso-ddt: interrupted: SIGINT: stopped at t = ")
    assert f"and the restart file {out}.restart.nc (t = 1 us)" in err
    assert err.rstrip().endswith(f"to go on, run: meso-ddt run {cfg} -q -o {out} --restart {out}.restart.nc")


def test_refused_restart_lists_the_keys_that_differ(tmp_path, capsys):
    part = str(tmp_path / "b.nc")
    assert main(["run", _cfg(tmp_path, "b.toml", 5e-7), "-q", "-o", part]) == 0
    other = _cfg(tmp_path, "c.toml", 2e-6, SMALL.replace("u_p = 85.6", "u_p = 90.0"))
    assert main(["run", other, "-q", "-o", part, "--restart", part + ".restart.nc", "--set",
                 "spheres.substeps=4"]) == 2
    err = capsys.readouterr().err
    assert "another configuration" in err
    assert "piston.u_p: 85.6 -> 90.0" in err and "spheres.substeps: 5 -> 4" in err
    assert "t_end" not in err.split("differing keys")[1]


def test_rates_after_a_restart_count_the_resumed_part(tmp_path):
    from meso_ddt.transient.tuberun import TubeRun
    part = str(tmp_path / "r.nc")
    TubeRun(_cfg(tmp_path, "r1.toml", 1e-6), output=part, keep_frames=False).run()
    r = TubeRun(_cfg(tmp_path, "r2.toml", 2e-6), output=part, keep_frames=False, restart=part + ".restart.nc")
    r.run()
    s = r.summary
    work = s["wall_time"] - s["compile_time"]
    resumed = s["steps"] - r._steps0
    assert 0 < r._steps0 < s["steps"]
    assert s["cell_updates_per_s"] == pytest.approx(s["cells"] * resumed / work, rel=1e-12)
    assert s["sphere_node_updates_per_s"] == pytest.approx((s["sphere_node_updates"] - r._nodes0) / work,
                                                           rel=1e-12)


# -- sweeps -------------------------------------------------------------------

SWEEP = """{top}
[solver]
N = 50
tol = 0.05
[[sweep]]
name = "g"
values.gamma = [4, 8, 12]
"""


@pytest.fixture(scope="module")
def address(loopback):
    return loopback.scheduler_address          # the session's cluster (tests/conftest.py)


def _sweep_cfg(tmp_path, top="", name="s.toml", text=SWEEP):
    f = tmp_path / name
    f.write_text(text.format(top=top))
    return str(f)


def test_sweep_file_write_fails_keeps_what_was_written_and_a_rerun_computes_the_rest(tmp_path, capsys,
                                                                                     monkeypatch, address):
    """The first finished point is written at once (the cadence is long
    here); every later write fails: the message says what is on disk."""
    from meso_ddt.studies import driver, open_sweeps, run_sweeps
    cfg = _sweep_cfg(tmp_path, "checkpoint_interval = 1000.0")
    out = str(tmp_path / "s.nc")
    with monkeypatch.context() as m:
        _fail_on_call(m, driver, "write_sweeps", 2)
        assert main(["sweep", cfg, "--scheduler", address, "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "solver failure" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"meso-ddt: error: no space left on device writing {out}; 1 of 3 points are "
                           f"kept in {out}, 2 would be computed by a rerun; to go on, free space")
    assert last.endswith(f"run: meso-ddt sweep {cfg} --scheduler {address} -q -o {out}")
    part = open_sweeps(out)
    assert part["/"].attrs["n_done"] == 1
    assert int(np.isfinite(part["g"]["u_p_threshold"].values).sum()) == 1
    tree = run_sweeps(cfg, out, scheduler=address, progress=False)
    assert tree.attrs["n_computed"] == 2 and tree.attrs["n_done"] == 3


def test_a_failed_write_during_the_sweep_is_retried(tmp_path, capsys, monkeypatch, address):
    from meso_ddt.studies import driver, open_sweeps
    cfg = _sweep_cfg(tmp_path, "checkpoint_interval = 0.0")
    out = str(tmp_path / "r.nc")
    calls = [0]
    orig = driver.write_sweeps

    def flaky(*a, **kw):            # the second write fails, the disk is freed after
        calls[0] += 1
        if calls[0] == 2:
            raise ENOSPC
        return orig(*a, **kw)

    monkeypatch.setattr(driver, "write_sweeps", flaky)
    assert main(["sweep", cfg, "--scheduler", address, "-q", "-o", out]) == 0
    err = capsys.readouterr().err
    assert err.count("warning: no space left on device writing") == 1
    assert open_sweeps(out)["/"].attrs["n_done"] == 3


# -- the up-front check of every command ----------------------------------------

def _commands(tmp_path, out):
    run_cfg = _cfg(tmp_path, "u.toml", 2e-6)
    tube = tmp_path / "tube.toml"
    from helpers import TINY_TUBE
    tube.write_text(TINY_TUBE)
    return {"steady": ["steady", "--inert", "-N", "20", "-o", out],
            "threshold": ["threshold", "-N", "20", "-o", out],
            "run": ["run", run_cfg, "-q", "-o", out],
            "sweep": ["sweep", _sweep_cfg(tmp_path), "-q", "-o", out],
            "tube-threshold": ["tube-threshold", str(tube), "--lo", "40", "--hi", "80", "-q", "-o", out]}


@pytest.fixture
def no_work(monkeypatch):
    """Anything that computes fails the test: the refusal must come first."""
    def boom(*a, **kw):
        raise AssertionError("computed before the output was checked")
    for target in ("meso_ddt.steady.solve", "meso_ddt.steady.threshold", "meso_ddt.transient.run_from_toml",
                   "meso_ddt.studies.driver.connect", "meso_ddt.studies.tube.connect",
                   "meso_ddt.studies.tube.default_bracket"):
        monkeypatch.setattr(target, boom)


COMMANDS = ("steady", "threshold", "run", "sweep", "tube-threshold")


@pytest.mark.parametrize("command", COMMANDS)
def test_an_unwritable_output_is_refused_before_any_work(command, tmp_path, capsys, no_work):
    out = "/proc/meso_ddt_test.nc"          # a directory the OS takes no files in, even as root
    assert main(_commands(tmp_path, out)[command]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"meso-ddt: error: ") and f"writing {out}" in err and "nothing was computed" in err


@pytest.mark.parametrize("command", COMMANDS)
def test_a_fifo_is_refused_before_any_work(command, tmp_path, capsys, no_work):
    out = str(tmp_path / "fifo.nc")
    os.mkfifo(out)
    assert main(_commands(tmp_path, out)[command]) == 2
    err = capsys.readouterr().err
    assert err == f"meso-ddt: error: output = {out!r} exists and is not a regular file: must be a file " \
                  f"path ending in .nc\n"


@pytest.mark.parametrize("command", COMMANDS)
def test_a_full_disk_is_found_before_any_work(command, tmp_path, capsys, monkeypatch, no_work):
    from meso_ddt import ioerrors

    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(ioerrors, "_write_block", full)
    out = str(tmp_path / "o.nc")
    assert main(_commands(tmp_path, out)[command]) == 2
    assert capsys.readouterr().err == (f"meso-ddt: error: no space left on device writing {out} "
                                       f"(found before the run: nothing was computed)\n")
    assert os.listdir(tmp_path) == [p for p in os.listdir(tmp_path) if not p.startswith(".")]   # no probe left


def test_the_probe_writes_a_real_block_and_leaves_nothing(tmp_path, monkeypatch):
    from meso_ddt import ioerrors
    written = []
    orig = ioerrors._write_block
    monkeypatch.setattr(ioerrors, "_write_block", lambda fd, data: written.append(len(data)) or orig(fd, data))
    assert ioerrors.probe(str(tmp_path / "x.nc")) is None
    assert sum(written) == ioerrors.PROBE_BYTES >= 1 << 20
    assert os.listdir(tmp_path) == []


def test_the_restart_file_beside_the_output_is_checked_first(tmp_path, capsys, no_work):
    out = str(tmp_path / "o.nc")
    os.mkdir(out + ".restart.nc")
    assert main(["run", _cfg(tmp_path, "w.toml", 2e-6), "-q", "-o", out]) == 2
    assert capsys.readouterr().err.startswith(f"meso-ddt: error: output = '{out}.restart.nc' is a directory")


# -- Ctrl-C to a sweep's process group (a terminal's Ctrl-C) ---------------------

LONG_SWEEP = SWEEP.replace("values.gamma = [4, 8, 12]", "values.gamma = [2, 4, 6, 8, 10, 12]")


def _sweep_process(cfg, out, quiet=True):
    import subprocess
    import sys
    return subprocess.Popen([sys.executable, "-m", "meso_ddt.cli", "sweep", cfg, "-o", out]
                            + (["-q"] if quiet else []), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)


def _ctrl_c(p):
    import signal
    os.killpg(p.pid, signal.SIGINT)          # to the whole group, as a terminal sends it
    out, err = p.communicate(timeout=120)
    return out, err


def test_ctrl_c_to_the_process_group_keeps_every_finished_point(tmp_path):
    import time
    from meso_ddt.studies import open_sweeps, run_sweeps
    cfg = _sweep_cfg(tmp_path, "checkpoint_interval = 0.0", text=LONG_SWEEP)
    out = str(tmp_path / "i.nc")
    p = _sweep_process(cfg, out)
    t0 = time.monotonic()
    while not os.path.exists(out) and p.poll() is None and time.monotonic() - t0 < 300:
        time.sleep(0.05)                     # the file appears when the first point finishes
    assert p.poll() is None, p.communicate()
    _, err = _ctrl_c(p)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.count("\n") == 1, err
    kept = open_sweeps(out)["/"].attrs["n_done"]
    assert 1 <= kept
    assert err.startswith(f"meso-ddt: interrupted: {kept} of 6 points kept in {out} (")
    assert err.rstrip().endswith(f"to go on, run: meso-ddt sweep {cfg} -o {out} -q")
    if kept < 6:
        tree = run_sweeps(cfg, out, n_workers=1, progress=False)
        assert tree.attrs["n_computed"] == 6 - kept and tree.attrs["n_done"] == 6


def test_ctrl_c_while_dask_starts_is_one_line(tmp_path):
    import time
    cfg = _sweep_cfg(tmp_path, text=LONG_SWEEP)
    out = str(tmp_path / "j.nc")
    p = _sweep_process(cfg, out, quiet=False)
    first = p.stderr.readline()              # the progress bar is drawn just before Dask starts
    assert first.startswith("sweep"), first + p.communicate()[1]
    time.sleep(0.3)
    _, err = _ctrl_c(p)
    assert p.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("sweep")]
    assert len(lines) == 1 and lines[0].startswith("meso-ddt: interrupted: 0 of 6 points kept"), err
    from meso_ddt.studies import open_sweeps
    assert not os.path.exists(out) or open_sweeps(out)["/"].attrs["n_done"] == 0


# -- the tube threshold -----------------------------------------------------------

def test_tube_threshold_write_fails_keeps_its_runs_and_a_rerun_computes_only_the_others(tmp_path, capsys,
                                                                                        monkeypatch, address):
    from helpers import TINY_TUBE
    from meso_ddt.studies import tube
    cfg = tmp_path / "tube.toml"
    cfg.write_text(TINY_TUBE)
    out = str(tmp_path / "t.nc")
    args = ["tube-threshold", str(cfg), "--lo", "40", "--hi", "80", "--tol", "10", "--x-min", "5e-4",
            "--scheduler", address, "-q", "-o", out]
    with monkeypatch.context() as m:
        m.setattr(tube, "CHECKPOINT_INTERVAL", 0.0)
        _fail_on_call(m, tube, "write_netcdf", 2)        # the first run's write works, then the disk is full
        assert main(args) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "solver failure" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"meso-ddt: error: no space left on device writing {out}; 1 runs are kept in {out}; "
                           f"a rerun of the same command computes only the runs not there"), err
    with xr.open_dataset(out) as ds:
        assert ds.sizes["run"] == 1
        first = {k: ds[k].values[0].item() for k in ("u_p", "wall_time", "ignited")}
    assert main(args) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["message"] == "converged" and ds.sizes["run"] > 1
        i = int(np.flatnonzero(ds.u_p.values == first["u_p"])[0])
        assert ds.wall_time.values[i] == first["wall_time"]         # taken from the file, not run again
        assert int(ds.ignited.values[i]) == first["ignited"]
        assert float(ds.u_p_hi - ds.u_p_lo) <= 10.0


# -- mapping a failed write back to the OS error -----------------------------------

def test_errno_of_takes_the_carried_errno_then_the_file_system(tmp_path, monkeypatch):
    import shutil
    from collections import namedtuple

    from meso_ddt import ioerrors
    path = str(tmp_path / "x.nc")
    assert ioerrors.errno_of(OSError(errno.EDQUOT, "quota"), path) == errno.EDQUOT
    try:                                       # an error raised while handling the OS error
        try:
            raise OSError(errno.ENOSPC, "full")
        except OSError:
            raise RuntimeError("NetCDF: HDF error")
    except RuntimeError as e:
        assert ioerrors.errno_of(e, path) == errno.ENOSPC
    usage = namedtuple("usage", "total used free")
    hdf = RuntimeError("NetCDF: HDF error")
    monkeypatch.setattr(shutil, "disk_usage", lambda d: usage(1 << 40, 1 << 39, 1 << 39))
    f = ioerrors.failure(hdf, path, t=3.14e-5)
    assert f.errno == errno.EIO and str(f) == f"input/output error writing {path} at t = 31.4 us " \
                                              f"(NetCDF: HDF error)"
    assert ioerrors.errno_of(hdf, path, need=1 << 40) == errno.ENOSPC      # less free than the write needed
    monkeypatch.setattr(shutil, "disk_usage", lambda d: usage(1 << 30, 1 << 30, 1000))
    f = ioerrors.failure(hdf, path, t=3.14e-5, kept="kept: 3 frames")
    assert str(f) == f"no space left on device writing {path} at t = 31.4 us; kept: 3 frames"


def test_resume_command_replaces_the_restart_file():
    from meso_ddt.ioerrors import resume_command
    assert resume_command(["run", "a b.toml", "-o", "o.nc", "--restart", "old.nc"], "o.nc.restart.nc") == \
        "meso-ddt run 'a b.toml' -o o.nc --restart o.nc.restart.nc"
    assert resume_command(["sweep", "s.toml", "-o", "s.nc"]) == "meso-ddt sweep s.toml -o s.nc"


def test_full_disk_when_the_summary_is_written_keeps_every_frame(tmp_path, capsys, monkeypatch):
    from meso_ddt.transient import writer
    orig, calls = writer.FrameWriter.close, [0]

    def close(self, attrs=None):
        calls[0] += 1
        if calls[0] == 1:
            raise ENOSPC
        return orig(self, attrs)

    monkeypatch.setattr(writer.FrameWriter, "close", close)
    out = str(tmp_path / "f.nc")
    assert main(["run", _cfg(tmp_path, "f.toml", 1e-6), "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out} at t = 1 us; kept: 5 frames "
                          f"(t = 0 to 1 us) in {out} and the restart file {out}.restart.nc (t = 1 us)")
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] == 5


def test_ctrl_c_on_a_tube_threshold_keeps_its_runs(tmp_path, capsys, monkeypatch, address):
    from helpers import TINY_TUBE
    from meso_ddt.studies import tube
    cfg = tmp_path / "tube.toml"
    cfg.write_text(TINY_TUBE)
    out = str(tmp_path / "c.nc")
    args = ["tube-threshold", str(cfg), "--lo", "40", "--hi", "80", "--tol", "10", "--x-min", "5e-4",
            "--scheduler", address, "-q", "-o", out]
    orig = tube.threshold

    def ctrl_c_after_the_bracket(base, lo, hi, map_runs=None, **kw):
        map_runs([lo, hi])
        raise KeyboardInterrupt

    monkeypatch.setattr(tube, "threshold", ctrl_c_after_the_bracket)
    assert main(args) == 130
    err = capsys.readouterr().err
    assert err == (f"meso-ddt: interrupted: 2 runs kept in {out} (2 computed now); a rerun computes only the "
                   f"others; to go on, run: meso-ddt {' '.join(args)}\n")
    with xr.open_dataset(out) as ds:
        assert ds.sizes["run"] == 2 and ds.attrs["message"] == "interrupted"
        walls = sorted(ds.wall_time.values.tolist())
    monkeypatch.setattr(tube, "threshold", orig)
    assert main(args) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["message"] == "converged"
        assert sorted(ds.wall_time.values[ds["round"].values == 0].tolist()) == walls   # the bracket, not rerun


def test_the_worker_wrapper_starts_python_deaf_to_sigint(tmp_path):
    import subprocess
    import sys

    from meso_ddt.studies.cluster import deaf_python
    exe = deaf_python(str(tmp_path), sys.executable)
    code = "import signal; print(signal.getsignal(signal.SIGINT) == signal.SIG_IGN)"
    r = subprocess.run([exe, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "True", r.stderr
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.stdout.strip() == "False", r.stderr                     # without the wrapper it hears it


def test_a_netcdf_error_anywhere_is_a_write_failure_not_a_solver_failure(tmp_path, capsys, monkeypatch):
    """Where no write handler maps it (the output file opened on a disk that
    filled since the check), netCDF's RuntimeError still reads as a write
    failure of the output."""
    import shutil
    from collections import namedtuple

    from meso_ddt.transient import tuberun

    def opened_on_a_full_disk(self):
        raise RuntimeError("NetCDF: HDF error")

    usage = namedtuple("usage", "total used free")
    out = str(tmp_path / "g.nc")
    cfg = _cfg(tmp_path, "g.toml", 1e-6)
    monkeypatch.setattr(tuberun.TubeRun, "_open_writer", opened_on_a_full_disk)
    monkeypatch.setattr(shutil, "disk_usage", lambda d: usage(1 << 30, 1 << 30, 0))
    assert main(["run", cfg, "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out}; to go on") and \
        "solver failure" not in err


def test_a_steady_result_that_does_not_fit_is_a_write_failure(tmp_path, capsys, monkeypatch):
    def full(self, *a, **kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(xr.Dataset, "to_netcdf", full)
    out = str(tmp_path / "s.nc")
    assert main(["steady", "--inert", "-N", "20", "-o", out]) == 1
    assert capsys.readouterr().err == (f"meso-ddt: error: no space left on device writing {out}; to go on, "
                                       f"free space (or fix the cause) and run: meso-ddt steady --inert -N 20 "
                                       f"-o {out}\n")
    assert not os.listdir(tmp_path)             # nothing half-written left


def test_full_disk_in_the_writers_thread_keeps_the_frames_written_whole(tmp_path, capsys, monkeypatch, straight):
    """The writer's thread writes a block (here only when flushed, at each
    restart file) and finds the disk full: the run stops with the one line
    of a full disk, naming the frames of the blocks written before, and
    the resume is bit for bit."""
    from meso_ddt.transient import writer
    monkeypatch.setattr(writer, "SYNC_EVERY", 1e9)     # blocks at the restart files (1 and 2 us) only
    _fail_on_call(monkeypatch, writer.FrameWriter, "_write_block", 2)
    cfg = _cfg(tmp_path, "g.toml", 2e-6)
    out = str(tmp_path / "g.nc")
    assert main(["run", cfg, "-q", "-o", out]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith(f"meso-ddt: error: no space left on device writing {out} at t = 2 us; "
                          f"kept: 5 frames (t = 0 to 1 us) in {out} and the restart file "
                          f"{out}.restart.nc (t = 1 us); to go on, free space")
    with xr.open_dataset(out) as ds:
        assert ds.sizes["t_frame"] == 5
        assert ds.attrs["status"].startswith("stopped: no space left on device")
    monkeypatch.undo()
    assert main(["run", cfg, "-q", "-o", out, "--restart", out + ".restart.nc"]) == 0
    _same_files(straight, out)
