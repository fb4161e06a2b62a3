"""Benchmark: the transient reference run with 5 grain-size classes in
every cell against the monodisperse one (docs/size_classes.md).

Both run ``runs/hmx_piston_85p6.toml`` (``--set`` overrides the same for
both) to ``--t-end``; the classed run is a lognormal of median 25 um and
``--sigma`` in ln R by ``--classes`` Gauss-Hermite classes. The bulk is
shared, so the classed run should cost at most K times the monodisperse
sphere time: printed are both runs' wall and sphere-kernel times, the
ratio of the sphere times, and the ratio of the classed run's wall time
to (monodisperse bulk time + K x monodisperse sphere time). The classes
do different work (a small sphere conducts faster, a large one heats
more), so K copies of the 25 um class show the cost of the layering
itself (at most K), and the lognormal run is also compared with its K
classes each run alone (at most 1). Every run is measured in this one
process, interleaved, best of ``--repeat``, after a short run of each that
compiles or loads the kernels.

    python scripts/bench_classes.py [--t-end 4e-6] [--classes 5] [--sigma 0.3] [--repeat 2]
"""
from __future__ import annotations

import argparse
import os
import time

from meso_ddt.transient import TubeRun
from meso_ddt.transient.config import load_config

REF = os.path.join(os.path.dirname(__file__), "..", "runs", "hmx_piston_85p6.toml")


def timed(cfg):
    r = TubeRun(cfg, keep_frames=False)
    t = time.perf_counter()
    r.run()
    return time.perf_counter() - t, r.spheres.kernel_time, r.summary


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=4e-6)
    ap.add_argument("--classes", type=int, default=5)
    ap.add_argument("--sigma", type=float, default=0.3)
    ap.add_argument("--repeat", type=int, default=2, help="best of this many rounds, interleaved")
    ap.add_argument("--set", action="append", default=[], help="SECTION.KEY=VALUE for every run")
    a = ap.parse_args(argv)
    from meso_ddt import classes as cl
    from meso_ddt.params import Params
    K = a.classes
    base = [f"run.t_end={a.t_end}", "spheres.stop=never", *a.set]
    R, _ = cl.size_classes(Params(R_sigma=a.sigma, n_classes=K))
    copies = ",".join(f"25e-6:{1.0 / K!r}" for _ in range(K))
    runs = {"mono": [], "copies": [f"params.size_classes={copies}"],
            "lognormal": [f"params.R_sigma={a.sigma}", f"params.n_classes={K}"]}
    runs.update({f"R{k}": [f"params.R={float(R[k])!r}"] for k in range(K)})
    for extra in runs.values():                     # compile (or load) the kernels
        timed(load_config(REF, base + extra + ["run.t_end=2e-7"]))
    best = {name: (float("inf"), float("inf")) for name in runs}
    for _ in range(a.repeat):
        for name, extra in runs.items():
            w, s, _ = timed(load_config(REF, base + extra))
            best[name] = (min(best[name][0], w), min(best[name][1], s))
    w1, s1 = best["mono"]
    alone = sum(best[f"R{k}"][1] for k in range(K))
    print(f"the reference run to t = {a.t_end * 1e6:g} us, best of {a.repeat} (wall s, sphere kernel s):")
    print(f"  monodisperse, R = 25 um:             {w1:8.2f} {s1:8.2f}")
    print(f"  {K} copies of the 25 um class:        {best['copies'][0]:8.2f} {best['copies'][1]:8.2f}")
    print(f"  lognormal, sigma = {a.sigma:g}, {K} classes:  {best['lognormal'][0]:8.2f} {best['lognormal'][1]:8.2f}")
    for k in range(K):
        print(f"    class {k} alone, R = {R[k] * 1e6:7.3f} um:     {best[f'R{k}'][0]:8.2f} {best[f'R{k}'][1]:8.2f}")
    print(f"sphere time ratio, {K} copies / monodisperse: {best['copies'][1] / s1:.2f} (at most {K})")
    print(f"sphere time ratio, lognormal / monodisperse: {best['lognormal'][1] / s1:.2f}")
    print(f"sphere time ratio, lognormal / its {K} classes run alone: {best['lognormal'][1] / alone:.2f} (at most 1)")
    print(f"wall ratio, lognormal / (bulk + {K} x sphere of the monodisperse run): "
          f"{best['lognormal'][0] / ((w1 - s1) + K * s1):.2f}")


if __name__ == "__main__":
    main()
