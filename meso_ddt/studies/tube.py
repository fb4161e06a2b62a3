"""The tube's ignition threshold on Dask (DESIGN 8, issue 10 §2):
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
TOML. It is rewritten after every round, so an interrupted search keeps
its runs.
"""
from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

from .. import tomlio
from ..bisection import rounds_needed
from ..output import check_writable, global_attrs, var_attrs, write_netcdf
from ..progress import Progress
from ..spec import ParameterError
from ..transient.threshold import IGNITION_KEYS, run_record, threshold
from .cluster import connect, single_thread

KIND = "tube_threshold"
RUN_VARS = ("u_p", "ignited") + IGNITION_KEYS + ("wall_time", "compile_time", "round")


def tube_point(base: dict, u_p: float, x_min: float) -> dict:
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
    cols = {k: [r.get(k, nan) for r in runs] for k in RUN_VARS}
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
    Dask client: the speeds of a round at once."""

    def __init__(self, client, base, x_min, rounds):
        self.client, self.base, self.x_min, self.rounds = client, base, x_min, rounds

    def __call__(self, speeds):
        futs = [self.client.submit(tube_point, self.base, float(u), self.x_min, pure=False) for u in speeds]
        recs = self.client.gather(futs)
        for r in recs:
            r["round"] = self.rounds[0]
        self.rounds[0] += 1
        return recs


def tube_threshold(config, overrides=(), lo=None, hi=None, tol=0.05, x_min=None, workers=None,
                   scheduler=None, client=None, output=None, progress=True, security=None):
    """The tube threshold of ``config`` (a TOML path or a RunConfig) with
    ``--set`` ``overrides``; ``x_min`` (m) defaults to the config's
    ``spheres.x_face`` (4 R if unset); ``lo``/``hi`` (m/s) to 0.8x/1.2x
    the steady threshold. Runs on ``client``, the ``scheduler`` address,
    or a LocalCluster of ``workers`` processes (default one per core) on
    127.0.0.1. Writes ``output`` (after every round) and returns the
    Dataset."""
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
    own_client = own_cluster = None
    bar = Progress("tube threshold", progress)
    rounds = [0]
    runs = []
    result = None
    message = "interrupted"
    k = 1
    t0 = time.perf_counter()
    try:
        if client is None:
            own_client, own_cluster = connect(scheduler, workers, security)
            client = own_client
        k = int(workers) if workers else max(1, len(client.scheduler_info()["workers"]))
        n_rounds = 1 + rounds_needed(lo, hi, tol, k)
        dmap = _DaskMap(client, base, float(x_min), rounds)

        def record(recs):
            runs.extend(recs)
            return recs

        def on_round(r):
            bar.update(rounds[0] / n_rounds, f"[{r.lo:.3f}, {r.hi:.3f}] m/s, {len(runs)} runs, "
                                              f"{time.perf_counter() - t0:.0f} s")
            if output is not None:
                write_netcdf(to_dataset(cfg, x_min, tol, runs, None, "running", k), output)

        bar.update(0.0, f"[{lo:g}, {hi:g}] m/s, {k} workers", force=True)
        try:
            result = threshold(base, lo, hi, tol=tol, x_min=float(x_min), k=k,
                               map_runs=lambda us: record(dmap(us)), on_round=on_round)
            message = "converged"
        except ParameterError as e:
            if getattr(e, "runs", None) is not None:
                message = "not bracketed: " + "; ".join(e.errors)
            raise
    finally:
        bar.close()
        ds = to_dataset(cfg, x_min, tol, runs, result, message, k)
        ds.attrs["wall_time"] = time.perf_counter() - t0
        if output is not None and runs:
            write_netcdf(ds, output)
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
    return ds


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
                     f"x0 = {float(ds.ignition_x0[i]) * 1e3:.3f} mm, zone {ds.ignition_zone.values[i]}")
    return "\n".join(lines)
