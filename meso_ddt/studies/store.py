"""Sweep results: the Dataset of a sweep, resume bookkeeping, the sweep
file (netCDF4, one group per sweep) and its text summary."""
from __future__ import annotations

import itertools
import math
import os
import sys
import time
from typing import TYPE_CHECKING

import numpy as np
import xarray as xr

from ..ioerrors import WRITE_ERRORS, failure
from ..output import FILL_INT, atomic, dtype_of, nc_attr, setting_attrs, var_attrs
from ..params import param_spec
from ..tomlio import dumps, sorted_doc

if TYPE_CHECKING:
    from .config import SweepSpec

KIND = "sweep"
FLOAT_VARS = ("u_p_threshold", "u_p_lo", "u_p_hi", "n_solves", "D", "phi_f", "P_s_f",
              "T_hat_peak", "T_hat_peak_threshold")
# a point of a transient sweep (meso_ddt.studies.tubeconfig)
TUBE_VARS = ("ignited", "ignition_time", "ignition_distance", "ignition_x0", "u_piston_at_ignition",
             "D_local_over_D_steady", "t_steady", "T_hat_peak_face", "T_hat_peak_startup",
             "T_hat_peak_steady", "wall_time", "compile_time")
TUBE_THRESHOLD_VARS = ("u_p_threshold", "u_p_lo", "u_p_hi", "n_runs")


def result_vars(ds_or_kind, threshold: bool = False) -> tuple[tuple, tuple]:
    """(number variables, string variables) of a sweep's points: of a
    Dataset (its ``study`` attribute) or of a kind and threshold flag."""
    if isinstance(ds_or_kind, xr.Dataset):
        threshold = bool(ds_or_kind.attrs.get("threshold", 0))
        ds_or_kind = ds_or_kind.attrs.get("study", "steady")
    if ds_or_kind == "transient":
        return TUBE_VARS + (TUBE_THRESHOLD_VARS if threshold else ()), ("ignition_zone", "error")
    return FLOAT_VARS, ("error",)


def empty_dataset(spec: SweepSpec, solver: dict, base: dict | None = None) -> xr.Dataset:
    """The Dataset of a sweep before any point is done (NaN, empty strings)."""
    if spec.kind == "transient":
        return _empty_transient(spec, solver, base)
    dims = tuple(spec.axes)
    coords = {}
    for name, vals in spec.axes.items():
        sp = param_spec(name)
        coords[name] = (name, np.asarray(vals, float), setting_attrs(sp.units, sp.long_name, name))
    data = {}
    for v in FLOAT_VARS:
        data[v] = (dims, np.full(spec.shape, np.nan), var_attrs(v, KIND))
    data["error"] = (dims, np.full(spec.shape, "", dtype=object),
                     var_attrs("error", KIND))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs = {"sweep_name": spec.name, "label": spec.label, "parameters": " ".join(dims),
                "settings": spec.settings(solver), "N": solver["N"], "tol": solver["tol"],
                "u_p_ref": solver.get("u_p_ref") or math.nan,
                "baseline": dumps(sorted_doc(spec.params))}
    return ds


def _empty_transient(spec, solver, base) -> xr.Dataset:
    dims = spec.dim_names
    coords = {d: (d, np.asarray(vals, float), spec.axis_attrs.get(key, {}))
              for d, (key, vals) in zip(dims, spec.axes.items())}
    floats, strings = result_vars("transient", solver.get("threshold", False))
    data = {v: (dims, np.full(spec.shape, np.nan), var_attrs(v)) for v in floats}
    data.update({v: (dims, np.full(spec.shape, "", dtype=object), var_attrs(v, KIND)) for v in strings})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs = {"sweep_name": spec.name, "label": spec.label, "parameters": " ".join(spec.axes),
                "settings": spec.settings(solver, base), "study": "transient",
                "threshold": int(bool(solver.get("threshold"))),
                "baseline": dumps(sorted_doc(spec.params))}
    return ds


def point_done(ds: xr.Dataset, index, retry_failed: bool = False) -> bool:
    """A point is done when it has its result (or a recorded failure,
    unless ``retry_failed``)."""
    err = str(ds["error"].values[index])
    if err:
        return not retry_failed
    done = "wall_time" if ds.attrs.get("study") == "transient" else "u_p_threshold"
    return bool(np.isfinite(ds[done].values[index]))


