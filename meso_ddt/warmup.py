"""The first run on a cold Numba cache: its kernel groups compiled in
parallel processes, then loaded (docs/numerics.md, "Compiling the
kernels").

A tube run's kernels fall in two groups that share no kernel: the bulk
scheme's (``run.scheme``) and the hot-spot spheres'. On a cold cache
:func:`before_run` compiles each group in a process of its own, at the
same time, with the run's own argument types (a tiny run of the same
config: a few cells, the spheres off, for the bulk; the run's spheres on a
few cells, one chunk, for the spheres), and waits; the run then loads
every kernel from the cache. Compiling sequentially in one process costs
the sum of the groups, in parallel about the larger one.

The check that the cache is cold is cheap: the cache index of each
group's main kernel (:data:`BULK_KERNELS`, the spheres' ``sphere_chunk``)
is read, not loaded; a group whose index holds specializations of the
current source is taken as warm (a run with other argument types, another
solid say, then compiles what it lacks in the run, as without the
warm-up). Nothing here changes a result: the same kernels compiled with
the same types, only earlier and elsewhere.

The steady commands (``steady``, ``threshold``) compile one chain (the
steady path's ``march`` calls the sphere step): nothing to run in
parallel; :func:`before_steady` only says, on a cold cache, that it is
compiling. ``MESO_DDT_WARMUP=0`` turns the parallel compile off.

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
# seconds, measured on 2 quiet cores (bench_first_run.py): the cold compile
# of each group alone, of the steady chain, and a warm start of the
# reference run / of a threshold (imports, cache loads); the printed line's
# estimates
COMPILE_S = {"bulk": 20.0, "spheres": 16.0, "steady": 21.0}
WARM_START_S = {"run": 1.5, "steady": 1.5}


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
    stream = sys.stderr if stream is None else stream
    if not quiet:
        print(compiling_line(max(COMPILE_S[g] for g in groups), WARM_START_S["run"]), file=stream, flush=True)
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
        finally:
            wait_groups(procs)
    return time.perf_counter() - t0


def _compile_quietly(group, data) -> None:
    try:
        GROUPS[group](data)
    except Exception:                            # the run itself meets it again and reports it
        pass


def before_steady(params, quiet: bool = False, stream=None) -> bool:
    """Before a steady solve of ``params``: on a cold cache say so in one
    line (unless ``quiet``); True if cold."""
    if not enabled():
        return False
    from .params import Params
    melt = (params or Params()).melt != "off"
    if is_cached(_kernel(STEADY_KERNELS[melt])):
        return False
    if not quiet:
        print(compiling_line(COMPILE_S["steady"], WARM_START_S["steady"]),
              file=sys.stderr if stream is None else stream, flush=True)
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
    if check_writable(output, probe=False):
        return 0.0
    try:
        cfg = api.run_config(config, set)
    except (ParameterError, OSError):
        return 0.0
    return before_run(cfg)


def for_steady(set=None, values=None, method="numba") -> bool:
    """``meso-ddt steady``/``threshold``'s start: :func:`before_steady`
    of the parameters ``set``/``values``; bad ones are left to the command."""
    if not enabled() or method != "numba":
        return False
    from . import api
    from .params import ParameterError
    try:
        p = api.parameters(set, **(values or {}))
    except ParameterError:
        return False
    return before_steady(p)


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
