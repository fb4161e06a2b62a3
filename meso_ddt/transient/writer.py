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

from ..output import global_attrs, nc_attr, var_attrs

CELL_FIELDS = ("x", "phi", "phi_tilde", "rho", "u", "P", "P_s", "beta", "T", "e_diss", "e_num")
SPHERE_FIELDS = ("lam", "r_c", "S_hat", "T_hat_max", "T_hat_centre", "T_hat_peak", "e_uniform",
                 "sphere_state")
PROFILE_FIELDS = ("T_hat", "lam_hat")
FRAME_SCALARS = ("x_front", "x_piston", "u_piston", "P_piston")
EXTRA_ATTRS = {
    "e_num": ("J kg-1", "cumulative numerical dissipation of the hydro step (thermal energy it adds)"),
    "x_front": ("m", "compaction front position (phi at the mid-level between phi0 and phi_f)"),
    "x_piston": ("m", "piston face position"),
    "u_piston": ("m s-1", "piston speed"),
    "P_piston": ("Pa", "granular pressure on the piston face"),
    "e_diss": ("J kg-1", "cumulative Eq. 5 dissipation per unit mass"),
    "T": ("K", "bulk temperature (with spheres: the sphere volume average, Eq. 17; "
               "without: T0 + (e - e_cold - B)/c_v)"),
    "T_hat_peak": ("K", "peak centre hot-spot temperature so far"),
    "T_hat_centre": ("K", "temperature of the centre cell of the sphere"),
    "e_uniform": ("J kg-1", "cumulative energy deposited uniformly in the sphere (numerical "
                            "dissipation of the hydro step)"),
    "sphere_state": ("1", "sphere state: 0 skipped (unforced, uniform), 1 active, 2 ignited (frozen)"),
    "S_hat": ("W m-3", "heating rate in the localization centre over the last sphere step (Eq. 21)"),
}


def attrs_for(name):
    if name in EXTRA_ATTRS:
        u, ln = EXTRA_ATTRS[name]
        return {"units": u, "long_name": ln}
    return var_attrs(name)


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
        self.k = 0
        nc.sync()

    def _reopen(self, k, n_cells):
        """Continue an existing file (restart): frames from index ``k`` on are
        (re)written, earlier ones kept."""
        self.nc = netCDF4.Dataset(self.path, "a")
        have = len(self.nc.dimensions["time"])
        missing = [f for f in self.fields + self.profiles if f not in self.nc.variables]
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
        self.k += 1
        self.nc.sync()

    def close(self, attrs=None):
        if self.nc is None:
            return
        for k, v in (attrs or {}).items():
            self.nc.setncattr(k, nc_attr(v))
        self.nc.close()
        self.nc = None
