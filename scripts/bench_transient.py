#!/usr/bin/env python
"""Benchmark of the bulk transient solver: cell-updates per second for
1,000-8,000 cells (reference physics: 85.6 m/s, 2 us ramp, dx = 10 um,
MUSCL-Hancock + SDIRK2 source step), showing cost linear in cells x steps.

    python scripts/bench_transient.py [--steps 3000] [--order 2] [--clear-cache]
    python scripts/bench_transient.py --coupled [--inert] [--substeps 20] [--no-skip] [--clear-cache]
    python scripts/bench_transient.py --reference [--repeat 3] [--clear-cache]
    python scripts/bench_transient.py --frames [--repeat 3]

``--coupled``: wall time of the reference run with every cell's
hot-spot sphere (runs/hmx_piston_85p6.toml: 20 mm, dx = 10 um, N = 100,
until the front reaches 15 mm; ignited spheres are frozen and the run goes
on), compile excluded, and sphere node-updates per second against a plain
C -O3 Thomas-algorithm loop of the same size (gcc via ctypes, compiled by
this script; skipped if gcc is missing). The kernel rate counts the time
inside ``sphere_chunk`` (Spheres.kernel_time), on all threads and, run
again, on one core like the C loop. Targets: reactive reference run
<= 20 s on 2 cores; kernel >= 50 % of the C loop.

``--schemes``: the reactive reference run (runs/hmx_piston_85p6.toml,
spheres on, ``spheres.stop = "never"``, until the front reaches 15 mm) with
the explicit and the implicit scheme in one process, compile excluded, and
the bulk alone (spheres off) with both; targets: implicit <= 1.5 s on 2
cores and >= 5x faster than explicit.

``--frames`` (dense output): the reactive reference run
(``spheres.stop = "never"``, implicit scheme) with the default frames
(every 0.2 us, profiles every 1 us, in memory: no file) and with one frame
at each end (``output.frame_every = 1``), in one process, compile
excluded: the bulk steps of both (target: the same, 547 on the
reference, not 635 as when frames clipped the steps) and their walls.

``--reference``: wall time of the bulk reference run alone
(runs/hmx_piston_85p6.toml with ``spheres.enabled=false``, compile
excluded; target <= 7 s on 2 cores), then, on its end state (every cell
active), ns per cell-update of the whole step and of the step with
compaction off (the hydro alone). Parallel kernels are sensitive to other
load on the cores (a descheduled thread stalls every fork-join): compare
runs made in the same process, or with NUMBA_NUM_THREADS=1.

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
    ap.add_argument("--coupled", action="store_true", help="benchmark the reference run with spheres")
    ap.add_argument("--reference", action="store_true", help="benchmark the bulk reference run (no spheres)")
    ap.add_argument("--schemes", action="store_true",
                    help="reactive reference run with the explicit and the implicit scheme")
    ap.add_argument("--repeat", type=int, default=3, help="runs (with --reference, --schemes, --frames)")
    ap.add_argument("--frames", action="store_true", help="steps of the reference run with and without frames")
    ap.add_argument("--inert", action="store_true")
    ap.add_argument("--substeps", type=int, default=None)
    ap.add_argument("--no-skip", action="store_true")
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--dx", type=float, default=None)
    a = ap.parse_args()
    if a.clear_cache:
        here = os.path.join(os.path.dirname(__file__), "..", "meso_ddt")
        for f in glob.glob(os.path.join(here, "**", "__pycache__", "*.nb[ic]"), recursive=True):
            os.remove(f)
    if a.schemes:
        return schemes(a)
    if a.coupled:
        return coupled(a)
    if a.reference:
        return reference(a)
    if a.frames:
        return frames(a)
    from meso_ddt.transient.config import config_from_dict
    from meso_ddt.transient.tuberun import initial_bulk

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


C_THOMAS = r"""
/* one TR-BDF2-like sweep per sphere: two tridiagonal (Thomas) solves of
   N unknowns for each of n spheres, the same work shape as the sphere
   kernel's inert step (each stage: residual + one Thomas solve) */
