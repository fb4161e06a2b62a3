"""The first run on a cold Numba cache: independent kernel groups
compiled side by side in two processes, then loaded (README, "Numba
cache").

A tube run's kernels fall in two groups that share no kernel: the bulk
scheme's (``run.scheme``) and the hot-spot spheres'. On a cold cache
:func:`before_run` says so in one line, compiles the bulk group here and
the spheres in a child process at the same time, each with the run's own
argument types (tiny runs of the same config: a few cells, the spheres
off, for the bulk; one chunk of the run's spheres on a few cells at rest,
for the spheres), and waits; the run then finds every kernel compiled or
in the cache. Serially the compile costs the sum of the groups, side by
side about the larger one.

The steady commands (``steady``, ``threshold``) compile one chain (the
path's ``march`` calls the sphere step and the path's bulk step):
:func:`before_steady` only says the line. Split in two processes (the
sphere step in a child, by signature) the chain gained nothing: ``march``
links and optimises the sphere step's code again, and each process compiles
Numba's own helpers (``np.empty``, ``max``, ...) afresh.

The check for a cold cache is cheap: the cache index of each group's main
kernel (:data:`BULK_KERNELS`, :data:`SPHERE_KERNEL`,
:data:`STEADY_KERNELS`) is read, not loaded; a group whose index holds a
specialization of the current source is taken as warm (a run with other
argument types, another solid say, then compiles what it lacks itself, as
without the warm-up). Nothing here changes a result: the same kernels,
compiled with the same types, only earlier and elsewhere. A group that
fails here is left to the command, which meets the error itself.
``MESO_DDT_WARMUP=0`` turns the warm-up off.

    python -m meso_ddt.warmup GROUP CONFIG.toml     # one group (the child process)
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import tomllib

ENV = "MESO_DDT_WARMUP"

# the main kernel of each bulk scheme (the group's sentinel: its cache index
# says whether the group is compiled); a scheme not listed is not warmed up
BULK_KERNELS = {
    "implicit": ("meso_ddt.transient.implicit.stepping", "advance"),
    "explicit": ("meso_ddt.transient.stepper", "bulk_chunk"),
}
SPHERE_KERNEL = ("meso_ddt.transient.spheres", "sphere_chunk")
STEADY_KERNELS = {False: ("meso_ddt.steady.path", "march"), True: ("meso_ddt.steady.path", "march_melt")}

# the tiny runs of the children: cells of the bulk's run, of the spheres' chunk
WARM_CELLS = 16
# the printed line's estimates (s, 2 quiet cores): the cold compile of each
# run group alone (bulk, spheres; side by side the larger one), of the
# steady chain, and a warm start (imports, cache loads) of a run / a steady
# command
COMPILE_S = {"bulk": 20.0, "spheres": 16.0, "steady": 21.0}
WARM_START_S = {"run": 2.0, "steady": 1.5}


def enabled() -> bool:
    """True unless ``MESO_DDT_WARMUP`` says off, or the Numba cache is off
    (``MESO_DDT_NUMBA_CACHE=0``: nothing compiled elsewhere could be loaded)."""
    from ._numba import CACHE
    off = os.environ.get(ENV, "1").strip().lower() in ("0", "off", "false", "no")
    return CACHE and not off


def _kernel(where):
    from importlib import import_module
    module, name = where
    return getattr(import_module(module), name)


def is_cached(kernel) -> bool:
    """True if the Numba cache holds a specialization of ``kernel`` (a
    :class:`meso_ddt._numba.Kernel`, as Python calls it) compiled from its
    current source: its index file is read, nothing is loaded."""
    disp = getattr(kernel, "py_twin", kernel)
    cache = getattr(disp, "_cache", None)
    cache_file = getattr(cache, "_cache_file", None)
    if cache_file is None:                       # no on-disk cache: never warm
        return False
    try:
        return bool(cache_file._load_index())
    except Exception:                            # an unreadable index: Numba recompiles, so do we
        return False


def cold_groups(cfg) -> list[str]:
    """The kernel groups of the run ``cfg`` (a RunConfig) the cache lacks."""
    groups = []
    bulk = BULK_KERNELS.get(cfg.scheme)
    if bulk is not None and not is_cached(_kernel(bulk)):
        groups.append("bulk")
    if cfg.spheres.enabled and not is_cached(_kernel(SPHERE_KERNEL)):
        groups.append("spheres")
    return groups


def compiling_line(compile_s: float, warm_s: float) -> str:
    """The one line said before a first compile."""
    return (f"compiling kernels once, about {compile_s:.0f} s; later runs start in about "
            f"{warm_s:.0f} s")


def _say(line: str, stream) -> None:
    """``line`` to ``stream``; by default to stderr where it is a terminal
    (as the progress bar: a log or a captured stream gets nothing)."""
    if stream is None:
        stream = sys.stderr
        if not getattr(stream, "isatty", lambda: False)():
            return
    print(line, file=stream, flush=True)


def before_run(cfg, quiet: bool = False, stream=None) -> float:
    """Before the tube run ``cfg``: on a cold cache, say so in one line
    (unless ``quiet``) and, if both groups are cold, compile them side by
    side (the first here, the second in a child process); returns the wall
    time spent (s; 0 when nothing was compiled here). A group that fails
    is left to the run to compile (its error is the run's to report)."""
    if not enabled():
        return 0.0
    groups = cold_groups(cfg)
    if not groups:
        return 0.0
    if not quiet:
        _say(compiling_line(max(COMPILE_S[g] for g in groups), WARM_START_S["run"]), stream)
    if len(groups) == 1:                         # nothing to overlap: the run compiles it
        return 0.0
    t0 = time.perf_counter()
    text = cfg.to_toml()
    with tempfile.TemporaryDirectory(prefix="meso_ddt_warmup_") as tmp:
        path = os.path.join(tmp, "run.toml")
        with open(path, "w") as f:
            f.write(text)
        # the first group here, the others in processes of their own meanwhile
        procs = start_groups(groups[1:], path)
        try:
            _compile_quietly(groups[0], tomllib.loads(text))
        except BaseException:                    # Ctrl-C: the children go too, at once
            stop_groups(procs)
            raise
        wait_groups(procs)
    return time.perf_counter() - t0


def _compile_quietly(group, data) -> None:
    try:
        GROUPS[group](data)
    except Exception:                            # the run itself meets it again and reports it
        pass


def before_steady(params, quiet: bool = False, stream=None) -> bool:
    """Before a steady solve of ``params`` on a cold cache: the one line
    (unless ``quiet``); True if cold. The steady chain is compiled by the
    command itself: split in two processes it gained nothing (the path's
    ``march`` links and optimises the sphere step again, and each process
    compiles Numba's own helpers afresh; README, "Numba cache")."""
    if not enabled():
        return False
    from .params import Params
    melt = (params or Params()).melt != "off"
    if is_cached(_kernel(STEADY_KERNELS[melt])):
        return False
    if not quiet:
        _say(compiling_line(COMPILE_S["steady"], WARM_START_S["steady"]), stream)
    return True


def start_groups(groups, config_path) -> dict:
    """Start one process per group compiling it for the run file
    ``config_path``: {group: Popen}."""
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")   # this copy of meso_ddt
    return {g: subprocess.Popen([sys.executable, "-m", "meso_ddt.warmup", g, config_path], env=env,
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
            for g in groups}


def wait_groups(procs) -> dict:
    """Wait for the processes of :func:`start_groups`: {group: exit
    status}. Interrupted (Ctrl-C), they are killed."""
    try:
        return {g: p.wait() for g, p in procs.items()}
    finally:
        stop_groups(procs)


def stop_groups(procs) -> None:
    """Kill the processes of :func:`start_groups` still running."""
    for p in procs.values():
        if p.poll() is None:
            p.kill()
            p.wait()


# -- the commands' start ------------------------------------------------------
def for_run(config, set=None, output=None) -> float:
    """``meso-ddt run``'s start: :func:`before_run` of the run file
    ``config`` with ``set``; a bad config or output is left to the
    command to report (with every other problem): nothing is done."""
    if not enabled() or output is None:
        return 0.0
    from . import api
    from .output import check_writable
    from .params import ParameterError
    if check_writable(output):                  # the command's own check (a real block written)
        return 0.0
    try:
        cfg = api.run_config(config, set)
    except (ParameterError, OSError):
        return 0.0
    return before_run(cfg)


def for_steady(set=None, values=None, method="numba", output=None) -> bool:
    """``meso-ddt steady``/``threshold``'s start: :func:`before_steady`
    of the parameters ``set``/``values``; bad ones, or an ``output`` that
    cannot be written, are left to the command."""
    if not enabled() or method != "numba":
        return False
    from . import api
    from .output import check_writable
    from .params import ParameterError
    if output is not None and check_writable(output):
        return False
    try:
        p = api.parameters(set, **(values or {}))
    except ParameterError:
        return False
    return before_steady(p)


def for_test_session() -> float:
    """A test session's start (``pytest_sessionstart`` in tests/conftest.py
    may call it): on a cold cache, the reference run's groups compiled as
    for a first run, quietly. Returns the wall time spent (s)."""
    from .transient.config import load_config
    ref = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "runs",
                       "hmx_piston_85p6.toml")
    if not enabled() or not os.path.exists(ref):
        return 0.0
    return before_run(load_config(ref), quiet=True)


# -- the children ---------------------------------------------------------------
def _tiny(data: dict, spheres: bool):
    """The run ``data`` (TOML layout) on WARM_CELLS cells for a moment (no
    output, no checkpoints); spheres as asked."""
    from .transient.config import config_from_dict
    d = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    dx = float(d["grid"]["dx"])
    d["grid"]["length"] = WARM_CELLS * dx
    d.setdefault("run", {})["t_end"] = 1e-9
    d["spheres"]["enabled"] = spheres
    out = d.setdefault("output", {})
    out.pop("checkpoint_every", None)
    return config_from_dict(d)


def compile_bulk(data: dict) -> None:
    """The bulk group: a tiny run of the config with the spheres off
    compiles the scheme's kernels, the drive's and the model's, with the
    run's types."""
    from .transient import TubeRun
    TubeRun(_tiny(data, spheres=False), keep_frames=False).run()


def compile_spheres(data: dict) -> None:
    """The spheres group: one chunk of the config's spheres on a few cells
    at rest (nothing deposited) compiles ``sphere_chunk`` and the sphere
    step with the run's types."""
    import numpy as np

    from .transient.bulk import StageRecord
    from .transient.tuberun import make_spheres
    sph = make_spheres(_tiny(data, spheres=True))
    n = sph.n
    rec = StageRecord(0.0, 1e-12, np.zeros((3, n)), np.full((3, n), 0.5), np.full((3, n), np.nan), np.zeros(n))
    try:
        sph.advance(rec)
    except RuntimeError:                         # a sphere refusing this made-up state: compiled all the same
        pass


GROUPS = {"bulk": compile_bulk, "spheres": compile_spheres}


def main(argv=None) -> int:
    group, path = (sys.argv[1:] if argv is None else argv)[:2]
    with open(path, "rb") as f:
        data = tomllib.load(f)
    GROUPS[group](data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
