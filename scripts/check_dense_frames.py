#!/usr/bin/env python
"""Accuracy of the implicit reference cases' frames (docs/numerics.md, "Frames inside steps",
dense output) against a run of the same case with much smaller steps.

    python scripts/check_dense_frames.py OLD_DIR [NEW_DIR]

``OLD_DIR`` holds the reference files ``ref_implicit_*.nc`` written before
the change (for example ``git show REV:tests/data/ref_implicit_bulk_ramp.nc
> old/ref_implicit_bulk_ramp.nc``), ``NEW_DIR`` (default ``tests/data``)
those after. Each case of ``tests/reference_cases.py`` whose name starts
with ``implicit_`` is run again with ``implicit.cfl_max = 1`` (steps of at
most one explicit CFL step, against the 20-100 of the case) and its frames
taken as exact. Per frame variable it prints the largest error of the old
and of the new frames against that run (the frames at t > 0 and before the
end), and the largest change new - old (absolute, and relative to the
variable's largest magnitude).
"""
from __future__ import annotations

import copy
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests"))

import reference_cases as rc  # noqa: E402

VARS = ("x", "phi", "phi_tilde", "rho", "u", "P", "P_s", "beta", "T", "e_diss", "e_num", "lam", "r_c",
        "S_hat", "T_hat_max", "T_hat_centre", "T_hat_peak", "e_uniform", "T_hat", "lam_hat", "x_front",
        "P_piston")


def _frames(path):
    """The frames (the root group) of a reference file."""
    return next(iter(rc.open_case(path).values()))


def _steps(ds):
    return int(ds["steps"].values) if "steps" in ds else int(ds.attrs.get("steps", -1))


def main(argv):
    old_dir = argv[0]
    new_dir = argv[1] if len(argv) > 1 else rc.DATA
    from meso_ddt.transient import TubeRun
    for name in rc.TRANSIENT:
        if not name.startswith("implicit_"):
            continue
        old = _frames(os.path.join(old_dir, f"ref_{name}.nc"))
        new = _frames(os.path.join(new_dir, f"ref_{name}.nc"))
        d = copy.deepcopy(rc.TRANSIENT[name])
        d.setdefault("implicit", {})["cfl_max"] = 1.0
        fine = TubeRun(d).run()
        print(f"{name}: steps old {_steps(old)}, new {_steps(new)}, fine (cfl_max = 1) {_steps(fine)}; frames at {np.round(new['t_frame'].values * 1e6, 4)} us")
        assert np.allclose(old["t_frame"], new["t_frame"], rtol=1e-12, atol=0)
        print(f"  {'variable':13s} {'old - fine':>11s} {'new - fine':>11s} {'new - old':>11s} {'rel':>9s}")
        for v in VARS:
            if v not in new:
                continue
            tdim = new[v].dims[0]
            sl = slice(1, -1) if tdim == "t_frame" else slice(1, None)
            a, b = old[v].values[sl], new[v].values[sl]
            f = fine[v].values[sl]
            if a.size == 0:
                continue
            scale = np.nanmax(np.abs(b)) or 1.0
            print(f"  {v:13s} {np.nanmax(np.abs(a - f)):11.3e} {np.nanmax(np.abs(b - f)):11.3e} "
                  f"{np.nanmax(np.abs(b - a)):11.3e} {np.nanmax(np.abs(b - a)) / scale:9.2e}")


if __name__ == "__main__":
    main(sys.argv[1:])