void spheres(int n, int N, int steps, const double *L, const double *U, double ch,
             double *T, double *cp, double *rhs)
{
    for (int s = 0; s < steps; ++s)
        for (int c = 0; c < n; ++c) {
            double *t = T + (long)c * N;
            for (int stage = 0; stage < 2; ++stage) {
                for (int i = 0; i < N; ++i) {
                    double acc = 0.0;
                    if (i > 0) acc += L[i] * (t[i - 1] - t[i]);
                    if (i < N - 1) acc += U[i] * (t[i + 1] - t[i]);
                    rhs[i] = t[i] + ch * acc + 1e-9;
                }
                double m = 1.0 + ch * (L[0] + U[0]);
                cp[0] = -ch * U[0] / m;
                rhs[0] /= m;
                for (int i = 1; i < N; ++i) {
                    m = 1.0 + ch * (L[i] + U[i]) + ch * L[i] * cp[i - 1];
                    cp[i] = -ch * U[i] / m;
                    rhs[i] = (rhs[i] + ch * L[i] * rhs[i - 1]) / m;
                }
                for (int i = N - 2; i >= 0; --i) rhs[i] -= cp[i] * rhs[i + 1];
                for (int i = 0; i < N; ++i) t[i] = rhs[i];
            }
        }
}
"""


def c_loop_rate(N, n_cells, steps, grid, ch):
    """Node-updates per second of the C loop on one core, or None without gcc."""
    import ctypes
    import shutil
    import subprocess
    import tempfile
    gcc = shutil.which("gcc") or shutil.which("cc")
    if gcc is None:
        return None
    d = tempfile.mkdtemp()
    src, lib = os.path.join(d, "t.c"), os.path.join(d, "t.so")
    with open(src, "w") as fh:
        fh.write(C_THOMAS)
    subprocess.run([gcc, "-O3", "-march=native", "-shared", "-fPIC", src, "-o", lib], check=True)
    so = ctypes.CDLL(lib)
    dp = ctypes.POINTER(ctypes.c_double)
    T = np.full((n_cells, N), 300.0)
    cp = np.zeros(N)
    rhs = np.zeros(N)
    args = [ctypes.c_int(n_cells), ctypes.c_int(N), ctypes.c_int(steps),
            grid.L.ctypes.data_as(dp), grid.U.ctypes.data_as(dp), ctypes.c_double(ch),
            T.ctypes.data_as(dp), cp.ctypes.data_as(dp), rhs.ctypes.data_as(dp)]
    t0 = time.perf_counter()
    so.spheres(*args)
    w = time.perf_counter() - t0
    return n_cells * N * steps / w


def _ref_path():
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    return os.path.join(here, "runs", "hmx_piston_85p6.toml")


def _run(cfg):
    """(TubeRun, wall s) of a run with no frames kept."""
    from meso_ddt.transient import TubeRun
    r = TubeRun(cfg, keep_frames=False)
    t0 = time.perf_counter()
    r.run()
    return r, time.perf_counter() - t0


def reference(a):
    """Bulk reference run (no spheres), compile excluded, and the per-cell
    cost of a step on its end state, with and without the source step."""
    import numba

    from meso_ddt.transient import load_config
    from meso_ddt.transient import state as st
    ref = _ref_path()
    sets = ["spheres.enabled=false", "output.profiles=false", "output.frame_every=1.0"]
    t0 = time.perf_counter()
    _run(load_config(ref, sets + ["grid.length=1e-3", "run.t_end=2e-7"]))
    print(f"compile/load: {time.perf_counter() - t0:.2f} s; threads {numba.get_num_threads()}")
    walls, r = [], None
    for _ in range(a.repeat):
        r, w = _run(load_config(ref, sets))
        walls.append(w)
    b, s = r.bulk, r.summary
    n = b.n
    print(f"bulk reference run: wall {' '.join(f'{w:.2f}' for w in walls)} s (best {min(walls):.2f}; "
          f"target <= 7 s on 2 cores); {b.steps} steps x {n} cells = "
          f"{n * b.steps / min(walls) / 1e6:.2f} M cell-updates/s; Newton max {s['newton_max_iterations']}")

    def per_cell(compaction, steps=200):
        best = np.inf
        for _ in range(5):
            c = type(b)(b.q[:, : b.n].copy(), b.x_f.copy(), b.s.copy(), b.model, b.piston_table.copy())
            c.t, c.acc[:] = b.t, b.acc
            c.s[st.S_COMPACTION] = 1.0 if compaction else 0.0
            t1 = time.perf_counter()
            k = c.advance(np.inf, steps)
            best = min(best, (time.perf_counter() - t1) / (k * n) * 1e9)
        return best

    full, hydro = per_cell(True), per_cell(False)
    print(f"end state: step {full:.1f} ns/cell-update, hydro alone (compaction off) {hydro:.1f} "
          f"ns/cell-update, source steps {full - hydro:.1f} ns/cell-update")


def schemes(a):
    """The reactive reference run (front to 15 mm) with both schemes, and
    the bulk alone with both, compile excluded; best of ``--repeat``."""
    import numba

    from meso_ddt.transient import load_config
    ref = _ref_path()
    sets = ["spheres.stop=never", "output.profiles=false", "output.frame_every=1.0"]
    t0 = time.perf_counter()
    for sc in ("explicit", "implicit"):
        _run(load_config(ref, sets + [f"run.scheme={sc}", "grid.length=1e-3", "run.t_end=2e-7"]))
    print(f"compile/load: {time.perf_counter() - t0:.2f} s; threads {numba.get_num_threads()}")
    rows = {}
    for what, extra in (("reactive", []), ("bulk alone", ["spheres.enabled=false"])):
        for sc in ("explicit", "implicit"):
            walls = []
            for _ in range(max(1, a.repeat if sc == "implicit" else min(a.repeat, 1))):
                r, w = _run(load_config(ref, sets + extra + [f"run.scheme={sc}"]))
                walls.append(w)
            s = r.summary
            rows[(what, sc)] = min(walls)
            info = (f", {s['newton_per_stage']:.2f} Newton/stage, rejections {s['reject_error']} error "
                    f"{s['reject_energy']} energy {s['reject_newton']} Newton, energy residual "
                    f"{s['energy_residual']:+.1e}" if sc == "implicit" else "")
            ign = (f"; first ignition cell {s['first_ignition_cell']} at {s['first_ignition_time'] * 1e6:.3f} us "
                   f"({s['first_ignition_zone']}), {s['ignited']} ignited" if "ignited" in s else "")
            print(f"{what:10s} {sc:8s}: wall {' '.join(f'{w:.2f}' for w in walls)} s; front {s['x_front'] * 1e3:.2f} mm "
                  f"at {s['t_end'] * 1e6:.2f} us; {s['steps']} bulk steps{info}; D/D_s - 1 = "
                  f"{s['D_rel_error']:+.2e}{ign}")
        e, i = rows[(what, "explicit")], rows[(what, "implicit")]
        print(f"{what:10s}: implicit {i:.2f} s, explicit {e:.2f} s: {e / i:.1f}x"
              + ("  (targets: implicit <= 1.5 s on 2 cores, >= 5x)" if what == "reactive" else ""))


def frames(a):
    """The reactive reference run (spheres.stop = never) with the default
    frames and with none between its ends: bulk steps and walls, compile
    excluded, runs interleaved, best of ``--repeat``."""
    from meso_ddt.transient import TubeRun, load_config
    ref = _ref_path()
    sets = ["spheres.stop=never", "run.scheme=implicit"]
    _run(load_config(ref, sets + ["grid.length=1e-3", "run.t_end=2e-7"]))
    cases = {"default frames (0.2 us, profiles 1 us)": [], "no frames (frame_every = 1 s)": ["output.frame_every=1.0"]}
    walls = {k: [] for k in cases}
    out = {}
    for _ in range(max(1, a.repeat)):
        for k, extra in cases.items():
            r = TubeRun(load_config(ref, sets + extra), keep_frames=True)
            t0 = time.perf_counter()
            ds = r.run()
            walls[k].append(time.perf_counter() - t0)
            out[k] = (r.summary["steps"], ds.sizes["t_frame"])
    for k in cases:
        steps, nf = out[k]
        print(f"{k:40s}: {steps} bulk steps, {nf} frames; wall {' '.join(f'{w:.2f}' for w in walls[k])} s "
              f"(best {min(walls[k]):.2f})")
    (s1, _), (s0, _) = out.values()
    print(f"steps with frames / without: {s1} / {s0} = {s1 / s0:.3f} (target 1: frames do not clip the steps)")


def coupled(a):
    """Reference run with spheres (compile excluded) and the C comparison."""
    import numba

    from meso_ddt.cli import transient_summary
    from meso_ddt.transient import load_config
    ref = _ref_path()
    sets = ["spheres.stop=never", f"spheres.N={a.N}", "output.profiles=false", "output.frame_every=1.0"]
    if a.inert:
        sets.append("spheres.inert=true")
    if a.substeps:
        sets.append(f"spheres.substeps={a.substeps}")
    if a.no_skip:
        sets.append("spheres.skip=false")
    if a.dx:
        sets.append(f"grid.dx={a.dx}")
    # compile/load on a tiny bed first
    t0 = time.perf_counter()
    _run(load_config(ref, sets + ["grid.length=1e-3", "run.t_end=2e-7"]))
    print(f"compile/load: {time.perf_counter() - t0:.2f} s; threads {numba.get_num_threads()}")
    cfg = load_config(ref, sets)
    r, wall = _run(cfg)
    s = dict(r.summary, output=None)
    print(transient_summary(s))
    # the hydro alone, same run
    _, w0 = _run(load_config(ref, sets + ["spheres.enabled=false"]))
    kind = "inert" if a.inert else "reactive"
    rate = s["sphere_node_updates"] / max(wall - w0, 1e-9)
    print(f"\n{kind} reference run: wall {wall:.2f} s (target <= 20 s on 2 cores), bulk alone {w0:.2f} s")
    print(f"sphere node-updates: {s['sphere_node_updates']:.3e}, {rate / 1e6:.1f} M/s on "
          f"{numba.get_num_threads()} threads (sphere time = wall - bulk alone)")
    g = r.spheres.grid
    ch = 0.29 * 20 * 3e-9
    c = c_loop_rate(g.N, 2000, 20, g, ch)
    if c is None:
        print("gcc not found: no C comparison")
        return
    nt = numba.get_num_threads()
    per_core = rate / nt
    k_core = s["sphere_node_updates"] / r.spheres.kernel_time / nt
    print(f"C -O3 Thomas loop (one core, two stage solves per step): {c / 1e6:.1f} M node-updates/s")
    print(f"sphere kernel on {nt} threads (time inside sphere_chunk, {r.spheres.kernel_time:.2f} s): "
          f"{k_core / 1e6:.1f} M/s per core = {100 * k_core / c:.0f} % of C")
    print(f"all sphere costs (wall - bulk alone): {per_core / 1e6:.1f} M/s per core = {100 * per_core / c:.0f} % of C")
    if nt > 1:
        # the same run with the kernel on one core, as the C loop
        numba.set_num_threads(1)
        r1, _ = _run(cfg)
        numba.set_num_threads(nt)
        k1 = r1.summary["sphere_node_updates"] / r1.spheres.kernel_time
        c1 = c_loop_rate(g.N, 2000, 20, g, ch)
        print(f"sphere kernel on 1 thread ({r1.spheres.kernel_time:.2f} s): {k1 / 1e6:.1f} M/s = "
              f"{100 * k1 / c1:.0f} % of the C loop measured next to it ({c1 / 1e6:.1f} M/s; target >= 50 %); "
              f"{nt}-thread speed-up {r1.spheres.kernel_time / r.spheres.kernel_time:.2f}")


if __name__ == "__main__":
    main()
