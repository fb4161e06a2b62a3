#!/usr/bin/env python
"""Start-up study (docs/verification.md): how the piston drive overheats the
hot spots near the piston, and where ignition starts.

For each drive (impulsive; ramps of 2, 5, 10, 20 us; steady-history) it runs

* an inert tube at --up (default 85.6 m/s) and reports the peak centre
  T_hat by zone: the face layer (initially within x_face = 4 R of the
  piston), the start-up zone (x_face .. x_startup, default 4 mm, shown in
  1 mm bins) and the steady wave (beyond x_startup, where the front is
  still > 4 mm from the wall), with the steady solver's value;
* reactive runs at --probe (default: the steady threshold - 0.05 m/s):
  does the face, the start-up zone or the steady wave ignite below the
  steady threshold?
* with --thresholds, the tube's ignition thresholds by bisection: any cell
  (face ignition), beyond x_face (start-up zone), beyond x_startup
  (steady wave).

From the probe it picks the recommended default drive: the shortest ramp
(the least gentle one) whose start-up zone does not ignite below the
steady threshold. Results go to a table on stdout and a figure.

    python scripts/startup_study.py [--dx 2e-5] [--N 100] [--thresholds] [-o startup.png]
        [--clear-cache]
"""
import argparse
import json
import os
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dx", type=float, default=20e-6)
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--up", type=float, default=85.6)
    ap.add_argument("--probe", type=float, default=None)
    ap.add_argument("--length", type=float, default=10e-3)
    ap.add_argument("--front", type=float, default=0.6, help="stop when the front reaches this fraction")
    ap.add_argument("--ramps", default="0,2,5,10,20", help="t_ramp in us; 0 = impulsive")
    ap.add_argument("--x-startup", type=float, default=4e-3)
    ap.add_argument("--thresholds", action="store_true")
    ap.add_argument("--tol", type=float, default=0.05)
    ap.add_argument("-o", "--output", default="startup.png")
    ap.add_argument("--json", default=None)
    ap.add_argument("--clear-cache", action="store_true", help="compile afresh (MESO_DDT_NUMBA_CACHE=0)")
    a = ap.parse_args()
    if a.clear_cache:
        os.environ["MESO_DDT_NUMBA_CACHE"] = "0"
    from meso_ddt.output import result
    from meso_ddt.params import Params
    from meso_ddt.steady import solve, threshold as st_threshold
    from meso_ddt.transient import TubeRun
    from meso_ddt.transient.spheres import CELL_STATE, CELL_TPEAK, SPHERE_IGNITED
    from meso_ddt.transient.threshold import threshold

    def simulate(cfg):
        """(summary, run) of a run with no frames kept."""
        r = TubeRun(cfg, keep_frames=False)
        r.run()
        return r.summary, r

    P = Params(solid="murnaghan")
    x_face = 4 * P.R
    T_st = float(result(solve(a.up, params=P, inert=True, N=a.N), "T_hat_peak"))
    thr_st = st_threshold(P, N=a.N, tol=0.002, lo=60.0, hi=120.0).u_p_threshold
    probe = a.probe if a.probe is not None else round(thr_st - 0.05, 3)
    print(f"steady: peak centre T_hat {T_st:.2f} K at {a.up} m/s; threshold {thr_st:.3f} m/s (N = {a.N}); "
          f"probe speed {probe} m/s")
    drives = [("impulsive", None)] + [("ramp", float(r) * 1e-6) for r in a.ramps.split(",") if float(r) > 0] \
        + [("steady-history", None)]
    bins = [(0, x_face)] + [(max(x_face, i * 1e-3), (i + 1) * 1e-3) for i in range(int(round(a.x_startup / 1e-3)))]
    rows = []

    def base(drive, t_ramp):
        pi = {"drive": drive}
        if t_ramp:
            pi["t_ramp"] = t_ramp
        return {"piston": pi, "grid": {"length": a.length, "dx": a.dx}, "run": {"front_fraction": a.front},
                "spheres": {"N": a.N, "x_face": x_face, "x_startup": a.x_startup},
                "output": {"frame_every": 1.0, "profiles": False}}

    for drive, t_ramp in drives:
        label = drive if t_ramp is None else f"ramp {t_ramp * 1e6:g} us"
        t0 = time.perf_counter()
        cfg = base(drive, t_ramp)
        cfg["piston"]["u_p"] = a.up
        cfg["spheres"].update(inert=True, stop="never")
        s, b = simulate(cfg)
        x0 = (np.arange(b.bulk.n) + 0.5) * a.dx
        pk = b.spheres.cells[:, CELL_TPEAK]
        done = b.bulk.x < s["x_front"] - 1e-3
        row = {"drive": label, "bins": []}
        for lo, hi in bins:
            sel = (x0 > lo) & (x0 <= hi) & done
            row["bins"].append(float(pk[sel].max()) if sel.any() else float("nan"))
        sel = (x0 > a.x_startup) & done
        row["steady_wave"] = float(pk[sel].max()) if sel.any() else float("nan")
        # reactive probe below the steady threshold: which zones ignite?
        cfg = base(drive, t_ramp)
        cfg["piston"]["u_p"] = probe
        cfg["spheres"].update(stop="never")
        s, b = simulate(cfg)
        ig = b.spheres.cells[:, CELL_STATE] == SPHERE_IGNITED
        row["probe_face"] = bool(ig[x0 <= x_face].any())
        row["probe_startup"] = bool(ig[(x0 > x_face) & (x0 <= a.x_startup)].any())
        row["probe_steady"] = bool(ig[x0 > a.x_startup].any())
        row["first_zone"] = s["first_ignition_zone"]
        row["first_time"] = s["first_ignition_time"]
        if a.thresholds:
            for key, xm, lo, hi in (("thr_face", 0.0, 5.0, 90.0), ("thr_startup", x_face, 40.0, 90.0),
                                    ("thr_steady", a.x_startup, 60.0, 90.0)):
                bb = base(drive, t_ramp)
                try:
                    row[key] = threshold(bb, lo, hi, tol=a.tol, x_face=xm).u_p_threshold
                except Exception as e:  # noqa: BLE001 - report and go on
                    row[key] = float("nan")
                    print(f"  {label} {key}: {e}")
        row["wall"] = time.perf_counter() - t0
        rows.append(row)
        print(json.dumps(row))
    # table
    hdr = ["drive", "face"] + [f"{lo * 1e3:.1f}-{hi * 1e3:.0f} mm" for lo, hi in bins[1:]] + ["steady wave"]
    print("\npeak centre T_hat (K), inert, %g m/s (steady %.2f K):" % (a.up, T_st))
    print(" | ".join(f"{h:>14s}" for h in hdr))
    for r in rows:
        print(" | ".join([f"{r['drive']:>14s}"] + [f"{v:14.1f}" for v in r["bins"]] + [f"{r['steady_wave']:14.1f}"]))
    print(f"\nreactive at {probe} m/s (steady threshold {thr_st:.3f}): ignites in face / start-up zone / steady wave")
    for r in rows:
        print(f"{r['drive']:>16s}: {r['probe_face']!s:>5} / {r['probe_startup']!s:>5} / {r['probe_steady']!s:>5}"
              f"   first: {r['first_zone']} at {r['first_time'] * 1e6:.3f} us"
              + (f"   thresholds face {r['thr_face']:.2f}, start-up {r['thr_startup']:.2f}, "
                 f"steady wave {r['thr_steady']:.2f} m/s" if a.thresholds else ""))
    ramps = [(r, t) for r, (d, t) in zip(rows, drives) if d == "ramp"]
    ok = [t for r, t in ramps if not r["probe_startup"] and not r["probe_steady"]]
    rec = min(ok) if ok else None
    print("\nrecommended default drive: " + (f"ramp, t_ramp = {rec * 1e6:g} us" if rec else
                                            "none of the ramps keeps the start-up zone below the steady threshold"))
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"rows": rows, "T_steady": T_st, "threshold_steady": thr_st, "probe": probe,
                       "recommended_t_ramp": rec}, fh, indent=1)
    # figure
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2 if a.thresholds else 1, figsize=(10 if a.thresholds else 5.5, 4), squeeze=False)
    ax = ax[0]
    xs = np.arange(len(hdr) - 1)
    for r in rows:
        ax[0].plot(xs, r["bins"] + [r["steady_wave"]], "o-", label=r["drive"])
    ax[0].axhline(T_st, color="k", ls="--", lw=0.8, label="steady solver")
    ax[0].set_xticks(xs, hdr[1:], rotation=30, fontsize="small")
    ax[0].set_ylabel(r"peak centre $\hat T$ (K), inert")
    ax[0].set_yscale("log")
    ax[0].legend(fontsize="x-small")
    if a.thresholds:
        for key, lab in (("thr_face", "face"), ("thr_startup", "start-up zone"), ("thr_steady", "steady wave")):
            ax[1].plot(range(len(rows)), [r[key] for r in rows], "o-", label=lab)
        ax[1].axhline(thr_st, color="k", ls="--", lw=0.8, label="steady solver")
        ax[1].set_xticks(range(len(rows)), [r["drive"] for r in rows], rotation=30, fontsize="small")
        ax[1].set_ylabel("ignition threshold (m/s)")
        ax[1].legend(fontsize="x-small")
    fig.tight_layout()
    fig.savefig(a.output, dpi=130)
    print(f"written {a.output}")


if __name__ == "__main__":
    main()
