"""Streaming netCDF4 writer for transient frames (docs/output.md), in the file
layout of :mod:`meso_ddt.transient.layout` (dimensions, variables, storage
types, chunking and attributes are defined there, once for this file and
the in-memory Dataset).

Each frame is appended and the file is synced, so a run that stops leaves
every frame written so far readable. The per-cell variables (``t_arr(cell)``,
the front arrival times) are rewritten with every frame: they are those of
the last frame written. Scalar results are 0-d variables, settings and the
run's record global attributes (:func:`~.layout.split_scalars`).
"""
from __future__ import annotations

import netCDF4
import numpy as np

from ..output import dtype_of, global_attrs, nc_attr, var_attrs
from .fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS, PROFILE_FIELDS
from .layout import CELL_INDEX, KIND, RADIUS, FrameLayout, split_scalars


class FrameWriter:
    """Append frames of ``n_cells`` (already strided) cells to ``path``;
    ``r`` (m) the sphere's radial cell centres if profiles are written.
    ``append_at``/``profile_at``: continue a file (restart) from frame
    ``append_at`` and profile frame ``profile_at``."""

    def __init__(self, path, cell_index, title, config_toml="", attrs=None, fields=CELL_FIELDS,
                 r=None, append_at=None, profile_at=0):
        self.path = str(path)
        self.layout = FrameLayout(len(cell_index), tuple(fields), None if r is None else len(r))
        self.fields = self.layout.fields
        self.profiles = self.layout.profiles
        if append_at is not None:
            self._reopen(int(append_at), int(profile_at), len(cell_index))
            return
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        nc = self.nc
        results, settings = split_scalars(attrs or {})
        for k, v in {**global_attrs(title, config_toml), **settings}.items():
            nc.setncattr(k, nc_attr(v))
        for name, size in self.layout.dims().items():
            nc.createDimension(name, size)
        known = {CELL_INDEX: np.asarray(cell_index, dtype=np.int32), RADIUS: None if r is None else np.asarray(r)}
        for v in self.layout.variables():
            var = nc.createVariable(v.name, v.dtype, v.dims, **v.nc_args())
            var.setncatts(v.nc_attrs())
            if v.role in known:
                var[:] = known[v.role]
        self._results(results)
        self.k = 0
        self.kp = 0
        nc.sync()

    def _results(self, results: dict):
        """Write (or overwrite) scalar results as 0-d variables."""
        for name, value in results.items():
            if name not in self.nc.variables:
                self.nc.createVariable(name, dtype_of(name), ()).setncatts(var_attrs(name, KIND))
            self.nc[name].assignValue(np.asarray(value, dtype=dtype_of(name)))

    def _reopen(self, k, kp, n_cells):
        """Continue an existing file (restart): frames from index ``k`` on
        (profile frames from ``kp`` on) are (re)written, earlier ones kept."""
        self.nc = netCDF4.Dataset(self.path, "a")
        dims = self.nc.dimensions
        have = len(dims["t_frame"]) if "t_frame" in dims else -1       # -1: not a file of this layout
        have_p = len(dims["t_profile"]) if "t_profile" in dims else 0
        missing = [v.name for v in self.layout.variables() if v.name not in self.nc.variables]
        if have < k or (self.profiles and have_p < kp) or len(self.nc.dimensions["cell"]) != n_cells or missing:
            self.nc.close()
            raise ValueError(f"output = {self.path!r} does not hold the {k} frames of the run being "
                             f"restarted (it has {have if have >= 0 else 'no'} frames; cells or variables differ: {missing})")
        self.k = k
        self.kp = kp

    def write(self, t, fields, scalars):
        """Append the frame at time ``t`` (s): ``fields`` per cell (with the
        profiles, if this frame writes them), ``scalars`` per frame."""
        k = self.k
        self.nc["t_frame"][k] = t
        for name in self.fields:
            self.nc[name][k, :] = fields[name]
        if self.profiles and PROFILE_FIELDS[0] in fields:
            self.nc["t_profile"][self.kp] = t
            for name in self.profiles:
                self.nc[name][self.kp, :, :] = fields[name]
            self.kp += 1
        for name in FRAME_SCALARS:
            self.nc[name][k] = scalars[name]
        for name in CELL_VARS:
            self.nc[name][:] = fields[name]
        self.k += 1
        self.nc.sync()

    def close(self, attrs=None):
        """Write the run's scalars (results as variables, the rest as
        attributes: :func:`~.layout.split_scalars`) and close the file."""
        if self.nc is None:
            return
        results, rest = split_scalars({}, attrs)
        self._results(results)
        classes = (attrs or {}).get("size_classes")
        if classes:
            from ..classes import class_variables
            for name, (dims, value, va) in class_variables(classes, KIND).items():
                if dims and "size_class" not in self.nc.dimensions:
                    self.nc.createDimension("size_class", len(value))
                if dims and name not in ("size_class", "R", "w"):
                    va = {**va, "coordinates": "R w"}       # CF auxiliary coordinates of size_class
                if name not in self.nc.variables:
                    self.nc.createVariable(name, value.dtype, dims).setncatts(va)
                self.nc[name][...] = value
        for k, v in rest.items():
            self.nc.setncattr(k, nc_attr(v))
        self.nc.close()
        self.nc = None
