"""The tube's ignition threshold on Dask (README, Transient studies; docs/model.md, section 8):
``meso-ddt tube-threshold CONFIG.toml [--set ...] [--lo U --hi U] [--tol 0.05]
[--x-min X] [--workers W | --scheduler ADDRESS] -o FILE.nc``.

k-section: each round runs W speeds at once, one per worker (each run
single-threaded), and shrinks the bracket W + 1-fold, so W workers need
ceil(log((hi - lo)/tol)/log(W + 1)) rounds after the bracket check; with
one worker it is the serial bisection, step for step. The result does
not depend on the cluster beyond that (every run is deterministic), and
any W gives the serial threshold within ``tol``.

The file (:func:`to_dataset`): 0-d ``u_p_threshold``, ``u_p_lo``,
``u_p_hi``, ``tol`` (m s-1) and, along ``run``, every run's ``u_p``,
``ignited``, ``ignition_time``, ``ignition_distance``, ``ignition_x0``,
``ignition_zone``, ``u_piston_at_ignition``, ``D_local_over_D_steady``,
``wall_time``, ``compile_time`` and ``round`` (0: the bracket check); the drive, the bed
length, ``dx`` and ``x_min`` as attributes, with the run configuration as
TOML. It is written (atomically) when the first run finishes, then at
most every :data:`CHECKPOINT_INTERVAL` s as runs finish, and at the end,
so an interrupted or failed search keeps its runs; a rerun of the same
command (same config, ``x_min``) takes the runs it finds there and
computes only the others.
"""
from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from .. import tomlio
from ..bisection import rounds_needed
from ..ioerrors import Interrupted
from ..output import check_writable, global_attrs, var_attrs, write_netcdf
from ..progress import Progress
from ..spec import ParameterError
from ..records import RunRecord
from ..transient.threshold import run_record, threshold
from .cluster import close_quietly, connect, single_thread
from .store import PeriodicWriter

KIND = "tube_threshold"
CHECKPOINT_INTERVAL = 5.0       # s (wall clock) between writes of the file while runs finish
RUN_VARS = ("u_p", "ignited") + RunRecord.EVENT + ("wall_time", "compile_time", "round")


def tube_point(base: dict, u_p: float, x_min: float) -> RunRecord:
    """One threshold run on a worker (single-threaded): its record."""
    single_thread()
    return run_record(base, u_p, x_min)


def default_bracket(cfg, lo=None, hi=None) -> tuple[float, float]:
    """(lo, hi) with the ends not given (None) set around the steady
    threshold of the run's parameters: 0.8x and 1.2x (m/s)."""
    if lo is not None and hi is not None:
        return lo, hi
    from ..steady import threshold as steady_threshold
    u = steady_threshold(cfg.params, N=cfg.spheres.N, tol=0.05, lo=1.0, hi=1000.0).u_p_threshold
    return (round(0.8 * u, 2) if lo is None else lo), (round(1.2 * u, 2) if hi is None else hi)


def to_dataset(cfg, x_min, tol, runs, result=None, message="", workers=1) -> xr.Dataset:
    """The tube-threshold file's Dataset (see the module docstring)."""
    nan = math.nan
    rows = [r.encode() for r in runs]
    cols = {k: [r.get(k, nan) for r in rows] for k in RUN_VARS}
    data = {k: ("run", np.asarray(cols[k], dtype=float), var_attrs(k)) for k in RUN_VARS
            if k not in ("ignited", "ignition_zone", "round")}
    data["ignited"] = ("run", np.asarray(cols["ignited"], dtype=np.int8), var_attrs("ignited"))
    data["round"] = ("run", np.asarray(cols["round"], dtype=np.int32), var_attrs("round"))
    data["ignition_zone"] = ("run", np.asarray([str(z) if isinstance(z, str) else "" for z in
                                                cols["ignition_zone"]], dtype=object),
                             var_attrs("ignition_zone"))
    r = result
    for k, v in (("u_p_threshold", r.u_p_threshold if r else nan), ("u_p_lo", r.u_p_lo if r else nan),
                 ("u_p_hi", r.u_p_hi if r else nan), ("tol", tol)):
        data[k] = ((), float(v), var_attrs(k, KIND))
    ds = xr.Dataset(data, coords={"run": ("run", np.arange(len(runs), dtype=np.int32), var_attrs("run"))})
    attrs = global_attrs("meso_ddt tube ignition threshold", cfg.to_toml())
    attrs.update(meso_ddt_kind=KIND, drive=cfg.drive, length=cfg.length, dx=cfg.length / cfg.n_cells,
                 x_min=float(x_min), workers=int(workers), rounds=int(r.rounds) if r else 0,
                 monotone=int(not (r and r.non_monotone)), message=message)
    if r and r.non_monotone:
        attrs["non_monotone"] = "; ".join(f"{a:g} m/s ignites, {b:g} m/s does not" for a, b in r.non_monotone)
    ds.attrs = attrs
    return ds


