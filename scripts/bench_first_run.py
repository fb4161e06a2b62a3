#!/usr/bin/env python
"""Benchmark of the first run on a fresh install (docs/numerics.md,
"Compiling the kernels"): the wall time of ``meso-ddt threshold --lo 80
--hi 95`` and of the reference run ``meso-ddt run
runs/hmx_piston_85p6.toml``, each in a new process with a fresh, empty
Numba cache directory (cold), then again with that directory (warm: every
kernel loaded from the cache), in one run.

    python scripts/bench_first_run.py [--repeat 2] [--skip-run | --skip-threshold] [--compare] [--threads N]
    python scripts/bench_first_run.py --groups

Prints, per case, the end-to-end wall time and the CPU time of the
process and its children (user + sys; on a loaded machine the CPU time of
the compile is the steadier figure), and the compile time the command
reports itself (``compile`` in its summary: the run's own, after the
parallel warm-up of meso_ddt.warmup). ``--compare`` adds the cold commands
with the warm-up off (``MESO_DDT_WARMUP=0``: every group compiled in the run, one
after the other). ``--groups`` times instead each kernel group of the
warm-up alone, cold, in a process of its own (the run's bulk and spheres;
the steady chain, for scale): on a loaded machine their CPU times say what
the parallel compile gives on quiet cores (the larger group of the pair,
where the serial compile costs their sum). Targets on 2 cores: cold threshold <= 10 s, cold
reference run <= 20 s, warm reference run < 3 s, end to end.
"""
import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
THRESHOLD = ["threshold", "--lo", "80", "--hi", "95"]
TARGETS = {"threshold": 10.0, "threshold (no warm-up)": 10.0, "run": 20.0, "run (no warm-up)": 20.0}
WARM_TARGET = {"run": 3.0}


