"""Shared command line of the figure scripts (scripts/fig*.py)."""
from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def steady_args(doc: str, default_out: str, default_up: float, inert: bool):
    ap = argparse.ArgumentParser(description=doc)
    ap.add_argument("-o", "--output", default=default_out, help=f"PNG file (default {default_out})")
    ap.add_argument("--file", default=None,
                    help="draw from this steady netCDF file (meso-ddt steady ... -o FILE) "
                         "instead of solving here")
    ap.add_argument("--up", type=float, default=default_up,
                    help=f"piston speed (m/s) when solving here (default {default_up})")
    ap.add_argument("-N", type=int, default=100, help="radial cells of the sphere (default 100)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="parameter override (SI), repeatable")
    ap.add_argument("--nc", default=None, help="also write the solution to this netCDF file")
    a = ap.parse_args()
    return a


def steady_dataset(a, inert: bool):
    import xarray as xr

    from meso_ddt.params import DEFAULT, parse_assignment
    from meso_ddt.steady import solve
    if a.file:
        with xr.open_dataset(a.file) as ds:
            return ds.load()
    params = DEFAULT.replace(**dict(parse_assignment(s) for s in a.set))
    ds = solve(a.up, params, inert=inert, N=a.N)
    if a.nc:
        from meso_ddt.output import write_netcdf
        write_netcdf(ds, a.nc)
    return ds


def done(path, ds=None):
    """Print the written figure and, for a steady solution, its key results
    (read as 0-d variables or, in older files, attributes)."""
    extra = ""
    if ds is not None:
        from meso_ddt.output import result
        extra = (f"  (u_p = {float(ds.attrs['u_p']):.4g} m/s, D = {float(result(ds, 'D')):.2f} m/s, "
                 f"peak centre T_hat = {float(result(ds, 'T_hat_peak')):.1f} K, "
                 f"ignited = {int(result(ds, 'ignited', 0))})")
    print(f"written {path}{extra}")