def merge_old(new: xr.Dataset, old: xr.Dataset, spec: SweepSpec) -> None:
    """Copy the old results of points with the same parameter values."""
    lookup = []
    for name, vals in zip(spec.dim_names, spec.axes.values()):
        if name not in old.dims:
            return
        oldv = {float(x): j for j, x in enumerate(old[name].values)}
        lookup.append([oldv.get(float(x)) for x in vals])
    floats, strings = result_vars(new)
    for idx in itertools.product(*(range(n) for n in spec.shape)):
        jdx = tuple(lookup[a][i] for a, i in enumerate(idx))
        if any(j is None for j in jdx):
            continue
        for v in floats:
            if v in old:
                new[v].values[idx] = old[v].values[jdx]
        for v in strings:
            if v in old:
                new[v].values[idx] = str(old[v].values[jdx])


def open_sweeps(path: str) -> dict:
    """The sweeps of a sweep file as ``{name: Dataset}`` (loaded, file closed),
    with the root attributes under the key ``"/"`` as a Dataset."""
    tree = xr.open_datatree(path, engine="netcdf4")
    try:
        tree.load()
        out = {"/": tree.to_dataset().copy()}
        for name, node in tree.children.items():
            ds = node.to_dataset().copy()
            for v in ("error", "ignition_zone"):
                if v in ds:
                    ds[v] = ds[v].astype(object)
            out[name] = ds
    finally:
        tree.close()
    return out


def is_sweep_file(path: str) -> bool:
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return ds.attrs.get("meso_ddt_kind") == KIND
    except Exception:  # noqa: BLE001
        return False


def write_sweeps(path: str, root_attrs: dict, sweeps: dict) -> None:
    """Atomic write of all sweeps as netCDF4 groups (tmp file + rename).

    Written with netCDF4 directly: xarray's writer takes a cluster-wide
    lock through the dask scheduler while a distributed Client is active
    (about 0.2-1 s per write), and this file has a single writer."""
    import netCDF4
    with atomic(path) as tmp:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            for k, v in root_attrs.items():
                nc.setncattr(k, nc_attr(v))
            for name, ds in sweeps.items():
                g = nc.createGroup(name)
                for k, v in ds.attrs.items():
                    g.setncattr(k, nc_attr(v))
                for d in ds.dims:
                    g.createDimension(d, ds.sizes[d])
                for c in ds.coords:
                    var = g.createVariable(c, "f8", ds[c].dims)       # no _FillValue (CF)
                    var[:] = ds[c].values
                    var.setncatts({k: nc_attr(v) for k, v in ds[c].attrs.items()})
                for vname, da in ds.data_vars.items():
                    if vname in ("error", "ignition_zone") or da.dtype.kind in "OUS":
                        var = g.createVariable(vname, str, da.dims)
                        vals = np.array([str(x) for x in da.values.ravel()], dtype=object)
                        var[...] = vals.reshape(da.shape)
                    elif dtype_of(vname) != np.float64:      # flags and counts: NaN (not done) is the fill
                        var = g.createVariable(vname, dtype_of(vname), da.dims, fill_value=FILL_INT)
                        var[...] = np.where(np.isfinite(da.values), da.values, FILL_INT).astype(dtype_of(vname))
                    else:
                        var = g.createVariable(vname, "f8", da.dims, fill_value=False)
                        var[...] = da.values
                    var.setncatts({k: nc_attr(v) for k, v in da.attrs.items()
                                   if k != "_FillValue"})