def _child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_cli(args, cache_dir, threads=None, warmup=True):
    """(wall s, cpu s, compile s reported or nan) of one ``meso-ddt`` command."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir, MESO_DDT_NUMBA_CACHE="1",
               MESO_DDT_WARMUP="1" if warmup else "0")
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    if threads:
        env["NUMBA_NUM_THREADS"] = str(threads)
    c0 = _child_cpu()
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "meso_ddt.cli", *args], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    cpu = _child_cpu() - c0
    if r.returncode != 0:
        raise SystemExit(f"meso-ddt {' '.join(args)} failed ({r.returncode}):\n{r.stderr}")
    m = re.search(r"compile(?: time)? ([0-9.]+) s", r.stdout)
    return wall, cpu, float(m.group(1)) if m else float("nan")


GROUP_CODE = {
    "run: bulk": "from meso_ddt import warmup; warmup.main(['bulk', {cfg!r}])",
    "run: spheres": "from meso_ddt import warmup; warmup.main(['spheres', {cfg!r}])",
    "steady chain": "from meso_ddt.params import DEFAULT; from meso_ddt.steady.solver import warm; "
                    "warm(DEFAULT)",
}


def bench_groups(out, threads=None):
    """Each group alone on a fresh cache: (name, wall s, cpu s)."""
    sys.path.insert(0, ROOT)
    from meso_ddt.transient.config import load_config
    cfg = os.path.join(out, "ref.toml")
    with open(cfg, "w") as f:
        f.write(load_config(os.path.join(ROOT, "runs", "hmx_piston_85p6.toml")).to_toml())
    print(f"{'group (alone, cold)':24s} {'wall s':>8s} {'cpu s':>8s}")
    for name, code in GROUP_CODE.items():
        env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="numba_cache_", dir=out),
                   MESO_DDT_NUMBA_CACHE="1", PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
        if threads:
            env["NUMBA_NUM_THREADS"] = str(threads)
        c0 = _child_cpu()
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", code.format(cfg=cfg)], cwd=ROOT, env=env, check=True)
        print(f"{name:24s} {time.perf_counter() - t0:8.2f} {_child_cpu() - c0:8.2f}", flush=True)


def bytecode_note() -> str:
    """Whether meso_ddt's modules start from bytecode: without .pyc files
    (PYTHONDONTWRITEBYTECODE set and none compiled) every process compiles
    them from source, part of every start."""
    import glob
    mods = glob.glob(os.path.join(ROOT, "meso_ddt", "**", "*.py"), recursive=True)
    tag = sys.implementation.cache_tag
    have = sum(os.path.exists(os.path.join(os.path.dirname(m), "__pycache__",
                                           f"{os.path.basename(m)[:-3]}.{tag}.pyc")) for m in mods)
    flag = "set" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "not set"
    return (f"bytecode: {have} of {len(mods)} meso_ddt modules have a .pyc; PYTHONDONTWRITEBYTECODE {flag}"
            + (" (each start compiles the rest from source; python -m compileall meso_ddt writes them)"
               if have < len(mods) and flag == "set" else ""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold/warm pairs per case")
    ap.add_argument("--skip-run", action="store_true", help="the threshold only")
    ap.add_argument("--skip-threshold", action="store_true", help="the reference run only")
    ap.add_argument("--groups", action="store_true", help="each warm-up group alone, cold")
    ap.add_argument("--compare", action="store_true", help="also the cold commands without the warm-up")
    ap.add_argument("--threads", type=int, default=None, help="NUMBA_NUM_THREADS for the commands")
    a = ap.parse_args()
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start", flush=True)
    print(bytecode_note(), flush=True)
    out = tempfile.mkdtemp(prefix="bench_first_run_")
    if a.groups:
        bench_groups(out, a.threads)
        print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end")
        return
    cases = []
    if not a.skip_threshold:
        cases.append(("threshold", THRESHOLD, True))
        if a.compare:
            cases.append(("threshold (no warm-up)", THRESHOLD, False))
    if not a.skip_run:
        ref = ["run", "runs/hmx_piston_85p6.toml", "-o", os.path.join(out, "ref.nc"), "-q"]
        cases.append(("run", ref, True))
        if a.compare:
            cases.append(("run (no warm-up)", ref, False))
    rows = []
    for name, args, warmup in cases:
        for k in range(a.repeat):
            cache = tempfile.mkdtemp(prefix="numba_cache_", dir=out)
            cold = run_cli(args, cache, a.threads, warmup)
            warm = run_cli(args, cache, a.threads, warmup)
            rows.append((name, k, cold, warm))
            print(f"{name:22s} #{k}: cold {cold[0]:7.2f} s wall {cold[1]:7.2f} s cpu (compile {cold[2]:6.2f} s); "
                  f"warm {warm[0]:6.2f} s wall {warm[1]:6.2f} s cpu (compile {warm[2]:5.2f} s)", flush=True)
    print(f"\n{'case':22s} {'cold wall s':>16s} {'cold cpu s':>16s} {'cold compile s':>16s} "
          f"{'warm wall s':>14s} {'warm cpu s':>14s} {'target':>8s}")
    for name, _, _ in cases:
        rs = [r for r in rows if r[0] == name]

        def rng(v):
            return f"{min(v):7.2f}-{max(v):<7.2f}" if len(v) > 1 else f"{v[0]:7.2f}        "
        cw = [r[2][0] for r in rs]
        ww = [r[3][0] for r in rs]
        warm_note = ""
        if name in WARM_TARGET:
            warm_note = (f"; warm < {WARM_TARGET[name]:g} s "
                         f"{'met' if min(ww) < WARM_TARGET[name] else 'not met'} (best warm wall)")
        print(f"{name:22s} {rng(cw):>16s} {rng([r[2][1] for r in rs]):>16s} {rng([r[2][2] for r in rs]):>16s} "
              f"{rng(ww):>14s} {rng([r[3][1] for r in rs]):>14s} {'<= %g s' % TARGETS[name]:>8s}  "
              f"{'met' if min(cw) <= TARGETS[name] else 'not met'} (best cold wall){warm_note}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end "
          f"(a loaded machine: compare the CPU times)")


if __name__ == "__main__":
    main()
