"""Benchmark: the transient reference run with 5 grain-size classes in
every cell against the monodisperse one (docs/size_classes.md).

Both run ``runs/hmx_piston_85p6.toml`` (``--set`` overrides the same for
both) to ``--t-end``; the classed run is a lognormal of median 25 um and
``--sigma`` in ln R by ``--classes`` Gauss-Hermite classes. The bulk is
shared, so the classed run should cost at most K times the monodisperse
sphere time: printed are both runs' wall and sphere-kernel times, the
ratio of the sphere times, and the ratio of the classed run's wall time
to (monodisperse bulk time + K x monodisperse sphere time). Both runs are
measured in this one process, after a short run of each that compiles or
loads the kernels.

    python scripts/bench_classes.py [--t-end 4e-6] [--classes 5] [--sigma 0.3]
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
    ap.add_argument("--set", action="append", default=[], help="SECTION.KEY=VALUE for both runs")
    a = ap.parse_args(argv)
    base = [f"run.t_end={a.t_end}", "spheres.stop=never", *a.set]
    classed = [f"params.R_sigma={a.sigma}", f"params.n_classes={a.classes}"]
    mono_cfg = load_config(REF, base)
    cls_cfg = load_config(REF, base + classed)
    for cfg in (load_config(REF, base + ["run.t_end=2e-7"]), load_config(REF, base + classed + ["run.t_end=2e-7"])):
        timed(cfg)                                  # compile (or load) the kernels
    w1, s1, _ = timed(mono_cfg)
    wk, sk, summ = timed(cls_cfg)
    K = a.classes
    print(f"monodisperse (R = 25 um):      wall {w1:8.2f} s, sphere kernel {s1:8.2f} s")
    print(f"{K} classes (sigma = {a.sigma:g}):     wall {wk:8.2f} s, sphere kernel {sk:8.2f} s")
    print(f"sphere time ratio {K} classes / monodisperse: {sk / s1:.2f} (at most {K})")
    print(f"wall ratio to (bulk + {K} x sphere) of the monodisperse run: {wk / ((w1 - s1) + K * s1):.2f}")


if __name__ == "__main__":
    main()
