"""Streaming netCDF4 writer for transient frames (DESIGN 6).

Dimensions ``t_frame`` (unlimited) and ``cell``; ``x(t_frame, cell)``, an
auxiliary coordinate (every field on ``(t_frame, cell)`` names it in its
``coordinates``), and the cell fields (``phi``, ``phi_tilde``, ``rho``,
``u``, ``P``, ``P_s``, ``beta``, ``T``, ``e_diss``, ``e_num`` and the
spheres' per-cell outputs; ``sphere_state`` an int8 flag) on
``(t_frame, cell)``; per-frame scalars (``x_front``, ``x_piston``,
``u_piston``, ``P_piston``) on ``t_frame``. The radial profiles ``T_hat``,
``lam_hat`` are on ``(t_profile, cell, r)``, ``t_profile``
(unlimited) a coarser cadence of their own. Each frame is appended and the
file is synced, so a run that stops leaves every frame written so far
readable. The per-cell variables (``t_arr(cell)``, the front arrival
times) are rewritten with every frame: they are those of the last frame
written. Scalar results are 0-d variables, settings and the run's record
global attributes (:mod:`meso_ddt.output`, whose schema this follows).
"""
from __future__ import annotations

import netCDF4
import numpy as np

from ..output import dtype_of, global_attrs, nc_attr, split_results, var_attrs
from .fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS, PROFILE_FIELDS

KIND = "transient"


class FrameWriter:
    """Append frames of ``n_cells`` (already strided) cells to ``path``;
    ``r`` (m) the sphere's radial cell centres if profiles are written.
    ``append_at``/``profile_at``: continue a file (restart) from frame
    ``append_at`` and profile frame ``profile_at``."""

    def __init__(self, path, cell_index, title, config_toml="", attrs=None, fields=CELL_FIELDS,
                 r=None, append_at=None, profile_at=0):
        self.path = str(path)
        self.fields = tuple(fields)
        self.profiles = PROFILE_FIELDS if r is not None else ()
        if append_at is not None:
            self._reopen(int(append_at), int(profile_at), len(cell_index))
            return
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        nc = self.nc
        results, settings = split_results(attrs or {}, KIND)
        for k, v in {**global_attrs(title, config_toml), **settings}.items():
            nc.setncattr(k, nc_attr(v))
        n = len(cell_index)
        nc.createDimension("t_frame", None)
        nc.createDimension("cell", n)
        self._coord("t_frame", "f8", ("t_frame",))
        self._coord("cell", "i4", ("cell",))[:] = np.asarray(cell_index, dtype=np.int32)
        if r is not None:
            nc.createDimension("t_profile", None)
            nc.createDimension("r", len(r))
            self._coord("t_profile", "f8", ("t_profile",))
            self._coord("r", "f8", ("r",))[:] = np.asarray(r)
            for name in PROFILE_FIELDS:
                v = nc.createVariable(name, "f4", ("t_profile", "cell", "r"), chunksizes=(1, n, len(r)),
                                      zlib=True, complevel=1)
                v.setncatts(var_attrs(name, KIND))
        for name in self.fields:
            v = nc.createVariable(name, dtype_of(name), ("t_frame", "cell"), chunksizes=(1, n),
                                  zlib=True, complevel=1, shuffle=True)     # lossless: half the size
            v.setncatts(var_attrs(name, KIND) if name == "x" else {**var_attrs(name, KIND), "coordinates": "x"})
        for name in FRAME_SCALARS:
            nc.createVariable(name, "f8", ("t_frame",)).setncatts(var_attrs(name, KIND))
        for name in CELL_VARS:
            nc.createVariable(name, "f8", ("cell",)).setncatts(var_attrs(name, KIND))
        self._results(results)
        self.k = 0
        self.kp = 0
        nc.sync()

    def _coord(self, name, dtype, dims):
        """A coordinate variable (no _FillValue: CF)."""
        v = self.nc.createVariable(name, dtype, dims, fill_value=False)
        v.setncatts(var_attrs(name, KIND))
        return v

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
        missing = [f for f in self.fields + self.profiles + CELL_VARS if f not in self.nc.variables]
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
        attributes) and close the file."""
        if self.nc is None:
            return
        results, rest = split_results(attrs or {}, KIND)
        self._results(results)
        for k, v in rest.items():
            self.nc.setncattr(k, nc_attr(v))
        self.nc.close()
        self.nc = None
