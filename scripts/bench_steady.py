#!/usr/bin/env python
"""Benchmark of the steady wave-frame solver.

Prints, from one run: the time of one inert steady solve by the Numba path
(kernel call and full ``solve()`` with the Dataset) and by the SciPy
method-of-lines path, after JIT warm-up, their ratio, and the time of one
``threshold()`` call (bisection to 0.01 m/s). Targets: Numba path >= 200x
the SciPy path; threshold <= 0.2 s on a 2-core machine.

    python scripts/bench_steady.py [--repeat 20]
"""
import argparse
import time

from meso_ddt.params import Params
from meso_ddt.steady import solve, threshold
from meso_ddt.steady.solver import SteadyOptions, run_path, setup


def best(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--up", type=float, default=85.6)
    a = ap.parse_args()
    p = Params()
    o = SteadyOptions()
    t0 = time.perf_counter()
    solve(a.up, inert=True)
    threshold(lo=80.0, hi=90.0)
    print(f"JIT warm-up / cache load       {time.perf_counter() - t0:8.3f} s")
    prob = setup(a.up, p, o.N, o.start_offset)
    t_kernel = best(lambda: run_path(prob, True, o, False), a.repeat)
    t_numba = best(lambda: solve(a.up, inert=True, record=False), a.repeat)
    t_numba_rec = best(lambda: solve(a.up, inert=True), a.repeat)
    t_scipy = best(lambda: solve(a.up, inert=True, method="scipy", record=False), max(2, a.repeat // 10))
    t_thr = best(lambda: threshold(), max(3, a.repeat // 4))
    r = threshold()
    print(f"inert solve, numba kernel      {t_kernel * 1e3:8.3f} ms")
    print(f"inert solve, numba solve()     {t_numba * 1e3:8.3f} ms  (record=False)")
    print(f"inert solve, numba + profiles  {t_numba_rec * 1e3:8.3f} ms  (record=True, Dataset)")
    print(f"inert solve, scipy MOL (BDF)   {t_scipy * 1e3:8.3f} ms")
    print(f"ratio scipy / numba kernel     {t_scipy / t_kernel:8.0f} x   (target >= 200)")
    print(f"ratio scipy / numba solve()    {t_scipy / t_numba:8.0f} x")
    print(f"threshold() to 0.01 m/s        {t_thr:8.3f} s   (target <= 0.2 s; {r.n_solves} solves, "
          f"u_p = {r.u_p_threshold:.3f} m/s)")


if __name__ == "__main__":
    main()
