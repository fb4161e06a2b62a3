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

The steady commands (``steady``, ``threshold``) compile one chain: the
path's ``march`` calls the sphere step and the path's bulk step.
:func:`before_steady` compiles the sphere step (the larger half) in a child
and the bulk step here, by signature, then leaves ``march`` to the command.

The check for a cold cache is cheap: the cache index of each group's main
kernel (:data:`BULK_KERNELS`, :data:`SPHERE_KERNEL`,
:data:`STEADY_KERNELS`) is read, not loaded; a group whose index holds a
specialization of the current source is taken as warm (a run with other
argument types, another solid say, then compiles what it lacks itself, as
without the warm-up). Nothing here changes a result: the same kernels,
compiled with the same types, only earlier and elsewhere. A group that
fails here is left to the command, which meets the error itself.
``MESO_DDT_WARMUP=0`` turns the warm-up off.

    python -m meso_ddt.warmup GROUP ARG     # one group (the child process)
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
# steady chain with its halves side by side (21 s serially, the sphere step
# ~45 % of it overlapped with the end state and bulk step ~20 %), and a warm
# start (imports, cache loads) of a run / a steady command
COMPILE_S = {"bulk": 20.0, "spheres": 16.0, "steady": 17.0}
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


def is_cached(kernel, python: bool = True) -> bool:
    """True if the Numba cache holds a specialization of ``kernel`` (a
    :class:`meso_ddt._numba.Kernel`: as Python calls it, or with ``python
    = False`` as kernels call it) compiled from its current source: its
    index file is read, nothing is loaded."""
    disp = getattr(kernel, "py_twin", kernel) if python else kernel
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
    (unless ``quiet``) and compile the cold groups in parallel processes;
    returns the wall time spent (s; 0 on a warm cache). A group whose
    process fails is left to the run to compile (its error is the run's to
    report)."""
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


def before_steady(params, quiet: bool = False, stream=None) -> float:
    """Before a steady solve of ``params`` on a cold cache: one line
    (unless ``quiet``), then the sphere step compiled in a child process
    while this one compiles the path's bulk step; the path's ``march``,
    which calls both, then compiles in the command. Returns the wall time
    spent (s; 0 on a warm cache)."""
    if not enabled():
        return 0.0
    from .params import Params
    p = params or Params()
    melt = p.melt != "off"
    if is_cached(_kernel(STEADY_KERNELS[melt])):
        return 0.0
    if not quiet:
        _say(compiling_line(COMPILE_S["steady"], WARM_START_S["steady"]), stream)
    t0 = time.perf_counter()
    from .sphere.driver import sphere_step, sphere_step_melt
    procs = {}
    if not is_cached(sphere_step_melt if melt else sphere_step, python=False):
        procs = start_groups(["sphere_step"], "melt" if melt else "plain")
    try:
        _compile_quietly("steady_bulk", p)
    except BaseException:                        # Ctrl-C: the child goes too, at once
        stop_groups(procs)
        raise
    wait_groups(procs)
    return time.perf_counter() - t0


def start_groups(groups, arg) -> dict:
    """Start one process per group compiling it (``arg``: the run file of
    the run groups, ``melt``/``plain`` for the sphere step): {group: Popen}."""
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")   # this copy of meso_ddt
    return {g: subprocess.Popen([sys.executable, "-m", "meso_ddt.warmup", g, arg], env=env,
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


def for_steady(set=None, values=None, method="numba", output=None) -> float:
    """``meso-ddt steady``/``threshold``'s start: :func:`before_steady`
    of the parameters ``set``/``values``; bad ones, or an ``output`` that
    cannot be written, are left to the command."""
    if not enabled() or method != "numba":
        return 0.0
    from . import api
    from .output import check_writable
    from .params import ParameterError
    if output is not None and check_writable(output):
        return 0.0
    try:
        p = api.parameters(set, **(values or {}))
    except ParameterError:
        return 0.0
    return before_steady(p)


def for_test_session() -> float:
    """A test session's start (``pytest_sessionstart`` in tests/conftest.py
    may call it): on a cold cache, the reference run's groups, then the
    steady chain's halves, compiled as for a first run, quietly. Returns
    the wall time spent (s)."""
    from .params import Params
    from .transient.config import load_config
    ref = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "runs",
                       "hmx_piston_85p6.toml")
    if not enabled() or not os.path.exists(ref):
        return 0.0
    return before_run(load_config(ref), quiet=True) + before_steady(Params(), quiet=True)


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


# the sphere step's arguments as the steady path and the spheres' chunk pass
# them: (T, lam, stp, grid, F, sp, wk, bufs, res), float64 arrays in C order
# of these dimensions
_SPHERE_STEP_DIMS = (1, 1, 1, 2, 2, 1, 2, 2, 1)


def compile_sphere_step(melt: bool) -> None:
    """The steady chain's larger half: the sphere step (with melting if
    ``melt``), as kernels call it."""
    from numba import types

    from .sphere.driver import sphere_step, sphere_step_melt
    arr = {1: types.float64[::1], 2: types.float64[:, ::1]}
    (sphere_step_melt if melt else sphere_step).compile(tuple(arr[d] for d in _SPHERE_STEP_DIMS))


def compile_steady_bulk(params) -> None:
    """The steady chain's other half: the end state (the model's Python
    face, which the solve calls first) and the path's bulk step for the
    model of ``params``, as ``march`` calls it."""
    from numba import types

    from .model import model_for
    from .steady.endstate import end_state
    from .steady.path import bulk_advance
    end_state(85.6, params)
    v, f = types.float64[::1], types.float64
    bulk_advance.compile((v, f, f, v, bulk_advance.typeof_pyval(model_for(params).m), f))


GROUPS = {"bulk": compile_bulk, "spheres": compile_spheres, "steady_bulk": compile_steady_bulk}


def main(argv=None) -> int:
    group, arg = (sys.argv[1:] if argv is None else argv)[:2]
    if group == "sphere_step":
        compile_sphere_step(arg == "melt")
        return 0
    with open(arg, "rb") as f:
        data = tomllib.load(f)
    GROUPS[group](data)
    return 0


if __name__ == "__main__":
    sys.exit(main())