class _DaskMap:
    """``map_runs`` of :func:`meso_ddt.transient.threshold.threshold` on a
    Dask client: the speeds of a round at once; a speed found in ``cache``
    (runs of an earlier search of the same config, {u_p: record}) is not
    run again. ``on_run(record)`` is called as each run finishes."""

    def __init__(self, client, base, x_min, rounds, cache=None, on_run=None):
        self.client, self.base, self.x_min, self.rounds = client, base, x_min, rounds
        self.cache, self.on_run = dict(cache or {}), on_run

    def __call__(self, speeds):
        from dask.distributed import as_completed
        recs = {float(u): self.cache[float(u)] for u in speeds if float(u) in self.cache}
        futs = {self.client.submit(tube_point, self.base, float(u), self.x_min, pure=False): float(u)
                for u in speeds if float(u) not in recs}
        for u in recs:
            self._done(recs[u])
        for fut in as_completed(list(futs)):
            recs[futs[fut]] = self._done(fut.result())
        self.rounds[0] += 1
        return [recs[float(u)] for u in speeds]

    def _done(self, rec):
        rec.round = self.rounds[0]
        if self.on_run is not None:
            self.on_run(rec)
        return rec


def cached_runs(output, cfg, x_min) -> dict:
    """The runs of an earlier search in ``output`` ({u_p: record}) if it is
    a tube-threshold file of the same config and ``x_min``, else {}: a
    rerun after a failure or Ctrl-C computes only the runs not there."""
    import os
    if output is None or not os.path.isfile(output):
        return {}
    try:
        with xr.open_dataset(output, engine="netcdf4") as ds:
            ds.load()
    except (OSError, ValueError, RuntimeError):
        return {}
    a = ds.attrs
    if a.get("meso_ddt_kind") != KIND or a.get("config") != cfg.to_toml() or \
            float(a.get("x_min", math.nan)) != float(x_min):
        return {}
    out = {}
    for i in range(ds.sizes.get("run", 0)):
        rec = RunRecord.decode({k: ds[k].values[i].item() for k in RUN_VARS if k in ds})
        out[rec.u_p] = rec
    return out


