#!/usr/bin/env python
"""Compare the speed of two checkouts of meso_ddt in one run (e.g. before
and after a change): the same workloads, each in a fresh process per tree
(compile and cache loading excluded), the trees alternating, medians and
the ratio printed. The machine is noisy: only ratios from one run mean
anything.

    git worktree add /tmp/old <commit>
    python scripts/bench_compare.py /tmp/old . [--repeat 3] [--only steady,threshold,bulk,coupled]

Workloads (all through the public API, so any two versions compare):
``steady`` one inert steady solve (ms, best of 30), ``threshold`` one
steady threshold to 0.01 m/s (s), ``bulk`` the bulk reference run (spheres
off, front to 15 mm; s), ``coupled`` the reactive reference run with
spheres to a 15 mm front (``spheres.stop = "never"``; s).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

WORK = r'''
import json, sys, time, tomllib
which = sys.argv[1]
from meso_ddt.params import Params
def simulate(cfg):
    try:
        from meso_ddt.transient.tuberun import TubeRun
        run = TubeRun(cfg)
        t0 = time.perf_counter(); run.run(); return time.perf_counter() - t0
    except ImportError:
        from meso_ddt.transient.run import simulate as sim
        t0 = time.perf_counter(); sim(cfg, keep_frames=False); return time.perf_counter() - t0
def ref(spheres):
    with open("runs/hmx_piston_85p6.toml", "rb") as f:
        cfg = tomllib.load(f)
    if spheres:
        cfg["spheres"]["stop"] = "never"
    else:
        cfg["spheres"] = {"enabled": False}
    cfg["output"] = {"frame_every": 1.0, "profiles": False}
    return cfg
if which == "steady":
    from meso_ddt.steady import solve
    p = Params()
    solve(85.6, p, inert=True, record=False)
    best = 1e9
    for _ in range(30):
        t0 = time.perf_counter(); solve(85.6, p, inert=True, record=False)
        best = min(best, time.perf_counter() - t0)
    out = best * 1e3
elif which == "threshold":
    from meso_ddt.steady import threshold
    threshold(Params(), tol=5.0)
    t0 = time.perf_counter(); threshold(Params(), tol=0.01); out = time.perf_counter() - t0
elif which in ("bulk", "coupled"):
    cfg = ref(which == "coupled")
    small = json.loads(json.dumps(cfg)); small["grid"]["length"] = 2e-3
    small["run"]["t_end"] = 2e-6; small["run"].pop("front_fraction", None)
    simulate(small)                     # compile / load the kernels
    out = simulate(cfg)
print(json.dumps(out))
'''
UNITS = {"steady": "ms", "threshold": "s", "bulk": "s", "coupled": "s"}


def one(tree, which):
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree))
    r = subprocess.run([sys.executable, "-c", WORK, which], cwd=os.path.abspath(tree), env=env,
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{tree} {which} failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", default="steady,threshold,bulk,coupled")
    a = ap.parse_args()
    print(f"{'workload':<10} {'old':>10} {'new':>10}  new/old   ({a.repeat} alternating runs, medians; "
          f"{os.cpu_count()} cores)")
    for which in a.only.split(","):
        res = {"old": [], "new": []}
        for _ in range(a.repeat):
            for key, tree in (("old", a.old), ("new", a.new)):
                res[key].append(one(tree, which))
        o, n = statistics.median(res["old"]), statistics.median(res["new"])
        print(f"{which:<10} {o:9.3f}{UNITS[which]:<2}{n:9.3f}{UNITS[which]:<2}  {n / o:6.3f}   "
              f"old {['%.3g' % x for x in res['old']]} new {['%.3g' % x for x in res['new']]}", flush=True)


if __name__ == "__main__":
    main()
