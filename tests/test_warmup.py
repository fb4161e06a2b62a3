"""The first run on a cold cache (meso_ddt.warmup): the groups compiled
in parallel are the run's own specializations; the one line; nothing
happens on a warm cache, with the warm-up off, or for a bad command."""
import io
import os
import tomllib

import pytest

from meso_ddt import warmup
from meso_ddt._numba import CACHE, njit
from meso_ddt.transient.config import load_config

REF = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "runs", "hmx_piston_85p6.toml")


@njit(cache=False)
def _uncached(x):
    return x + 1.0


@njit(cache=True)
def _cached(x):
    return 2.0 * x


def test_is_cached_reads_the_index():
    """A kernel without an on-disk cache is never warm; a cached one is
    once a call has compiled (or loaded) it."""
    _uncached(1.0)
    assert not warmup.is_cached(_uncached)
    if not CACHE:
        pytest.skip("MESO_DDT_NUMBA_CACHE is off: no index to read")
    _cached(1.0)
    assert warmup.is_cached(_cached)


def _overloads():
    from meso_ddt.transient.implicit.stepping import advance
    from meso_ddt.transient.spheres import sphere_chunk
    return {k.__name__: len(k.py_twin.overloads) for k in (advance, sphere_chunk)}


def test_groups_compile_the_runs_own_specializations():
    """The children's tiny runs hand the run's kernels the run's argument
    types: after both groups, a run of the config (a short bed, a few
    steps) needs no new specialization of the groups' main kernels (on a
    cold cache it would compile them afresh, and the warm-up had been for
    nothing)."""
    from meso_ddt.transient import TubeRun
    data = tomllib.loads(load_config(REF).to_toml())
    warmup.compile_bulk(data)
    warmup.compile_spheres(data)
    before = _overloads()
    assert all(v >= 1 for v in before.values()), before       # the tiny runs called them
    data["grid"]["length"] = 40 * data["grid"]["dx"]
    data["run"]["t_end"] = 5e-8
    from meso_ddt.transient.config import config_from_dict
    TubeRun(config_from_dict(data), keep_frames=False).run()
    assert _overloads() == before


def test_warm_cache_does_nothing(capsys):
    cfg = load_config(REF)
    cfg_groups = warmup.cold_groups(cfg) if CACHE else []
    if cfg_groups:
        pytest.skip(f"cold cache here ({cfg_groups}): the other tests warm it")
    assert warmup.before_run(cfg) == 0.0
    assert capsys.readouterr().err == ""


def test_cold_cache_says_one_line_and_compiles_groups_side_by_side(monkeypatch):
    """Two cold groups: the first compiled here, the second in a process
    started before it and waited for; one line said first."""
    calls = []
    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "cold_groups", lambda cfg: ["bulk", "spheres"])
    monkeypatch.setattr(warmup, "start_groups", lambda groups, path: calls.append(("start", groups,
                                                                                   os.path.exists(path))) or {})
    monkeypatch.setattr(warmup, "wait_groups", lambda procs: calls.append(("wait",)) or {})
    monkeypatch.setitem(warmup.GROUPS, "bulk", lambda data: calls.append(("here", data["grid"]["dx"])))
    out = io.StringIO()
    warmup.before_run(load_config(REF), stream=out)
    assert calls == [("start", ["spheres"], True), ("here", 1e-5), ("wait",)]
    line = out.getvalue()
    assert line.count("\n") == 1 and line.startswith("compiling kernels once, about ")
    assert "later runs start in about" in line


def test_one_cold_group_is_left_to_the_run(monkeypatch):
    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "cold_groups", lambda cfg: ["spheres"])
    monkeypatch.setattr(warmup, "start_groups", lambda *a: pytest.fail("nothing to overlap"))
    out = io.StringIO()
    assert warmup.before_run(load_config(REF), stream=out) == 0.0
    assert out.getvalue().startswith("compiling kernels once")


@pytest.mark.parametrize("value", ["0", "off", "no"])
def test_off_by_env(monkeypatch, value):
    monkeypatch.setenv(warmup.ENV, value)
    assert not warmup.enabled()


def test_bad_command_left_to_the_command(monkeypatch, tmp_path):
    """A config or output the command refuses: no warm-up (the command
    reports every problem, at once, before any work)."""
    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "before_run", lambda cfg: pytest.fail("warmed up a bad command"))
    assert warmup.for_run(REF, ["grid.dx=abc"], str(tmp_path / "x.nc")) == 0.0
    assert warmup.for_run(REF, None, str(tmp_path / "no" / "such" / "x.nc")) == 0.0
    assert warmup.for_run(REF, None, None) == 0.0
    monkeypatch.setattr(warmup, "before_steady", lambda p: pytest.fail("warmed up a bad command"))
    assert not warmup.for_steady(["phi0=2"])
    assert not warmup.for_steady(None, None, "numba", "/proc/meso_ddt_test.nc")
    assert not warmup.for_steady(None, None, "scipy")


def test_the_line_goes_to_a_terminal_only(monkeypatch, capsys):
    """By default the line goes to stderr where it is a terminal, as the
    progress bar: a captured or logged stream gets nothing."""
    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "cold_groups", lambda cfg: ["spheres"])
    warmup.before_run(load_config(REF))
    assert capsys.readouterr().err == ""


def test_cold_steady_says_one_line(monkeypatch):
    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "is_cached", lambda kernel: False)
    monkeypatch.setattr(warmup, "start_groups", lambda *a: pytest.fail("the steady chain is compiled in one process"))
    out = io.StringIO()
    assert warmup.before_steady(None, stream=out)
    assert out.getvalue().startswith("compiling kernels once, about ") and out.getvalue().count("\n") == 1


def test_interrupt_stops_the_children(monkeypatch):
    """Ctrl-C while this process compiles its group: the child is killed
    at once, not waited for."""
    import subprocess
    import sys
    procs = {}

    def start(groups, arg):
        procs["spheres"] = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
        return procs

    def interrupted(data):
        raise KeyboardInterrupt

    monkeypatch.setattr(warmup, "enabled", lambda: True)
    monkeypatch.setattr(warmup, "cold_groups", lambda cfg: ["bulk", "spheres"])
    monkeypatch.setattr(warmup, "start_groups", start)
    monkeypatch.setitem(warmup.GROUPS, "bulk", interrupted)
    with pytest.raises(KeyboardInterrupt):
        warmup.before_run(load_config(REF), quiet=True)
    assert procs["spheres"].poll() is not None