def summary_table(tree_or_path) -> str:
    """A plain-text table of every point: sweep, parameters, threshold,
    bracket, D, phi_f, T_hat_peak, error."""
    sweeps = open_sweeps(tree_or_path) if isinstance(tree_or_path, (str, os.PathLike)) else \
        {k: v.to_dataset() for k, v in tree_or_path.children.items()}
    if any(ds.attrs.get("study") == "transient" for k, ds in sweeps.items() if k != "/"):
        return _transient_table(sweeps)
    lines = [f"{'sweep':<8} {'point':<28} {'u_p_thr':>9} {'u_p_lo':>9} {'u_p_hi':>9} "
             f"{'D':>8} {'phi_f':>7} {'T_pk_ref':>8} {'T_pk_thr':>8}  error"]
    for name, ds in sweeps.items():
        if name == "/":
            continue
        dims = [d for d in ds["u_p_threshold"].dims]
        shape = ds["u_p_threshold"].shape
        for idx in itertools.product(*(range(n) for n in shape)):
            pt = ", ".join(f"{d}={_fmt_param(d, ds[d].values[i])}" for d, i in zip(dims, idx))
            v = {k: float(ds[k].values[idx]) for k in FLOAT_VARS}
            lines.append(f"{name:<8} {pt:<28} {v['u_p_threshold']:9.3f} {v['u_p_lo']:9.3f} "
                         f"{v['u_p_hi']:9.3f} {v['D']:8.2f} {v['phi_f']:7.4f} "
                         f"{v['T_hat_peak']:8.1f} {v['T_hat_peak_threshold']:8.1f}  "
                         f"{str(ds['error'].values[idx])}")
    return "\n".join(lines)


def _transient_table(sweeps: dict) -> str:
    """The table of a transient sweep: per point the first ignition beyond
    x_face (time us, initial position and distance from the piston then mm,
    zone, piston speed then, local D/D_steady), the tube threshold (a
    column only where a sweep computes one); the wall time."""
    thr = any("u_p_threshold" in ds for k, ds in sweeps.items() if k != "/")
    lines = [f"{'sweep':<8} {'point':<24} {'ignited':>7} {'t_ign_us':>9} {'x0_mm':>8} {'dist_mm':>8} "
             f"{'zone':<12} {'u_pist':>7} {'D/D_st':>7} " + (f"{'u_p_thr':>8} " if thr else "")
             + f"{'wall_s':>7}  error"]
    for name, ds in sweeps.items():
        if name == "/":
            continue
        dims = list(ds["wall_time"].dims)
        for idx in itertools.product(*(range(n) for n in ds["wall_time"].shape)):
            pt = ", ".join(f"{d}={float(ds[d].values[i]):g}" for d, i in zip(dims, idx))
            g = lambda v: float(ds[v].values[idx]) if v in ds else math.nan  # noqa: E731
            ig = g("ignited")
            lines.append(f"{name:<8} {pt:<24} {('yes' if ig == 1 else 'no' if ig == 0 else '?'):>7} "
                         f"{g('ignition_time') * 1e6:9.3f} {g('ignition_x0') * 1e3:8.3f} "
                         f"{g('ignition_distance') * 1e3:8.3f} "
                         f"{str(ds['ignition_zone'].values[idx]):<12} {g('u_piston_at_ignition'):7.2f} "
                         f"{g('D_local_over_D_steady'):7.4f} " + (f"{g('u_p_threshold'):8.3f} " if thr else "")
                         + f"{g('wall_time'):7.1f}  {str(ds['error'].values[idx])}")
    return "\n".join(lines)


def _fmt_param(name, v):
    sp = param_spec(name)
    if sp is not None and sp.units == "m":
        return f"{v * 1e6:g}um"
    return f"{v:g}"


class PeriodicWriter:
    """Writes a study's file (``write()``, atomic) when the first result
    comes, then at most every ``interval`` s (wall clock), and at the end.
    A failed write during the study is reported once on stderr and retried
    at the next cadence (the results stay in memory); ``on_disk`` is the
    number of results (``what``: "points", "runs") in the file last
    written."""

    def __init__(self, path, write, on_disk, interval, what="points"):
        self.path, self.write, self.on_disk, self.interval, self.what = path, write, on_disk, interval, what
        self.last = time.perf_counter()
        self.warned = False

    def _try(self, done):
        try:
            self.write()
        except WRITE_ERRORS as e:
            return failure(e, self.path)
        self.on_disk = done
        self.last = time.perf_counter()
        return None

    def maybe(self, done, first=False):
        """Write if the first point just finished or the cadence is due."""
        if not (first or time.perf_counter() - self.last >= self.interval):
            return
        err = self._try(done)
        if err is not None and not self.warned:
            self.warned = True
            print(f"meso-ddt: warning: {err.headline()}; {self.on_disk} {self.what} kept there; computing on, "
                  f"the write is retried every {self.interval:g} s", file=sys.stderr)

    def final(self, done):
        """The last write: None, or the WriteFailure if it failed."""
        return self._try(done)
