#!/usr/bin/env python
"""Benchmark and verification of the multirate spheres (docs/numerics.md, "Multirate spheres";
``[spheres] rate = "multi"``, meso_ddt.transient.multirate), single vs
multi in one process:

    python scripts/bench_multirate.py [--repeat 1] [--set spheres.rate_dT=1 ...]
    python scripts/bench_multirate.py --threshold [--lo 85.0 --hi 86.0 --tol 0.005] [--rates single,multi]

Default: the reference run (runs/hmx_piston_85p6.toml, ``spheres.stop =
"never"``, front to 15 mm, no file written), compile excluded (a short
warm-up run of each first), printing per rate the spheres' node-updates,
the sphere kernel's and the run's wall, the first ignition (cell, time,
x0) and the inert-peak T_hat per zone, then the ratios and differences
multi vs single (targets: node-updates >= 3x fewer; first ignition the
same cell, time within 0.1 %, x0 within one cell; peak T_hat per zone
within 0.1 %).

``--threshold``: the tube threshold of runs/tube_threshold.toml by
bisection to ``--tol`` in [lo, hi] with each rate, serial in this process
(target: multi within 0.02 m/s of single).

The machine is shared and noisy: compare the ratios printed by one run.
"""
import argparse
import os
import time

import _figcommon  # noqa: F401  (puts the repository on sys.path)

RUNS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs")
ZONES = ("face", "startup", "steady")


def reference(rate, sets, t_end=None):
    from meso_ddt.transient import TubeRun
    from meso_ddt.transient.config import load_config
    over = ["spheres.stop=never", f"spheres.rate={rate}", *sets]
    if t_end is not None:
        over.append(f"run.t_end={t_end}")
    cfg = load_config(os.path.join(RUNS, "hmx_piston_85p6.toml"), overrides=over)
    r = TubeRun(cfg, output=None, keep_frames=False)
    t0 = time.perf_counter()
    r.run()
    wall = time.perf_counter() - t0
    s = r.summary
    return {"nodes": s["sphere_node_updates"], "wall": wall, "kernel": r.spheres.kernel_time,
            "cell": s["first_ignition_cell"], "time": s["first_ignition_time"], "x0": s["first_ignition_x0"],
            **{z: s[f"T_hat_peak_{z}"] for z in ZONES}, "steps": s["steps"]}


def tube_threshold(rate, lo, hi, tol):
    from meso_ddt import tomlio
    from meso_ddt.transient.config import config_from_dict
    from meso_ddt.transient.threshold import threshold
    with open(os.path.join(RUNS, "tube_threshold.toml"), "rb") as f:
        base = tomlio.loads(f.read().decode())
    base.setdefault("spheres", {})["rate"] = rate
    x_face = config_from_dict(base).x_face          # the face layer as meso-ddt tube-threshold takes it
    t0 = time.perf_counter()
    res = threshold(base, lo, hi, tol, x_face=x_face)
    return res, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], help="extra overrides SECTION.KEY=VALUE (both rates)")
    ap.add_argument("--threshold", action="store_true")
    ap.add_argument("--lo", type=float, default=85.0)
    ap.add_argument("--hi", type=float, default=86.0)
    ap.add_argument("--tol", type=float, default=0.005)
    ap.add_argument("--rates", default="single,multi", help="with --threshold: the rates to run")
    a = ap.parse_args()
    if a.threshold:
        out = {}
        for rate in a.rates.split(","):
            res, wall = tube_threshold(rate, a.lo, a.hi, a.tol)
            out[rate] = res.u_p_threshold
            print(f"{rate:6s}: tube threshold {res.u_p_threshold:.4f} m/s (in [{res.u_p_lo:.4f}, "
                  f"{res.u_p_hi:.4f}], {res.n_runs} runs, {wall:.1f} s)", flush=True)
        if len(out) == 2:
            print(f"multi - single: {out['multi'] - out['single']:+.4f} m/s (target |.| <= 0.02; each to "
                  f"+-{a.tol / 2:g})")
        return
    for rate in ("single", "multi"):
        reference(rate, a.set, t_end=2e-6)                     # compile / load the kernels
    rows = {"single": [], "multi": []}
    for _ in range(a.repeat):
        for rate in ("single", "multi"):
            r = reference(rate, a.set)
            rows[rate].append(r)
            print(f"{rate:6s}: {r['nodes']:.3e} node-updates, sphere kernel {r['kernel']:.2f} s, run {r['wall']:.2f} s, "
                  f"{r['steps']} bulk steps; first ignition cell {r['cell']} at {r['time'] * 1e6:.4f} us, "
                  f"x0 {r['x0'] * 1e3:.4f} mm; peak T_hat face/start-up/steady "
                  + "/".join(f"{r[z]:.2f}" for z in ZONES) + " K", flush=True)
    s, m = rows["single"][-1], rows["multi"][-1]
    walls = {k: [r["wall"] for r in v] for k, v in rows.items()}
    print(f"node-updates single/multi: {s['nodes'] / m['nodes']:.2f}x (target >= 3)")
    print(f"run wall single/multi: {min(walls['single']) / min(walls['multi']):.2f}x "
          f"(best of {a.repeat}; spread single {min(walls['single']):.2f}-{max(walls['single']):.2f} s, "
          f"multi {min(walls['multi']):.2f}-{max(walls['multi']):.2f} s); sphere kernel "
          f"{s['kernel'] / m['kernel']:.2f}x")
    print(f"first ignition: cell {s['cell']} vs {m['cell']}, time {m['time'] / s['time'] - 1:+.2e} (target 1e-3), "
          f"x0 {(m['x0'] - s['x0']) * 1e6:+.1f} um (one cell: 10 um)")
    print("peak T_hat per zone, multi/single - 1: "
          + ", ".join(f"{z} {m[z] / s[z] - 1:+.2e}" for z in ZONES) + " (target 1e-3)")


if __name__ == "__main__":
    main()
