"""Reference cases for the bit-for-bit regression test (issue 11).

Each case is small (seconds) and exercises one path of the code: the steady
solver (incompressible inert, Murnaghan reactive), the steady threshold, a
steady sweep on Dask, transient bulk runs (equilibrium and finite
``mu_tilde``, first order, steady-history drive) and coupled runs (reactive
with ignition and sub-stepping, inert with skipping, a restarted run), with
the explicit scheme, and the ramp bulk run and the reactive coupled run
with the implicit one (the default).

``python tests/reference_cases.py [NAME ...]`` writes the files (all, or
the named cases only) to ``tests/data/``;
:mod:`tests.test_reference_outputs` recomputes every case and compares it
with the stored file, every variable exactly. Regenerate the files only
for a deliberate change of the numbers, and say why in the commit.
"""
from __future__ import annotations

import os
import sys

import numpy as np
import xarray as xr

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")

# attributes that depend on the machine, the clock or the file name
VOLATILE = ("history", "wall_time", "cell_updates_per_s", "sphere_node_updates_per_s", "output",
            "restart_file", "compile_time", "run_time", "source", "config")
# attributes added after the reference files were written, with the value a
# file without them stands for (issue 13: the bulk scheme; these cases pin
# the explicit one)
ADDED = {"scheme": "explicit"}
# attributes whose text changed after the reference files were written
# (a citation, not a result): the old text, exactly, stands for the new
REWORDED = {"references": ("K. A. Gonthier, Modeling and analysis of reactive compaction for granular energetic "
                           "solids; meso_ddt DESIGN.md",
                           "K. A. Gonthier, Modeling and analysis of reactive compaction for granular energetic "
                           "solids; meso_ddt docs/model.md")}
# variable attributes moved after the reference files were written
# (docs/output.md: CF's long_name is a short label, the defining sentence
# is the comment): a reference variable's long_name sentence, exactly,
# stands for the new file's comment; the short label beside it is a label,
# not a result, and is checked by tests/test_output.py (at most
# LONG_NAME_MAX characters) instead
MOVED_TO_COMMENT = "long_name"

BULK = {
    "params": {"phi0": 0.655},
    "piston": {"u_p": 85.6, "drive": "ramp", "t_ramp": 2e-6},
    "grid": {"length": 2.0e-3, "dx": 2.0e-5},
    "run": {"t_end": 3.0e-6, "scheme": "explicit"},
    "spheres": {"enabled": False},
    "output": {"frame_every": 1.0e-6},
}


def _merge(base, **sections):
    out = {k: dict(v) for k, v in base.items()}
    for s, d in sections.items():
        out.setdefault(s, {}).update(d)
    return out


TRANSIENT = {
    "bulk_ramp": BULK,
    "bulk_finite_mu": _merge(BULK, run={"equilibrium_phi_tilde": False, "order": 1},
                             params={"mu_tilde": 1e-8}),
    "bulk_history": _merge(BULK, piston={"drive": "steady-history"}, run={"limiter": "mc"}),
    "coupled_reactive": _merge(BULK, piston={"drive": "impulsive"}, grid={"length": 1.0e-3},
                               run={"t_end": 1.5e-6},
                               spheres={"enabled": True, "N": 20, "substeps": 5, "stop": "never"},
                               output={"frame_every": 0.5e-6}),
    "coupled_inert": _merge(BULK, spheres={"enabled": True, "N": 20, "inert": True, "substeps": 20},
                            output={"frame_every": 1.0e-6, "cell_stride": 2}),
}
# the default bulk scheme (issue 13) on the ramp bulk case and the reactive
# coupled one (its spheres take one step per accepted implicit step)
TRANSIENT["implicit_bulk_ramp"] = _merge(BULK, run={"scheme": "implicit"})
TRANSIENT["implicit_coupled_reactive"] = _merge(TRANSIENT["coupled_reactive"], run={"scheme": "implicit"})
RESTART = _merge(TRANSIENT["coupled_reactive"], output={"checkpoint_every": 0.5e-6})


def steady_cases():
    from meso_ddt import Params
    from meso_ddt.steady import solve
    p = Params()
    yield "steady_inert", solve(85.6, p, inert=True, N=20)
    yield "steady_murnaghan_reactive", solve(85.6, p.replace(solid="murnaghan"), inert=False, N=20)


def threshold_case():
    from meso_ddt import Params
    from meso_ddt.steady import threshold
    r = threshold(Params(solid="murnaghan"), N=20, tol=0.05, lo=50.0, hi=150.0)
    return r.to_dataset()


SWEEP = """
[solver]
N = 20
tol = 0.1
lo = 30.0
hi = 300.0
u_p_ref = 85.6
[[sweep]]
name = "g"
values.gamma = [6, 12]
"""


def sweep_case(tmp):
    from meso_ddt.studies import run_sweeps
    cfg = os.path.join(tmp, "sweep.toml")
    with open(cfg, "w") as fh:
        fh.write(SWEEP)
    out = os.path.join(tmp, "sweep.nc")
    run_sweeps(cfg, out, n_workers=1, progress=False)
    return out


def transient_case(name, tmp):
    from meso_ddt.transient import TubeRun
    out = os.path.join(tmp, f"{name}.nc")
    TubeRun(TRANSIENT[name], output=out, keep_frames=False).run()
    return out


def restart_case(tmp):
    """The reactive coupled case run to 0.5 us with checkpoints, then
    restarted to its end."""
    import copy
    from meso_ddt.transient import TubeRun
    out = os.path.join(tmp, "restart.nc")
    first = copy.deepcopy(RESTART)
    first["run"]["t_end"] = 0.5e-6
    TubeRun(first, output=out, keep_frames=False).run()
    TubeRun(RESTART, output=out, keep_frames=False, restart=out + ".restart.nc").run()
    return out


NAMES = ("steady_inert", "steady_murnaghan_reactive", "threshold", "sweep", *TRANSIENT, "restart")


def all_cases(tmp, names=NAMES):
    """{name: path of a netCDF file} of every case in ``names``, written under ``tmp``."""
    from meso_ddt.output import write_netcdf
    unknown = sorted(set(names) - set(NAMES))
    if unknown:
        raise SystemExit(f"unknown reference case(s) {unknown}: the cases are {list(NAMES)}")
    out = {}
    if any(n.startswith("steady_") for n in names):
        for name, ds in steady_cases():
            if name in names:
                out[name] = write_netcdf(ds, os.path.join(tmp, f"{name}.nc"))
    if "threshold" in names:
        out["threshold"] = write_netcdf(threshold_case(), os.path.join(tmp, "threshold.nc"))
    if "sweep" in names:
        out["sweep"] = sweep_case(tmp)
    for name in TRANSIENT:
        if name in names:
            out[name] = transient_case(name, tmp)
    if "restart" in names:
        out["restart"] = restart_case(tmp)
    return out


def open_case(path):
    """All groups of a file as {group: Dataset} (loaded)."""
    tree = xr.open_datatree(path, engine="netcdf4", decode_times=False)
    try:
        tree.load()
        return {name: node.to_dataset().copy() for name, node in tree.subtree_with_keys}
    finally:
        tree.close()


if __name__ == "__main__":
    import shutil
    import tempfile
    os.makedirs(DATA, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in all_cases(tmp, sys.argv[1:] or NAMES).items():
            shutil.copy(path, os.path.join(DATA, f"ref_{name}.nc"))
            print(f"{name}: {os.path.getsize(path) / 1024:.0f} KiB", file=sys.stderr)