def tube_threshold(config, overrides=(), lo=None, hi=None, tol=0.05, x_min=None, workers=None,
                   scheduler=None, client=None, output=None, progress=True, security=None):
    """The tube threshold of ``config`` (a TOML path or a RunConfig) with
    ``--set`` ``overrides``; ``x_min`` (m) defaults to the config's
    ``spheres.x_face`` (4 R if unset); ``lo``/``hi`` (m/s) to 0.8x/1.2x
    the steady threshold. Runs on ``client``, the ``scheduler`` address,
    or a LocalCluster of ``workers`` processes (default one per core) on
    127.0.0.1. Writes ``output`` (when the first run finishes, then at
    most every :data:`CHECKPOINT_INTERVAL` s, and at the end; runs found
    there from an earlier search of the same config are not run again)
    and returns the Dataset."""
    from ..transient.tuberun import as_config
    cfg = as_config(config, list(overrides or ()))
    errors = []
    if output is not None and (msg := check_writable(output)):
        errors.append(msg)
    if x_min is None:
        x_min = cfg.x_face
    if not (isinstance(x_min, (int, float)) and 0.0 <= x_min < cfg.length):
        errors.append(f"x_min = {x_min!r} is out of range: must be in [0, {cfg.length:g}) m (the bed)")
    if workers is not None and (int(workers) != workers or workers < 1):
        errors.append(f"workers = {workers!r} is out of range: must be an integer >= 1")
    if errors:
        raise ParameterError(errors)
    lo, hi = default_bracket(cfg, lo, hi)
    base = tomlio.loads(cfg.to_toml())
    cache = cached_runs(output, cfg, x_min)
    bar = Progress("tube threshold", progress)
    rounds, runs, state = [0], [], {"result": None, "message": "interrupted", "k": 1}
    t0 = time.perf_counter()

    def dataset(message):
        ds = to_dataset(cfg, x_min, tol, runs, state["result"], message, state["k"])
        ds.attrs["wall_time"] = time.perf_counter() - t0
        return ds

    saver = PeriodicWriter(output, lambda: write_netcdf(dataset(state["message"]), output), 0,
                           CHECKPOINT_INTERVAL, "runs")
    own_client = own_cluster = None
    interrupted = lost = None
    try:
        if client is None:
            own_client, own_cluster = connect(scheduler, workers, security)
            client = own_client
        k = state["k"] = int(workers) if workers else max(1, len(client.scheduler_info()["workers"]))
        n_rounds = 1 + rounds_needed(lo, hi, tol, k)

        def on_run(rec):
            runs.append(rec)
            if output is not None and rec.u_p not in cache:
                state["message"] = "running"
                state["computed"] = state.get("computed", 0) + 1
                saver.maybe(len(runs), first=state["computed"] == 1)

        def in_order(recs):             # a round's runs in the order of their speeds
            runs[len(runs) - len(recs):] = recs
            return recs

        def on_round(r):
            bar.update(rounds[0] / n_rounds, f"[{r.lo:.3f}, {r.hi:.3f}] m/s, {len(runs)} runs, "
                                              f"{time.perf_counter() - t0:.0f} s")

        dmap = _DaskMap(client, base, float(x_min), rounds, cache, on_run)
        bar.update(0.0, f"[{lo:g}, {hi:g}] m/s, {k} workers", force=True)
        try:
            state["result"] = threshold(base, lo, hi, tol=tol, x_face=float(x_min), k=k,
                                        map_runs=lambda us: in_order(dmap(us)), on_round=on_round)
            state["message"] = "converged"
        except ParameterError as e:
            if getattr(e, "runs", None) is not None:
                state["message"] = "not bracketed: " + "; ".join(e.errors)
            raise
    except KeyboardInterrupt as e:
        interrupted = e
        state["message"] = "interrupted"
    finally:
        bar.close()
        if output is not None and runs:
            lost = saver.final(len(runs))
        close_quietly(own_client, own_cluster)
    if lost is not None:
        lost.kept = (f"{saver.on_disk} runs are kept in {output}; a rerun of the same command computes "
                     f"only the runs not there")
        raise lost
    if interrupted is not None:
        raise Interrupted(f"{len(runs)} runs kept in {output} ({len(runs) - sum(r.u_p in cache for r in runs)} "
                          f"computed now); a rerun computes only the others") from None
    return dataset(state["message"])


def summary_text(ds) -> str:
    """What ``meso-ddt tube-threshold`` prints."""
    a = ds.attrs
    lines = [f"tube threshold      {float(ds.u_p_threshold):.3f} m/s  (bracket {float(ds.u_p_lo):.3f} - "
             f"{float(ds.u_p_hi):.3f}, tol {float(ds.tol):g} m/s)",
             f"ignition beyond     x_min = {a['x_min'] * 1e3:g} mm; drive {a['drive']}, bed "
             f"{a['length'] * 1e3:g} mm, dx {a['dx'] * 1e6:g} um",
             f"runs                {ds.sizes['run']} in {a['rounds']} rounds on {a['workers']} workers"
             + (f", {a['wall_time']:.1f} s" if "wall_time" in a else "")]
    if not a.get("monotone", 1):
        lines.append(f"NOT MONOTONE        {a['non_monotone']}")
    hot = ds.ignited.values == 1
    if hot.any():
        i = int(np.flatnonzero(hot)[np.argmin(ds.u_p.values[hot])])
        lines.append(f"lowest igniting run u_p = {float(ds.u_p[i]):.3f} m/s: t = {float(ds.ignition_time[i]) * 1e6:.2f} us, "
                     f"x0 = {float(ds.ignition_x0[i]) * 1e3:.3f} mm "
                     f"({float(ds.ignition_distance[i]) * 1e3:.3f} mm from the piston then), "
                     f"zone {ds.ignition_zone.values[i]}")
    return "\n".join(lines)
