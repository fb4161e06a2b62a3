#!/usr/bin/env python
"""Benchmark of the full Fig. 7 sweep (runs/fig7.toml) on dask.distributed.

For 1 and 2 worker processes it reports
  * end-to-end wall time of ``run_sweeps`` with its own LocalCluster
    (cluster start, Numba cache load in each worker, all points, file writes:
    what ``meso-ddt sweep runs/fig7.toml -o fig7.nc`` costs), and
  * the breakdown on a cluster started here: cluster start, worker warm-up,
    and the sweep itself on warm workers,
then the speed-up of 2 workers over 1 and a table of the thresholds.
Target: the full sweep <= 10 s end to end on a 2-core machine.

    python scripts/bench_sweep.py [--config runs/fig7.toml] [--workers 1 2]
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=os.path.join(HERE, "..", "runs", "fig7.toml"))
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--table", action="store_true", help="print every point's results")
    a = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    from meso_ddt.studies import warm_worker, load_config, run_sweeps, summary_table

    cfg = load_config(a.config)
    print(f"config {os.path.relpath(a.config)}: {len(cfg.sweeps)} sweeps, {cfg.n_points} points, "
          f"N = {cfg.solver['N']}, tol = {cfg.solver['tol']} m/s; {os.cpu_count()} cores")
    rows = {}
    ref = None
    with tempfile.TemporaryDirectory() as tmp:
        for n in a.workers:
            out = os.path.join(tmp, f"e2e_{n}.nc")
            t0 = time.perf_counter()
            tree = run_sweeps(cfg, out, n_workers=n, progress=False)
            e2e = time.perf_counter() - t0

            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            client = Client(cluster)
            t_start = time.perf_counter() - t0
            t0 = time.perf_counter()
            client.run(warm_worker)
            t_warm = time.perf_counter() - t0
            t0 = time.perf_counter()
            warm_tree = run_sweeps(cfg, os.path.join(tmp, f"warm_{n}.nc"), client=client,
                                   progress=False)
            t_sweep = time.perf_counter() - t0
            client.close()
            cluster.close()
            # identical results whatever the number of workers
            for k in tree.children:
                a1 = tree[k].to_dataset()["u_p_threshold"].values
                a2 = warm_tree[k].to_dataset()["u_p_threshold"].values
                assert (a1 == a2).all(), k
                if ref is not None:
                    assert (ref[k].to_dataset()["u_p_threshold"].values == a1).all(), k
            ref = tree
            rows[n] = (e2e, t_start, t_warm, t_sweep)
            print(f"{n} worker(s): end to end {e2e:6.2f} s | cluster start {t_start:5.2f} s, "
                  f"warm-up {t_warm:5.2f} s, sweep on warm workers {t_sweep:6.2f} s "
                  f"({1e3 * t_sweep * n / cfg.n_points:.0f} ms per point per worker)",
                  flush=True)
    if 1 in rows and 2 in rows:
        print(f"speed-up 2 workers over 1: end to end {rows[1][0] / rows[2][0]:.2f}x, "
              f"sweep on warm workers {rows[1][3] / rows[2][3]:.2f}x")
    if 2 in rows:
        ok = rows[2][0] <= 10.0
        print(f"target <= 10 s end to end with 2 workers: {'met' if ok else 'NOT met'} "
              f"({rows[2][0]:.2f} s)")
    failed = int(ref.attrs["n_failed"])
    print(f"results identical across runs; {failed} failed point(s)")
    if a.table:
        print(summary_table(ref))
    return 0


if __name__ == "__main__":
    sys.exit(main())
