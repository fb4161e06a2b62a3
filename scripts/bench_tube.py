#!/usr/bin/env python
"""Benchmark of the transient studies: the tube threshold of
runs/tube_threshold.toml to 0.05 m/s from the bracket [80, 95] m/s
(target <= 60 s end to end with 2 workers) and the run-to-ignition sweep
runs/pop_plot.toml (target <= 90 s), each with 1 and 2 workers of a
LocalCluster (one single-threaded run per worker), in one process so that
the speed-ups are measured on the same machine state.

    python scripts/bench_tube.py [--only threshold,pop] [--workers 1,2] [--schemes explicit,implicit]

``--schemes``: the bulk scheme(s) of the runs (``run.scheme``);
each study is timed with each.

Wall times are end to end (cluster start, Numba cache loading on the
workers, every run, the file); the machine is noisy, so compare the
ratios printed by one run.
"""
import argparse
import os
import tempfile
import time

import _figcommon  # noqa: F401  (puts the repository on sys.path)

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs")


def threshold(workers, out, scheme):
    from meso_ddt.studies.tube import tube_threshold
    t0 = time.perf_counter()
    ds = tube_threshold(os.path.join(HERE, "tube_threshold.toml"), [f"run.scheme={scheme}"], lo=80.0, hi=95.0,
                        tol=0.05, workers=workers, output=out, progress=False)
    return time.perf_counter() - t0, f"threshold {float(ds.u_p_threshold):.3f} m/s, {ds.sizes['run']} runs " \
                                     f"in {ds.attrs['rounds']} rounds"


def pop(workers, out, scheme):
    from meso_ddt.studies import run_sweeps
    with open(os.path.join(HERE, "pop_plot.toml")) as f:
        text = f.read().replace("[base.run]\n", f'[base.run]\nscheme = "{scheme}"\n')
    sweep = out + ".toml"
    with open(sweep, "w") as f:
        f.write(text)
    t0 = time.perf_counter()
    tree = run_sweeps(sweep, out, n_workers=workers, progress=False)
    return time.perf_counter() - t0, f"{tree.attrs['n_done']} points, {tree.attrs['n_failed']} failed"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", default="threshold,pop")
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--schemes", default="explicit,implicit")
    a = ap.parse_args()
    ws = [int(w) for w in a.workers.split(",")]
    work = {"threshold": (threshold, 60.0), "pop": (pop, 90.0)}
    with tempfile.TemporaryDirectory() as d:
        for name in a.only.split(","):
            fn, target = work[name]
            for sc in a.schemes.split(","):
                walls = {}
                for w in ws:
                    wall, what = fn(w, os.path.join(d, f"{name}_{sc}_{w}.nc"), sc)
                    walls[w] = wall
                    print(f"{name:9s} {sc:8s} {w} worker{'s' if w > 1 else ' '}: {wall:7.1f} s  ({what})",
                          flush=True)
                if 1 in walls and len(walls) > 1:
                    w = max(walls)
                    print(f"{name:9s} {sc:8s} speed-up {w} workers / 1: {walls[1] / walls[w]:.2f}; target <= "
                          f"{target:g} s with 2 workers: {'met' if walls.get(2, 1e9) <= target else 'NOT met'}")


if __name__ == "__main__":
    main()
