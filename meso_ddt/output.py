"""Output schema (docs/output.md): CF-1.11 variable attributes, global attributes,
and netCDF writing of finished Datasets.

The rule: **results are variables, settings are attributes.** Every
number a computation finds about the physics (an end state, a wave
speed, a peak and where and when, the ignition flag, time and place, a
threshold and its bracket) is a variable: a 0-d variable for a scalar
result, named as in :data:`RESULTS`, with ``units``, ``long_name`` (a
short label) and ``comment`` (the sentence that defines it) from the one
table :data:`VAR_ATTRS` (flags and counts are integers, flags with
``flag_values``/``flag_meanings``). Global attributes hold
the file's CF globals, the settings the computation was given (``u_p``,
``drive``, tolerances: the same values as the embedded ``config``, TOML,
the one encoding of settings) with its set-up (the grid: ``N``, ``dx``,
the sphere radii ``r_o``, ``r_c0``), and the record of the
computation itself: text (``status``, ``message``, zone names) and costs
(step counts, ``wall_time``). Readers take a scalar result with
:func:`result` (the 0-d variable, or the attribute of files written
before this rule), or all scalars at once with :func:`scalars`.

Coordinates: steady files ``xi`` (m, ``axis = "X"``, strictly
decreasing: accepted steps only) and ``r``; transient files ``t_frame``
(s since piston impact: the paper's t at each frame), ``cell`` (the
Lagrangian cell index from the piston, ``axis = "X"``) and ``r``, with
``x(t_frame, cell)`` an auxiliary coordinate (``coordinates`` attribute
of every field), and the radial profiles on their own, coarser
``t_profile`` (s). The time since impact has no reference date, while CF
gives a time coordinate (one named ``time``, or with ``axis = "T"`` or
``standard_name = "time"``) units "s since <date>", which xarray decodes
to datetimes: so the frame time is ``t_frame``, plain seconds with none
of those (not ``t``, which would differ from the bulk ``T`` only in
case), ``xr.open_dataset(path)`` gives float seconds (no
``decode_times`` needed), and the CF checker reports no error.

Streaming of transient frames (unlimited ``t_frame``) lives beside the
transient solver; it takes its attributes from :data:`VAR_ATTRS` and
:func:`global_attrs` so that every file speaks the same schema.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import os
import sys
from typing import TYPE_CHECKING

import numpy as np

from ._version import __version__
from .records import result_names

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr

CONVENTIONS = "CF-1.11"
LONG_NAME_MAX = 40
REFERENCES = ("K. A. Gonthier, Modeling and analysis of reactive compaction for "
              "granular energetic solids; meso_ddt docs/model.md")

# the one output schema table, for every file kind: name -> (units, long_name)
# or (units, long_name, comment). CF's long_name is a short label (at most
# LONG_NAME_MAX characters: it is what xarray's plots put on an axis or a
# colour bar); the sentence that defines the variable, where a label cannot
# say it all, is its comment
VAR_ATTRS = {
    # coordinates
    "xi": ("m", "wave-frame position",
           "position in the wave frame (only differences are physical)"),
    "t_particle": ("s", "particle time",
                   "particle time since the start of the path"),
    "t_frame": ("s", "time since piston impact"),
    "t_profile": ("s", "time since impact, radial profiles",
                  "time since piston impact of the radial profiles"),
    "x": ("m", "position of the cell centre"),
    "r": ("m", "radial position in the sphere",
          "radial position in the localization sphere"),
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
    "T": ("K", "bulk temperature",
          "bulk temperature (the sphere volume average, Eq. 17; T0 + (e - e_cold - B)/c_v)"),
    "lam": ("1", "bulk reaction progress",
            "bulk reaction progress (sphere volume average, Eq. 18)"),
    "e_diss": ("J kg-1", "cumulative Eq. 5 dissipation",
               "cumulative Eq. 5 dissipation per unit mass"),
    "e_num": ("J kg-1", "cumulative numerical dissipation",
              "cumulative numerical dissipation of the hydro step (thermal energy it adds)"),
    "n": ("m-3", "grain number density"),
    "n_c": ("m-3", "localization site density"),
    # hot-spot sphere
    "r_c": ("m", "localization centre radius"),
    "S_hat": ("W m-3", "localization-centre heating rate",
              "heating rate in the localization centre (Eq. 21)"),
    "T_hat": ("K", "hot-spot sphere temperature"),
    "lam_hat": ("1", "hot-spot sphere reaction progress"),
    "T_hat_max": ("K", "maximum sphere temperature"),
    "T_hat_centre": ("K", "sphere centre temperature",
                     "temperature of the centre cell of the sphere"),
    "T_hat_peak": ("K", "peak centre hot-spot temperature",
                   "peak centre hot-spot temperature so far (an ignited sphere, sphere_state 2, "
                        "holds the value of the step that crossed T_cut, the burnt state: no peak)"),
    # melting in the sphere (docs/melting.md)
    "f_melt": ("1", "sphere-averaged melt fraction",
               "melt fraction averaged over the hot-spot sphere"),
    "r_melt": ("m", "molten radius",
               "molten radius: outer edge of the melt in the hot-spot sphere"),
    "e_withheld": ("J kg-1", "cumulative dissipation withheld (melt)",
                   "cumulative Eq. 5 dissipation withheld from molten material (melt = cap)"),
    "f_melt_peak": ("1", "peak sphere-averaged melt fraction",
                    "peak melt fraction averaged over the hot-spot sphere"),
    "r_melt_peak": ("m", "peak molten radius",
                    "peak molten radius of the hot-spot sphere"),
    "e_uniform": ("J kg-1", "cumulative uniform sphere heating",
                  "cumulative energy deposited uniformly in the sphere (numerical "
                            "dissipation of the hydro step)"),
    "sphere_state": ("", "sphere state",
                     "sphere state: 0 skipped (unforced, uniform), 1 active, 2 ignited (frozen)"),
    # grain-size classes (docs/size_classes.md)
    "size_class": ("1", "grain-size class index"),
    "R": ("m", "grain radius of the size class"),
    "w": ("1", "mass fraction of the size class"),
    "share": ("1", "dissipation share of the size class",
              "share a_k of the cell's specific dissipation taken by the size class (partition)"),
    "class_r_o": ("m", "sphere radius of the size class",
                  "localization sphere radius of the size class"),
    "class_r_c0": ("m", "initial centre radius of the size class",
                   "initial localization centre radius of the size class (Eq. 10)"),
    "class_ignited": ("1", "size class ignited", "the size class's hot spot ignited"),
    "class_T_hat_peak": ("K", "peak centre T_hat of the size class",
                         "peak centre hot-spot temperature of the size class"),
    "class_xi_peak": ("m", "position of the class's peak T_hat",
                      "position of the size class's peak centre hot-spot temperature"),
    "class_S_hat_peak": ("W m-3", "peak heating rate of the size class",
                         "peak heating rate in the size class's localization centre"),
    "class_t_ignition": ("s", "ignition time of the size class",
                         "particle time of the size class's ignition (NaN: no ignition)"),
    "class_xi_ignition": ("m", "ignition position of the size class",
                          "position of the size class's ignition (NaN: no ignition)"),
    "ignited_class": ("1", "size class that ignited",
                      "size class that ignited the bed (-1: none)"),
    "class_n_ignited": ("1", "cells ignited in the size class",
                        "cells whose sphere of the size class ignited"),
    "ignition_class": ("1", "size class of the ignition",
                       "size class of the first ignition beyond the face layer (-1: none)"),
    ("transient", "ignited_class"): ("1", "size class of the first ignition",
                                     "size class of the first ignition anywhere (-1: none)"),
    ("transient", "class_T_hat_peak"): ("K", "peak centre T_hat of the size class",
                                        "peak centre hot-spot temperature of the size class over the cells"),
    # per-cell results of a tube run
    "t_arr": ("s", "front arrival time",
              "front arrival time at the cell: first time phi exceeds phi0 + 0.01 (phi_f - phi0), "
                   "the wave's foot (NaN: not arrived)"),
    # per-frame scalars of a tube run
    "x_front": ("m", "compaction front position",
                "compaction front position (phi at the mid-level between phi0 and phi_f)"),
    "x_piston": ("m", "piston face position"),
    "u_piston": ("m s-1", "piston speed"),
    "P_piston": ("Pa", "granular pressure on the piston face"),
    # results
    "u_p_threshold": ("m s-1", "ignition threshold piston speed"),
    "D": ("m s-1", "compaction wave speed"),
    "phi_f": ("1", "compacted solid volume fraction"),
    "P_s_f": ("Pa", "compacted solid pressure"),
    # a tube run's ignition record (docs/output.md) and a tube threshold
    "run": ("1", "index of the run, in the order run"),
    "round": ("1", "k-section round",
              "k-section round of the run (0: the bracket check)"),
    "u_p": ("m s-1", "piston speed"),
    "ignited": ("1", "ignited beyond x_face",
                "a sphere beyond x_min (x_face) ignited before the run ended"),
    "ignition_time": ("s", "time of the first ignition beyond x_face",
                      "time of the first ignition beyond x_face, from the piston start"),
    "ignition_distance": ("m", "ignition distance from the piston",
                          "distance of the first igniting cell from the piston then"),
    "ignition_x0": ("m", "initial distance of the igniting cell",
                    "initial distance of the first igniting cell from the piston"),
    "ignition_zone": ("", "zone of the first ignition",
                      "zone of the first ignition beyond x_face: face, start-up or "
                          "steady-wave (none or empty: no ignition)"),
    "u_piston_at_ignition": ("m s-1", "piston speed at the first ignition"),
    "D_local_over_D_steady": ("1", "local over steady wave speed",
                              "local wave speed at the igniting cell over the steady D"),
    "wall_time": ("s", "wall-clock time of the run"),
    "compile_time": ("s", "Numba compile time",
                     "wall-clock time spent compiling Numba kernels in this run"),
    "tol": ("m s-1", "tolerance of the threshold bracket"),
    ("tube_threshold", "u_p_threshold"): ("m s-1", "tube ignition threshold piston speed",
                                          "tube ignition threshold piston speed (bracket midpoint)"),
    # a sweep point (meso_ddt.studies): keyed (file kind, name) where the
    # meaning is narrower than the name's own
    ("sweep", "u_p_threshold"): ("m s-1", "ignition threshold piston speed",
                                 "ignition threshold piston speed (bisection midpoint)"),
    "u_p_lo": ("m s-1", "highest piston speed found not to ignite"),
    "u_p_hi": ("m s-1", "lowest piston speed found to ignite"),
    "n_solves": ("1", "steady solves of the bisection",
                 "steady solves used by the bisection (-1: none, a failed point)"),
    "n_runs": ("1", "tube runs of the bisection",
               "tube runs used by the bisection (-1: none, a failed point)"),
    ("sweep", "D"): ("m s-1", "compaction wave speed at the threshold"),
    ("sweep", "phi_f"): ("1", "compacted volume fraction at threshold",
                         "compacted solid volume fraction at the threshold"),
    ("sweep", "P_s_f"): ("Pa", "compacted solid pressure at threshold",
                         "compacted solid pressure at the threshold"),
    ("sweep", "T_hat_peak"): ("K", "peak hot-spot temperature at u_p_ref",
                              "peak centre hot-spot temperature, inert, at u_p_ref"),
    "T_hat_peak_threshold": ("K", "peak hot-spot temperature at threshold",
                             "peak centre hot-spot temperature, inert, at the threshold"),
    "error": ("", "error message",
              "error message of a failed point (empty if it succeeded)"),
    # scalar results of a steady file (0-d variables)
    ("steady", "ignited"): ("1", "hot spot ignited",
                            "the hot spot ignited (volume-averaged lam reached 0.5 or T_hat passed T_cut)"),
    "rho_s_f": ("kg m-3", "compacted solid density"),
    ("steady", "t_end"): ("s", "particle time at the end of the path"),
    "t_front": ("s", "particle time at the front",
                "particle time at which phi passes its mid-level between phi0 and phi_f (the front)"),
    ("steady", "T_hat_peak"): ("K", "peak centre hot-spot temperature",
                               "peak centre hot-spot temperature along the path"),
    "t_peak": ("s", "time of the peak hot-spot temperature",
               "particle time of the peak centre hot-spot temperature"),
    "xi_peak": ("m", "xi of the peak hot-spot temperature",
                "position of the peak centre hot-spot temperature"),
    "S_hat_peak": ("W m-3", "peak localization-centre heating rate",
                   "peak heating rate in the localization centre"),
    "phi_at_S_hat_peak": ("1", "phi at the peak heating rate",
                          "solid volume fraction at the peak heating rate"),
    "t_ignition": ("s", "particle time of ignition",
                   "particle time of ignition (NaN: no ignition)"),
    "xi_ignition": ("m", "position of ignition (NaN: no ignition)"),
    # scalar results of a transient file (0-d variables)
    "D_steady": ("m s-1", "steady compaction wave speed",
                 "compaction wave speed of the steady wave at u_p"),
    "phi_f_steady": ("1", "steady compacted solid volume fraction",
                     "compacted solid volume fraction of the steady wave at u_p"),
    "P_s_f_steady": ("Pa", "steady compacted solid pressure",
                     "compacted solid pressure of the steady wave at u_p"),
    "D_measured": ("m s-1", "measured compaction wave speed",
                   "compaction wave speed measured from the front history (NaN: no formed wave)"),
    "D_rel_error": ("1", "relative error of the wave speed",
                    "relative difference of the measured and the steady wave speed"),
    "wave_formed": ("1", "compaction wave formed",
                    "a compaction wave formed whose speed could be measured (3 front samples at "
                         "full piston speed in the fit window)"),
    ("transient", "phi_f"): ("1", "final compacted solid volume fraction",
                             "compacted solid volume fraction behind the front at the end"),
    ("transient", "P_s_f"): ("Pa", "final compacted solid pressure",
                             "compacted solid pressure behind the front at the end"),
    ("transient", "t_end"): ("s", "end time of the run",
                             "time since piston impact at which the run stopped"),
    "piston_impulse": ("Pa s", "piston impulse per unit area",
                       "time integral of the granular pressure on the piston face"),
    "piston_work": ("J m-2", "piston work per unit area",
                    "work done by the piston per unit face area"),
    "face_ignited": ("1", "first ignition in the face layer",
                     "the first ignition was in the face layer (within x_face of the piston)"),
    "n_ignited_cells": ("1", "cells whose sphere ignited"),
    "t_steady": ("s", "time the wave became steady",
                 "time from which the wave speed stays within steady_tol of D_steady to the end "
                      "(NaN: not steady at the end)"),
    "x_front_steady": ("m", "front position at t_steady"),
    "ignition_cell": ("1", "first igniting cell beyond x_face",
                      "cell of the first ignition beyond x_face (-1: no ignition)"),
    "ignition_D_local": ("m s-1", "local wave speed at ignition",
                         "local wave speed at the cell of the first ignition beyond x_face"),
    "first_ignition_cell": ("1", "first igniting cell",
                            "cell of the first ignition anywhere (-1: no ignition)"),
    "first_ignition_time": ("s", "time of the first ignition",
                            "time of the first ignition anywhere, from the piston start"),
    "first_ignition_x0": ("m", "initial distance, first igniting cell",
                          "initial distance of the first igniting cell anywhere from the piston"),
    "first_ignition_distance": ("m", "distance of first ignition from piston",
                                "distance of the first igniting cell anywhere from the piston then"),
    "first_ignition_D_local": ("m s-1", "local wave speed at first ignition",
                               "local wave speed at the cell of the first ignition anywhere"),
    "u_piston_at_first_ignition": ("m s-1", "piston speed at the first ignition",
                                   "piston speed at the first ignition anywhere"),
    "first_ignition_D_local_over_D_steady": ("1", "local/steady wave speed, first ignition",
                                             "local wave speed at the first ignition anywhere over "
                                                  "the steady D"),
    "T_hat_peak_face": ("K", "peak hot-spot temperature, face zone",
                        "peak centre hot-spot temperature of the face zone's spheres that did not "
                             "ignite (NaN: none)"),
    "T_hat_peak_startup": ("K", "peak hot-spot temperature, start-up zone",
                           "peak centre hot-spot temperature of the start-up zone's spheres that "
                                "did not ignite (NaN: none)"),
    "T_hat_peak_steady": ("K", "peak hot-spot temperature, steady zone",
                          "peak centre hot-spot temperature of the steady zone's spheres that did "
                               "not ignite (NaN: none)"),
    "n_ignited_face": ("1", "ignited spheres in the face zone"),
    "n_ignited_startup": ("1", "ignited spheres in the start-up zone"),
    "n_ignited_steady": ("1", "ignited spheres in the steady zone"),
}

# flags: name -> (flag values, flag meanings); integer (int8) variables
FLAGS = {
    "sphere_state": ((0, 1, 2), "skipped active ignited"),
    "ignited": ((0, 1), "not_ignited ignited"),
    "wave_formed": ((0, 1), "not_formed formed"),
    "face_ignited": ((0, 1), "not_face_ignition face_ignition"),
    "class_ignited": ((0, 1), "not_ignited ignited"),
}
# counts and cell indices: int32 variables (-1 where there is none, the fill value of a sweep)
COUNTS = ("n_solves", "n_runs", "n_ignited_cells", "ignition_cell", "first_ignition_cell",
          "n_ignited_face", "n_ignited_startup", "n_ignited_steady", "round", "run", "cell",
          "ignited_class", "size_class", "class_n_ignited", "ignition_class")
FILL_INT = -1
# CF axes of the coordinates (cf_xarray's ds.cf.axes finds them)
AXES = {"xi": "X", "cell": "X"}

# the scalar results, by file kind: 0-d variables (the rule above); every
# other scalar of a computation is a setting or its record (attributes)
RESULTS = {
    "steady": ("D", "phi_f", "P_s_f", "rho_s_f", "ignited", "t_end", "t_front",
               "T_hat_peak", "t_peak", "xi_peak", "S_hat_peak", "phi_at_S_hat_peak", "t_ignition",
               "xi_ignition"),
    # the run's wave and end state, then its ignition record (meso_ddt.records, which names it)
    "transient": ("D_steady", "phi_f_steady", "P_s_f_steady", "wave_formed",
                  "D_measured", "D_rel_error", "phi_f", "P_s_f", "t_end", "piston_impulse", "piston_work")
                 + result_names(),
}
# scalars a transient file does not repeat as a result: its time series holds them
NOT_RESULTS = ("x_front",)



def var_attrs(name: str, kind: str | None = None) -> dict:
    """CF attributes of an output variable (of a file of ``kind``, where the
    table says more for that kind): ``units`` and ``long_name`` (a short
    label; a string or flag variable has no units), ``comment`` (the
    defining sentence, where the table has one), and
    ``flag_values``/``flag_meanings`` for a flag."""
    units, long_name, *comment = VAR_ATTRS.get((kind, name)) or VAR_ATTRS.get(name, ("1", name))
    out = {"units": units, "long_name": long_name} if units and name not in FLAGS else {"long_name": long_name}
    if comment:
        out["comment"] = comment[0]
    if name in FLAGS:
        values, meanings = FLAGS[name]
        out.update(flag_values=np.array(values, dtype=np.int8), flag_meanings=meanings)
    if name in AXES:
        out["axis"] = AXES[name]
    return out


def setting_attrs(units: str, text: str, name: str) -> dict:
    """CF attributes of a swept setting's coordinate (a sweep axis, from
    its Spec): ``units``, ``long_name`` a short label (``text`` itself if
    at most :data:`LONG_NAME_MAX` characters, else its head before a
    parenthesis or colon if that is short enough and says something, else
    the setting's ``name``) and, where ``text`` was shortened, ``comment``
    = ``text``."""
    text = text or name
    out = {"units": units or "1", "long_name": text}
    if len(text) > LONG_NAME_MAX:
        head = text.split(" (")[0].split(":")[0].strip()
        out.update(long_name=head if 3 <= len(head) <= LONG_NAME_MAX else name, comment=text)
    return out


def dtype_of(name: str):
    """Storage type of an output variable: int8 for a flag, int32 for a
    count or cell index, float64 otherwise."""
    return np.int8 if name in FLAGS else np.int32 if name in COUNTS else np.float64


def split_results(values: dict, kind: str) -> tuple[dict, dict]:
    """(results, attributes) of a computation's scalars ``values``: the
    :data:`RESULTS` of ``kind`` (as the numbers they are) and the rest
    (settings and the record), less :data:`NOT_RESULTS`."""
    names = RESULTS[kind]
    res = {k: v for k, v in values.items() if k in names}
    rest = {k: v for k, v in values.items() if k not in names and k not in NOT_RESULTS}
    return res, rest


def scalar_vars(results: dict, kind: str) -> dict:
    """0-d Dataset variables ``{name: ((), value, attrs)}`` of ``results``
    (values stored as :func:`dtype_of`, attributes from :data:`VAR_ATTRS`)."""
    return {k: ((), np.asarray(v, dtype=dtype_of(k)), var_attrs(k, kind)) for k, v in results.items()}


def result(ds: xr.Dataset, name: str, default=None):
    """A scalar result of a file: its 0-d variable ``name`` (the CF
    encoding of results), else the global attribute of that name (files
    written before results were variables), else ``default``."""
    if name in ds.variables and ds[name].ndim == 0:
        return ds[name].item()
    return ds.attrs.get(name, default)


def scalars(ds: xr.Dataset) -> dict:
    """Every scalar of a file as one dict: the global attributes (settings,
    the record) and the 0-d variables (results, as Python numbers)."""
    out = dict(ds.attrs)
    out.update({k: ds[k].item() for k in ds.variables if ds[k].ndim == 0})
    return out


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
    for name, var in ds.variables.items():
        if name in ds.coords or name in ds.dims:      # beside the variable's own encoding (storage, chunks)
            var.encoding = {**var.encoding, "_FillValue": None}
        var.attrs = {k: nc_attr(v) for k, v in var.attrs.items()}
    try:
        with atomic(path) as tmp:
            ds.to_netcdf(tmp, format="NETCDF4", engine="netcdf4")
    except (OSError, RuntimeError) as e:      # netCDF reports I/O failures as RuntimeError
        raise OutputError(f"output = {path!r} could not be written: {' '.join(str(e).split())}") from None
    return path


def check_writable(path: str, ending: str = ".nc", probe: bool = True) -> str | None:
    """A one-line message if ``path`` cannot be written, else None
    (``ending``: what the message says the file name ends in). With
    ``probe`` a real block is written beside ``path`` and removed
    (:func:`meso_ddt.ioerrors.probe`), so a full disk or a directory the
    OS refuses (``/proc``) is found before any work."""
    d = os.path.dirname(os.path.abspath(path)) or "."
    if os.path.isdir(path):
        return f"output = {path!r} is a directory: must be a file path ending in {ending}"
    if not os.path.isdir(d):
        return f"output = {path!r}: directory {d!r} does not exist"
    if not os.access(d, os.W_OK):
        return f"output = {path!r}: directory {d!r} is not writable"
    if os.path.exists(path) and not os.path.isfile(path):
        return f"output = {path!r} exists and is not a regular file: must be a file path ending in {ending}"
    if os.path.exists(path) and not os.access(path, os.W_OK):
        return f"output = {path!r} exists and is not writable"
    if probe:
        from .ioerrors import probe as write_probe
        msg = write_probe(path)
        if msg:
            return f"{msg} (found before the run: nothing was computed)"
    return None
