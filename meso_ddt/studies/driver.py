"""The sweep run loop: submit the points not done, gather results as they
complete, write the file (atomically) when the first point finishes, then
at most every ``checkpoint_interval`` seconds, and when the run ends,
fails or is interrupted. A failed write is an
:class:`~meso_ddt.ioerrors.WriteFailure` saying how many points the file
on disk keeps; Ctrl-C an :class:`~meso_ddt.ioerrors.Interrupted` saying
how many are kept and how many are left (a rerun computes only those)."""
from __future__ import annotations

import itertools
import os
import uuid

import numpy as np
import xarray as xr

from .. import tomlio
from ..ioerrors import Interrupted
from ..output import check_writable, global_attrs
from ..progress import Progress
from ..spec import ParameterError
from .cluster import close_quietly, connect
from .config import load_config
from .store import (KIND, PeriodicWriter, empty_dataset, is_sweep_file, merge_old, open_sweeps, point_done,
                    result_vars, write_sweeps)
from .worker import compute, warm_worker


def _progress(done: int, failed: int, total: int) -> tuple:
    """(fraction, text) of the progress bar."""
    fail = f", {failed} failed" if failed else ""
    return (done / total if total else 1.0), f"{done}/{total} points{fail}"


def run_sweeps(config, output: str, scheduler: str | None = None, client=None,
               progress: bool = True, n_workers: int | None = None, on_result=None,
               security=None):
    """Run every sweep of ``config`` (a :class:`SweepConfig` or a path) and
    write ``output`` (netCDF4, one group per sweep); returns the results as
    an ``xarray.DataTree`` (root: global attributes and the run summary
    ``n_points``, ``n_done``, ``n_failed``, ``n_computed`` = points computed
    by this call; one child Dataset per sweep).

    The work runs on ``client`` if given, else on the dask scheduler at
    ``scheduler``, else on a LocalCluster of ``n_workers`` processes
    (default one per core) on 127.0.0.1. ``on_result(name, index, result)``
    is called on the client for every finished point."""
    cfg = load_config(config) if isinstance(config, (str, os.PathLike)) else config
    output = os.fspath(output)
    msg = check_writable(output)
    if msg:
        raise ParameterError([msg])
    sweeps, kept = {}, {}
    if os.path.exists(output):
        if not is_sweep_file(output):
            raise ParameterError([f"output = {output!r} exists and is not a meso_ddt sweep file: "
                                  f"remove it or choose another -o"])
        old = open_sweeps(output)
        kept = {k: v for k, v in old.items() if k != "/"}
    for spec in cfg.sweeps:
        ds = empty_dataset(spec, cfg.solver, cfg.base)
        if spec.name in kept:
            prev = kept.pop(spec.name)
            if tomlio.embedded(prev.attrs.get("settings", "")) != tomlio.embedded(ds.attrs["settings"]):
                raise ParameterError([
                    f"output = {output!r}: sweep {spec.name!r} there was computed with other "
                    f"settings (baseline, solver or parameters): remove the file or choose another -o"])
            merge_old(ds, prev, spec)
        sweeps[spec.name] = ds
    sweeps.update(kept)  # groups the config no longer names are kept as they are

    todo = [(spec, idx) for spec in cfg.sweeps
            for idx in itertools.product(*(range(n) for n in spec.shape))
            if not point_done(sweeps[spec.name], idx, cfg.retry_failed)]
    for spec, idx in todo:  # a retried failure starts clean
        floats, strings = result_vars(sweeps[spec.name])
        for v in floats:
            sweeps[spec.name][v].values[idx] = np.nan
        for v in strings:
            sweeps[spec.name][v].values[idx] = ""
    toml_text = tomlio.dumps(cfg.resolved)
    n_total = sum(s.size for s in cfg.sweeps)
    state = {"computed": 0}

    def counts():
        done = failed = 0
        for spec in cfg.sweeps:
            ds = sweeps[spec.name]
            for idx in itertools.product(*(range(n) for n in spec.shape)):
                if point_done(ds, idx):
                    done += 1
                    failed += bool(str(ds["error"].values[idx]))
        return done, failed

    def root_attrs():
        done, failed = counts()
        a = global_attrs(cfg.title, toml_text)
        a.update(meso_ddt_kind=KIND, sweeps=" ".join(sweeps), n_points=n_total, n_done=done,
                 n_failed=failed, n_computed=state["computed"])
        return a

    def keep(fut) -> dict:
        """Store a finished point's result in its Dataset; returns it."""
        spec, idx = keys.pop(fut.key)
        res = fut.result()
        ds = sweeps[spec.name]
        floats, strings = result_vars(ds)
        for v in floats + strings:
            ds[v].values[idx] = res[v]
        state["computed"] += 1
        fut.release()
        return res

    keys = {}
    done0, failed0 = counts()
    saver = PeriodicWriter(output, lambda: write_sweeps(output, root_attrs(), sweeps), done0,
                           cfg.checkpoint_interval, "points")
    bar = Progress("sweep", progress)
    bar.update(*_progress(done0, failed0, n_total), force=True)
    own_client = own_cluster = None
    futures = []
    interrupted = None
    try:
        if todo:
            if client is None:
                own_client, own_cluster = connect(scheduler, n_workers, security)
                client = own_client
            client.run(warm_worker)
            token = uuid.uuid4().hex[:12]
            for spec, idx in todo:
                key = f"meso_ddt-point-{spec.name}-{'-'.join(map(str, idx))}-{token}"
                fut = client.submit(compute, cfg.kind, cfg.base, spec.point(idx), cfg.solver, key=key,
                                    pure=False)
                futures.append(fut)
                keys[fut.key] = (spec, idx)
            from dask.distributed import as_completed
            done, failed = done0, failed0
            for fut in as_completed(futures):
                spec, idx = keys[fut.key]
                res = keep(fut)
                done += 1
                failed += bool(res["error"])
                bar.update(*_progress(done, failed, n_total))
                if on_result is not None:
                    on_result(spec.name, idx, res)
                saver.maybe(done, first=state["computed"] == 1)
    except KeyboardInterrupt as e:
        interrupted = e
    finally:
        if futures and client is not None:
            try:
                client.cancel([f for f in futures if not f.done()])
            except Exception:  # noqa: BLE001
                pass
        d, f = counts()
        lost = saver.final(d)
        bar.update(*_progress(d, f, n_total), force=True)
        bar.close()
        close_quietly(own_client, own_cluster)
    if lost is not None:
        lost.kept = (f"{saver.on_disk} of {n_total} points are kept in {output}, "
                     f"{n_total - saver.on_disk} would be computed by a rerun")
        raise lost
    if interrupted is not None:
        raise Interrupted(f"{d} of {n_total} points kept in {output} ({state['computed']} computed now), "
                          f"{n_total - d} to compute") from None
    tree = xr.DataTree.from_dict({"/": xr.Dataset(attrs=root_attrs()),
                                  **{f"/{k}": v for k, v in sweeps.items()}})
    return tree
