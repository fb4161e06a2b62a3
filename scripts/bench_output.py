#!/usr/bin/env python
"""Benchmark of the transient output (docs/reliability.md, "What a crash loses"): what writing
the file costs the run. The reactive reference run
(runs/hmx_piston_85p6.toml with ``spheres.stop = "never"``, front to
15 mm), in one process, compile excluded, the cases alternating:

* ``default``: the default output (frames every 0.2 us, radial profiles
  every 1 us) to a file;
* ``light``: frames every 2 us, no profiles, to a file;
* ``no file``: the default frame cadence, no file (the frames are built
  and dropped): the same steps as ``default``, so ``default / no file``
  is the cost of the file alone;
* ``per frame``: the default output written as before the writer thread (every
  frame put and synced before the solver goes on: a flush after each
  write), for the old/new ratio.

    python scripts/bench_output.py [--repeat 2] [--only default,light,nofile,perframe]

Printed: each case's wall times (the run's own, ``summary["wall_time"]``,
which includes writing the frames still queued at the end; and end to
end, opening and closing the file included), steps, frames and file size,
then the ratios of the medians: ``default / light`` (target <= 1.15; it
also holds the steps that the frame cadence adds without dense output),
``default / no file`` and ``per frame / default``. The default file is
checked to be identical (xarray ``identical``, the creation time aside)
to the one written frame by frame. The machine is noisy and shared: only
ratios of one run mean anything.
"""
import argparse
import os
import statistics
import tempfile
import time

import _figcommon  # noqa: F401  (puts the repository on sys.path)

REF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "runs", "hmx_piston_85p6.toml")
BASE = ["spheres.stop=never"]
CASES = {"default": ([], True), "light": (["output.frame_every=2e-6", "output.profiles=false"], True),
         "nofile": ([], False), "perframe": ([], True)}


def per_frame_writer():
    """The writer as before the writer thread: each frame written and synced before
    write() returns (a block of one frame, flushed)."""
    from meso_ddt.transient.writer import FrameWriter

    class PerFrame(FrameWriter):
        def write(self, t, fields, scalars):
            super().write(t, fields, scalars)
            self.flush()
    return PerFrame


def run_case(name, out):
    from meso_ddt.transient import load_config, tuberun
    sets, to_file = CASES[name]
    cfg = load_config(REF, BASE + sets)
    orig = tuberun.FrameWriter
    if name == "perframe":
        tuberun.FrameWriter = per_frame_writer()
    try:
        t0 = time.perf_counter()
        r = tuberun.TubeRun(cfg, output=out if to_file else None, keep_frames=False)
        r.run()
        end_to_end = time.perf_counter() - t0
    finally:
        tuberun.FrameWriter = orig
    s = r.summary
    size = os.path.getsize(out) / 1e6 if to_file else 0.0
    return s["wall_time"], end_to_end, s["steps"], s["frames"], size


# what differs between two runs of the same config: the clock
VOLATILE = ("history", "wall_time", "cell_updates_per_s", "sphere_node_updates_per_s", "compile_time", "output")


def identical(a_path, b_path) -> bool:
    """Whether two files of the same run hold the same variables and
    attributes (xarray ``identical``), the clock's (:data:`VOLATILE`) aside."""
    import xarray as xr
    with xr.open_dataset(a_path) as a, xr.open_dataset(b_path) as b:
        a, b = (ds.drop_vars([v for v in VOLATILE if v in ds.variables]) for ds in (a, b))
        for ds in (a, b):
            ds.attrs = {k: v for k, v in ds.attrs.items() if k not in VOLATILE}
        return a.identical(b)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--only", default=",".join(CASES))
    a = ap.parse_args()
    names = [n for n in a.only.split(",") if n]
    import numba

    from meso_ddt.transient import load_config
    from meso_ddt.transient.tuberun import TubeRun
    tmp = tempfile.mkdtemp(prefix="bench_output")
    t0 = time.perf_counter()
    TubeRun(load_config(REF, BASE + ["grid.length=1e-3", "run.t_end=2e-7"]),
            output=os.path.join(tmp, "warm.nc"), keep_frames=False).run()
    print(f"compile/load: {time.perf_counter() - t0:.2f} s; threads {numba.get_num_threads()}; "
          f"CPUs {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}", flush=True)
    rows = {n: [] for n in names}
    for i in range(a.repeat):
        for n in names:
            out = os.path.join(tmp, f"{n}.nc")
            rows[n].append(run_case(n, out))
            w, e, steps, frames, size = rows[n][-1]
            print(f"{n:9s} #{i + 1}: wall {w:6.2f} s (end to end {e:6.2f} s), {steps} steps, {frames} frames, "
                  f"{size:5.1f} MB", flush=True)
    med = {n: statistics.median(r[0] for r in rows[n]) for n in names}
    print("medians of the run's own wall: " + ", ".join(f"{n} {med[n]:.2f} s" for n in names))
    for num, den, what in (("default", "light", "default / light (target <= 1.15)"),
                           ("default", "nofile", "default / no file (the file's own cost)"),
                           ("perframe", "default", "per frame / default (old / new)")):
        if num in med and den in med:
            spread = [r[0] for r in rows[num]] + [r[0] for r in rows[den]]
            print(f"{what}: {med[num] / med[den]:.2f} (walls {min(spread):.2f}-{max(spread):.2f} s)")
    if "default" in names and "perframe" in names:
        print("default file identical to the per-frame file:",
              identical(os.path.join(tmp, "default.nc"), os.path.join(tmp, "perframe.nc")))


if __name__ == "__main__":
    main()
