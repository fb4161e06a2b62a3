#!/usr/bin/env python
"""Benchmark of the bulk transient solver: cell-updates per second for
1,000-8,000 cells (reference physics: 85.6 m/s, 2 us ramp, dx = 10 um,
MUSCL-Hancock + SDIRK2 source step), showing cost linear in cells x steps.

    python scripts/bench_transient.py [--steps 3000] [--order 2] [--clear-cache]

Default: a 5 mm bed on 1,000-8,000 cells to t = 2 us (the elastic
precursor has then loaded the whole bed, so every cell is active; steps
grow with the cells): the cost per cell-update should stay flat, i.e. the
wall time is linear in cells x steps. ``--quiet-bed`` instead runs a fixed
number of steps with dx = 10 um, where cells still at rest ahead of the
wave are skipped by the source step.
"""
import argparse
import glob
import os
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=3000, help="steps (with --quiet-bed)")
    ap.add_argument("--quiet-bed", action="store_true")
    ap.add_argument("--t-end", type=float, default=2e-6)
    ap.add_argument("--order", type=int, default=2)
    ap.add_argument("--sizes", default="1000,2000,4000,8000")
    ap.add_argument("--clear-cache", action="store_true",
                    help="delete Numba's cache of meso_ddt.transient first (it does not see edits of imported modules)")
    a = ap.parse_args()
    if a.clear_cache:
        here = os.path.join(os.path.dirname(__file__), "..", "meso_ddt", "transient", "__pycache__")
        for f in glob.glob(os.path.join(here, "*.nb[ic]")):
            os.remove(f)
    from meso_ddt.transient.config import config_from_dict
    from meso_ddt.transient.run import initial_bulk

    def bulk(n, compaction=True):
        length = n * 1e-5 if a.quiet_bed else 5e-3
        cfg = config_from_dict({"piston": {"u_p": 85.6, "drive": "ramp"},
                                "grid": {"length": length, "dx": length / n},
                                "run": {"order": a.order, "compaction": compaction}})
        return initial_bulk(cfg)

    b = bulk(100)
    t0 = time.perf_counter()
    b.advance(1.0, 10)
    print(f"compile/load: {time.perf_counter() - t0:.2f} s")
    print(f"{'cells':>6} {'steps':>6} {'wall s':>8} {'Mcell-upd/s':>12} {'ns/cell-upd':>12} {'hydro only Mcell/s':>19}")
    rows = []
    for n in [int(s) for s in a.sizes.split(",")]:
        b = bulk(n)
        t0 = time.perf_counter()
        t_stop, nmax = (1.0, a.steps) if a.quiet_bed else (a.t_end, 10 ** 9)
        b.advance(t_stop, nmax)
        w = time.perf_counter() - t0
        h = bulk(n, compaction=False)
        t1 = time.perf_counter()
        h.advance(t_stop, nmax)
        wh = time.perf_counter() - t1
        rows.append((n, w, n * b.steps))
        print(f"{n:6d} {b.steps:6d} {w:8.3f} {n * b.steps / w / 1e6:12.3f} {w / (n * b.steps) * 1e9:12.1f} "
              f"{n * h.steps / wh / 1e6:19.2f}")
    n, w, cs = np.array(rows).T
    slope = np.polyfit(np.log(cs), np.log(w), 1)[0]
    print(f"wall ~ (cells x steps)^{slope:.3f} (1 = linear)")


if __name__ == "__main__":
    main()
