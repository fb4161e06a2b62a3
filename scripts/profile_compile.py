#!/usr/bin/env python
"""Where Numba's compile time goes: runs a ``meso-ddt``
command in this process with Numba's compile and compiler-pass events
recorded, and prints per function (all its specializations) the exclusive
time (callees' compiles subtracted) in type inference, in lowering (which
holds LLVM's optimisation and machine-code generation of the function and
of every callee linked into it) and in other passes; the number of
specializations; and the time spent loading cached ones.

    NUMBA_CACHE_DIR=$(mktemp -d) python scripts/profile_compile.py threshold --lo 80 --hi 95
    python scripts/profile_compile.py --top 40 run runs/hmx_piston_85p6.toml -o /tmp/x.nc -q
"""
import sys
import time
from collections import defaultdict

from numba.core import event


class Rec(event.Listener):
    """Nested compile and pass events -> exclusive times."""

    def __init__(self):
        self.stack = []
        self.sigs = defaultdict(set)                  # function -> signatures compiled
        self.t = defaultdict(lambda: defaultdict(float))  # function -> pass kind -> s
        self.passes = defaultdict(float)
        self.callers = defaultdict(set)               # function -> functions whose compile needed it

    def on_start(self, ev):
        d = ev.data or {}
        self.stack.append([time.perf_counter(), 0.0, d.get("qualname")])
        if ev.kind == "numba:compile":
            f = getattr(d.get("dispatcher"), "py_func", None)
            name = f"{f.__module__}.{f.__qualname__}" if f else str(d.get("dispatcher"))
            callers = [s[2] for s in self.stack if s[2]]
            self.callers[name].add(callers[-1] if callers else None)

    def on_end(self, ev):
        t0, child, _ = self.stack.pop()
        dt = time.perf_counter() - t0
        if self.stack:
            self.stack[-1][1] += dt
        d = ev.data or {}
        if ev.kind == "numba:compile":
            f = getattr(d.get("dispatcher"), "py_func", None)
            name = f"{f.__module__}.{f.__qualname__}" if f else str(d.get("dispatcher"))
            self.sigs[name].add(str(d.get("args")))
            self.t[name]["dispatch"] += dt - child
            return
        name = f"{d.get('module')}.{d.get('qualname')}"
        kind = d["name"].split(" [")[0]
        k = {"nopython_type_inference": "typing", "native_lowering": "lowering"}.get(kind, "other")
        self.t[name][k] += dt - child
        self.passes[kind] += dt - child


def main():
    argv = sys.argv[1:]
    top = 30
    if argv[:1] == ["--top"]:
        top = int(argv[1])
        argv = argv[2:]
    t_imp = time.perf_counter()
    from meso_ddt import cli
    t_imp = time.perf_counter() - t_imp
    rec = Rec()
    t_load = defaultdict(float)
    n_load = defaultdict(int)
    from numba.core import dispatcher as nd
    orig_compile = nd.Dispatcher.compile

    def compile_(self, sig):                    # time of cache loads
        t0 = time.perf_counter()
        h0 = sum(self._cache_hits.values())
        out = orig_compile(self, sig)
        if sum(self._cache_hits.values()) > h0:
            key = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
            t_load[key] += time.perf_counter() - t0
            n_load[key] += 1
        return out
    nd.Dispatcher.compile = compile_
    llvm = event.TimingListener()
    t0 = time.perf_counter()
    c0 = time.process_time()
    with event.install_listener("numba:compile", rec), event.install_listener("numba:run_pass", rec), \
            event.install_listener("numba:llvm_lock", llvm):
        rc = cli.main(argv)
    total = time.perf_counter() - t0
    cpu = time.process_time() - c0
    tot = {n: sum(v.values()) for n, v in rec.t.items()}
    print(f"\nimport meso_ddt.cli {t_imp:.2f} s; command {total:.2f} s wall, {cpu:.2f} s cpu (rc {rc})")
    print(f"compiled: {sum(len(s) for s in rec.sigs.values())} specializations of {len(rec.sigs)} functions, "
          f"{sum(tot.values()):.2f} s; cache loads: {sum(n_load.values())} specializations, "
          f"{sum(t_load.values()):.2f} s")
    print(f"time holding the LLVM lock (optimisation, code generation): {llvm.duration if llvm.done else 0:.2f} s")
    print("compiler passes (exclusive s):")
    for k in sorted(rec.passes, key=rec.passes.get, reverse=True)[:6]:
        print(f"  {rec.passes[k]:8.3f}  {k}")
    mods = defaultdict(float)
    for n, v in tot.items():
        mods[n.split(".<locals>")[0].rsplit(".", 1)[0]] += v
    print("by module (s):")
    for k in sorted(mods, key=mods.get, reverse=True)[:12]:
        print(f"  {mods[k]:8.3f}  {k}")
    print(f"{'total':>8} {'typing':>7} {'lower':>7} {'other':>7} {'nsig':>4}  function")
    for n in sorted(tot, key=tot.get, reverse=True)[:top]:
        v = rec.t[n]
        print(f"{tot[n]:8.3f} {v['typing']:7.3f} {v['lowering']:7.3f} {v['other'] + v['dispatch']:7.3f} "
              f"{len(rec.sigs[n]):4d}  {n}")
    many = [(n, s) for n, s in rec.sigs.items() if len(s) > 1 and n.startswith("meso_ddt")]
    if many:
        print("\nmeso_ddt functions with several specializations:")
        for n, s in many:
            print(f"  {n}:")
            for x in sorted(s):
                print(f"      {x[:400]}")
    print("\ncalled from (compiles):")
    for n in sorted(tot, key=tot.get, reverse=True)[:top]:
        print(f"  {n}: {sorted(map(str, rec.callers[n]))}")
    if n_load:
        print("\ncache loads (s, count):")
        for k in sorted(t_load, key=t_load.get, reverse=True)[:top]:
            print(f"  {t_load[k]:7.3f} {n_load[k]:3d}  {k}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
