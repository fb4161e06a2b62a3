"""Streaming netCDF4 writer for transient frames (DESIGN 6).

Dimensions ``time`` (unlimited) and ``cell``; ``x(time, cell)`` and the cell
fields (``phi``, ``phi_tilde``, ``rho``, ``u``, ``P``, ``P_s``, ``beta``,
``T``, ``e_diss``, ``e_num``) on ``(time, cell)``; per-frame scalars
(``x_front``, ``x_piston``, ``u_piston``, ``P_piston``) on ``time``. Each
frame is appended and the file is synced, so a run that stops leaves every
frame written so far readable. The per-cell variables (``t_arr(cell)``,
the front arrival times) are rewritten with every frame: they are those of
the last frame written. Attributes from :mod:`meso_ddt.output`.
"""
from __future__ import annotations

import netCDF4
import numpy as np

from ..output import attrs_for, global_attrs, nc_attr, var_attrs
from .fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS, PROFILE_FIELDS

class FrameWriter:
    """Append frames of ``n_cells`` (already strided) cells to ``path``."""

    def __init__(self, path, cell_index, title, config_toml="", attrs=None, fields=CELL_FIELDS,
                 r=None, append_at=None):
        self.path = str(path)
        self.fields = tuple(fields)
        self.profiles = PROFILE_FIELDS if r is not None else ()
        if append_at is not None:
            self._reopen(int(append_at), len(cell_index))
            return
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        nc = self.nc
        g = global_attrs(title, config_toml)
        g.update(attrs or {})
        for k, v in g.items():
            nc.setncattr(k, nc_attr(v))
        n = len(cell_index)
        nc.createDimension("time", None)
        nc.createDimension("cell", n)
        tv = nc.createVariable("time", "f8", ("time",), fill_value=False)
        tv.setncatts(var_attrs("time"))
        cv = nc.createVariable("cell", "i4", ("cell",), fill_value=False)
        cv.setncatts(var_attrs("cell"))
        cv[:] = np.asarray(cell_index, dtype=np.int32)
        if r is not None:
            nc.createDimension("r", len(r))
            rv = nc.createVariable("r", "f8", ("r",), fill_value=False)
            rv.setncatts(var_attrs("r"))
            rv[:] = np.asarray(r)
            for name in PROFILE_FIELDS:
                v = nc.createVariable(name, "f4", ("time", "cell", "r"), chunksizes=(1, n, len(r)),
                                      zlib=True, complevel=1)
                v.setncatts(attrs_for(name))
        for name in self.fields:
            v = nc.createVariable(name, "f8", ("time", "cell"), chunksizes=(1, n))
            v.setncatts(attrs_for(name))
        for name in FRAME_SCALARS:
            v = nc.createVariable(name, "f8", ("time",))
            v.setncatts(attrs_for(name))
        for name in CELL_VARS:
            v = nc.createVariable(name, "f8", ("cell",))
            v.setncatts(attrs_for(name))
        self.k = 0
        nc.sync()

    def _reopen(self, k, n_cells):
        """Continue an existing file (restart): frames from index ``k`` on are
        (re)written, earlier ones kept."""
        self.nc = netCDF4.Dataset(self.path, "a")
        have = len(self.nc.dimensions["time"])
        missing = [f for f in self.fields + self.profiles + CELL_VARS if f not in self.nc.variables]
        if have < k or len(self.nc.dimensions["cell"]) != n_cells or missing:
            self.nc.close()
            raise ValueError(f"output = {self.path!r} does not hold the {k} frames of the run being "
                             f"restarted (it has {have}; cells or variables differ: {missing})")
        self.k = k

    def write(self, t, fields, scalars):
        k = self.k
        self.nc["time"][k] = t
        for name in self.fields:
            self.nc[name][k, :] = fields[name]
        for name in self.profiles:
            self.nc[name][k, :, :] = fields[name]
        for name in FRAME_SCALARS:
            self.nc[name][k] = scalars[name]
        for name in CELL_VARS:
            self.nc[name][:] = fields[name]
        self.k += 1
        self.nc.sync()

    def close(self, attrs=None):
        if self.nc is None:
            return
        for k, v in (attrs or {}).items():
            self.nc.setncattr(k, nc_attr(v))
        self.nc.close()
        self.nc = None
