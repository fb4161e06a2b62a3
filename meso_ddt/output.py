"""Output schema (DESIGN 6): CF-1.11 variable attributes, global attributes,
and netCDF writing of finished Datasets.

Streaming of transient frames (unlimited ``time``) lives beside the
transient solver; it takes its attributes from :data:`VAR_ATTRS` and
:func:`global_attrs` so that every file speaks the same schema.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import os
import sys

import numpy as np
import xarray as xr

from . import __version__

CONVENTIONS = "CF-1.11"
REFERENCES = ("K. A. Gonthier, Modeling and analysis of reactive compaction for "
              "granular energetic solids; meso_ddt DESIGN.md")

# the one output schema table: name -> (units, long name), for every file kind
VAR_ATTRS = {
    # coordinates
    "xi": ("m", "position in the wave frame (only differences are physical)"),
    "t": ("s", "particle time since the start of the path"),
    "time": ("s", "time since piston impact"),
    "x": ("m", "position of the cell centre"),
    "r": ("m", "radial position in the localization sphere"),
    "cell": ("1", "Lagrangian cell index from the piston"),
    # bulk fields
    "phi": ("1", "solid volume fraction"),
    "phi_tilde": ("1", "no-load solid volume fraction"),
    "rho": ("kg m-3", "granular density"),
    "rho_s": ("kg m-3", "solid density"),
    "u": ("m s-1", "particle velocity (lab frame)"),
    "P": ("Pa", "granular pressure phi P_s"),
    "P_s": ("Pa", "solid pressure"),
    "beta": ("Pa", "intragranular stress"),
    "T": ("K", "bulk temperature (the sphere volume average, Eq. 17; T0 + (e - e_cold - B)/c_v)"),
    "lam": ("1", "bulk reaction progress (sphere volume average, Eq. 18)"),
    "e_diss": ("J kg-1", "cumulative Eq. 5 dissipation per unit mass"),
    "e_num": ("J kg-1", "cumulative numerical dissipation of the hydro step (thermal energy it adds)"),
    "n": ("m-3", "grain number density"),
    "n_c": ("m-3", "localization site density"),
    # hot-spot sphere
    "r_c": ("m", "localization centre radius"),
    "S_hat": ("W m-3", "heating rate in the localization centre (Eq. 21)"),
    "T_hat": ("K", "hot-spot sphere temperature"),
    "lam_hat": ("1", "hot-spot sphere reaction progress"),
    "T_hat_max": ("K", "maximum sphere temperature"),
    "T_hat_centre": ("K", "temperature of the centre cell of the sphere"),
    "T_hat_peak": ("K", "peak centre hot-spot temperature so far (an ignited sphere, sphere_state 2, "
                        "holds the value of the step that crossed T_cut, the burnt state: no peak)"),
    "e_uniform": ("J kg-1", "cumulative energy deposited uniformly in the sphere (numerical "
                            "dissipation of the hydro step)"),
    "sphere_state": ("1", "sphere state: 0 skipped (unforced, uniform), 1 active, 2 ignited (frozen)"),
    # per-cell results of a tube run
    "t_arr": ("s", "front arrival time at the cell: first time phi exceeds phi0 + 0.01 (phi_f - phi0), "
                   "the wave's foot (NaN: not arrived)"),
    # per-frame scalars of a tube run
    "x_front": ("m", "compaction front position (phi at the mid-level between phi0 and phi_f)"),
    "x_piston": ("m", "piston face position"),
    "u_piston": ("m s-1", "piston speed"),
    "P_piston": ("Pa", "granular pressure on the piston face"),
    # results
    "u_p_threshold": ("m s-1", "ignition threshold piston speed"),
    "D": ("m s-1", "compaction wave speed"),
    "phi_f": ("1", "compacted solid volume fraction"),
    "P_s_f": ("Pa", "compacted solid pressure"),
    # a tube run's ignition record (DESIGN 8) and a tube threshold
    "run": ("1", "index of the run, in the order run"),
    "round": ("1", "k-section round of the run (0: the bracket check)"),
    "u_p": ("m s-1", "piston speed"),
    "ignited": ("1", "a sphere beyond x_min (x_face) ignited before the run ended"),
    "ignition_time": ("s", "time of the first ignition beyond x_face, from the piston start"),
    "ignition_distance": ("m", "distance of the first igniting cell from the piston then"),
    "ignition_x0": ("m", "initial distance of the first igniting cell from the piston"),
    "ignition_zone": ("", "zone of the first ignition: face, start-up or steady-wave"),
    "u_piston_at_ignition": ("m s-1", "piston speed at the first ignition"),
    "D_local_over_D_steady": ("1", "local wave speed at the igniting cell over the steady D"),
    "wall_time": ("s", "wall-clock time of the run"),
    "compile_time": ("s", "wall-clock time spent compiling Numba kernels in this run"),
    "tol": ("m s-1", "tolerance of the threshold bracket"),
    ("tube_threshold", "u_p_threshold"): ("m s-1", "tube ignition threshold piston speed (bracket midpoint)"),
    # a sweep point (meso_ddt.studies): keyed (file kind, name) where the
    # meaning is narrower than the name's own
    ("sweep", "u_p_threshold"): ("m s-1", "ignition threshold piston speed (bisection midpoint)"),
    "u_p_lo": ("m s-1", "highest piston speed found not to ignite"),
    "u_p_hi": ("m s-1", "lowest piston speed found to ignite"),
    "n_solves": ("1", "steady solves used by the bisection"),
    ("sweep", "D"): ("m s-1", "compaction wave speed at the threshold"),
    ("sweep", "phi_f"): ("1", "compacted solid volume fraction at the threshold"),
    ("sweep", "P_s_f"): ("Pa", "compacted solid pressure at the threshold"),
    ("sweep", "T_hat_peak"): ("K", "peak centre hot-spot temperature, inert, at u_p_ref"),
    "T_hat_peak_threshold": ("K", "peak centre hot-spot temperature, inert, at the threshold"),
    "error": ("", "error message of a failed point (empty if it succeeded)"),
}


def var_attrs(name: str, kind: str | None = None) -> dict:
    """CF ``units`` and ``long_name`` of an output variable (of a file of
    ``kind``, where the table says more for that kind); a string variable
    (no units) has a long name only."""
    units, long_name = VAR_ATTRS.get((kind, name)) or VAR_ATTRS.get(name, ("1", name))
    return {"units": units, "long_name": long_name} if units else {"long_name": long_name}


attrs_for = var_attrs


def result(ds: xr.Dataset, name: str, default=None):
    """A scalar result of a file: its 0-d variable ``name`` (the CF
    encoding of results), else the global attribute of that name (files
    written before results were variables), else ``default``."""
    if name in ds.variables and ds[name].ndim == 0:
        return ds[name].item()
    return ds.attrs.get(name, default)


def global_attrs(title: str, config_toml: str = "") -> dict:
    """The global attributes every meso_ddt file carries."""
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    return {
        "Conventions": CONVENTIONS,
        "title": title,
        "source": f"meso_ddt {__version__}",
        "history": f"{now} created by: {' '.join(os.path.basename(a) if i == 0 else a for i, a in enumerate(sys.argv))}",
        "references": REFERENCES,
        "config": config_toml,
    }


def nc_attr(v):
    """A value netCDF can store as an attribute: bools as 0/1, None as "",
    NumPy scalars as Python scalars."""
    if isinstance(v, (bool, np.bool_)):
        return int(v)
    if v is None:
        return ""
    if isinstance(v, np.generic):
        return v.item()
    return v


class OutputError(OSError):
    """An output file could not be written (an I/O error, exit 2, naming the path)."""


@contextlib.contextmanager
def atomic(path: str):
    """The one atomic writer: yields a temporary name beside ``path``; when
    the block ends without error the file is renamed onto ``path``, else it
    is removed, so a crash or Ctrl-C never leaves a half-written file."""
    tmp = f"{path}.part{os.getpid()}"
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_netcdf(ds: xr.Dataset, path: str) -> str:
    """Write ``ds`` to netCDF4 with CF-clean coordinates (no _FillValue on
    coordinates). Writes to a temporary file first, then renames, so a crash
    never leaves a half-written file under ``path``."""
    ds = ds.copy()
    ds.attrs = {k: nc_attr(v) for k, v in ds.attrs.items()}
    encoding = {}
    for name in ds.variables:
        if name in ds.coords or name in ds.dims:
            encoding[name] = {"_FillValue": None}
        for k, v in list(ds[name].attrs.items()):
            ds[name].attrs[k] = nc_attr(v)
    try:
        with atomic(path) as tmp:
            ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4", encoding=encoding)
    except (OSError, RuntimeError) as e:      # netCDF reports I/O failures as RuntimeError
        raise OutputError(f"output = {path!r} could not be written: {' '.join(str(e).split())}") from None
    return path


def check_writable(path: str) -> str | None:
    """A one-line message if ``path`` cannot be written, else None."""
    d = os.path.dirname(os.path.abspath(path)) or "."
    if os.path.isdir(path):
        return f"output = {path!r} is a directory: must be a file path ending in .nc"
    if not os.path.isdir(d):
        return f"output = {path!r}: directory {d!r} does not exist"
    if not os.access(d, os.W_OK):
        return f"output = {path!r}: directory {d!r} is not writable"
    if os.path.exists(path) and not os.path.isfile(path):
        return f"output = {path!r} exists and is not a regular file: must be a file path ending in .nc"
    if os.path.exists(path) and not os.access(path, os.W_OK):
        return f"output = {path!r} exists and is not writable"
    return None
