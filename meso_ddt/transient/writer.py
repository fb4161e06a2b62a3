"""Streaming netCDF4 writer for transient frames (DESIGN 6).

Dimensions ``time`` (unlimited) and ``cell``; ``x(time, cell)`` and the cell
fields (``phi``, ``phi_tilde``, ``rho``, ``u``, ``P``, ``P_s``, ``beta``,
``T``, ``e_diss``, ``e_num``) on ``(time, cell)``; per-frame scalars
(``x_front``, ``x_piston``, ``u_piston``, ``P_piston``) on ``time``. Each
frame is appended and the file is synced, so a run that stops leaves every
frame written so far readable. Attributes from :mod:`meso_ddt.output`.
"""
from __future__ import annotations

import netCDF4
import numpy as np

from ..output import global_attrs, var_attrs

CELL_FIELDS = ("x", "phi", "phi_tilde", "rho", "u", "P", "P_s", "beta", "T", "e_diss", "e_num")
FRAME_SCALARS = ("x_front", "x_piston", "u_piston", "P_piston")
EXTRA_ATTRS = {
    "e_num": ("J kg-1", "cumulative numerical dissipation of the hydro step (thermal energy it adds)"),
    "x_front": ("m", "compaction front position (phi at the mid-level between phi0 and phi_f)"),
    "x_piston": ("m", "piston face position"),
    "u_piston": ("m s-1", "piston speed"),
    "P_piston": ("Pa", "granular pressure on the piston face"),
    "e_diss": ("J kg-1", "cumulative Eq. 5 dissipation per unit mass"),
    "T": ("K", "bulk temperature T0 + (e - e_cold - B)/c_v"),
}


def attrs_for(name):
    if name in EXTRA_ATTRS:
        u, ln = EXTRA_ATTRS[name]
        return {"units": u, "long_name": ln}
    return var_attrs(name)


class FrameWriter:
    """Append frames of ``n_cells`` (already strided) cells to ``path``."""

    def __init__(self, path, cell_index, title, config_toml="", attrs=None):
        self.path = str(path)
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        nc = self.nc
        g = global_attrs(title, config_toml)
        g.update(attrs or {})
        for k, v in g.items():
            nc.setncattr(k, _attr(v))
        n = len(cell_index)
        nc.createDimension("time", None)
        nc.createDimension("cell", n)
        tv = nc.createVariable("time", "f8", ("time",), fill_value=False)
        tv.setncatts(var_attrs("time"))
        cv = nc.createVariable("cell", "i4", ("cell",), fill_value=False)
        cv.setncatts(var_attrs("cell"))
        cv[:] = np.asarray(cell_index, dtype=np.int32)
        for name in CELL_FIELDS:
            v = nc.createVariable(name, "f8", ("time", "cell"), chunksizes=(1, n))
            v.setncatts(attrs_for(name))
        for name in FRAME_SCALARS:
            v = nc.createVariable(name, "f8", ("time",))
            v.setncatts(attrs_for(name))
        self.k = 0
        nc.sync()

    def write(self, t, fields, scalars):
        k = self.k
        self.nc["time"][k] = t
        for name in CELL_FIELDS:
            self.nc[name][k, :] = fields[name]
        for name in FRAME_SCALARS:
            self.nc[name][k] = scalars[name]
        self.k += 1
        self.nc.sync()

    def close(self, attrs=None):
        if self.nc is None:
            return
        for k, v in (attrs or {}).items():
            self.nc.setncattr(k, _attr(v))
        self.nc.close()
        self.nc = None


def _attr(v):
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if v is None:
        return ""
    if isinstance(v, np.floating):
        return float(v)
    return v
