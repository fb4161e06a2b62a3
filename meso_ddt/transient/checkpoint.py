"""Restart files of a transient run, in netCDF (never pickle: loading a
pickle runs code; a netCDF file is data).

A checkpoint holds, one netCDF group per solver object (the ``Bulk``, the
``Spheres``), every array and scalar attribute of that object, plus a
``loop`` group with the run loop's own state (next frame time, front
history, frames written, ignition record as JSON text). Restoring the
attributes into objects built afresh from the same config gives the exact
state, so a restarted run continues bit for bit. Files are written to a
temporary name and renamed, so a crash never leaves a half-written
checkpoint.

A restart file is an internal state dump, read only by ``meso-ddt run
--restart``: its global ``comment`` says so, and it follows no convention
(no CF ``Conventions``, no units): analyse the run's output file instead.
"""
from __future__ import annotations

import json
import os

import netCDF4
import numpy as np

from ..output import atomic

FORMAT_VERSION = 1
INTERNAL = ("internal state dump of a transient run, for meso-ddt run --restart only: not a CF file "
            "and not for analysis (the run's output file holds its results)")
_SCALARS = (bool, int, float, np.bool_, np.integer, np.floating)


def state_of(obj) -> dict:
    """Arrays and scalars among the attributes of ``obj`` (others skipped:
    they are rebuilt from the config)."""
    out = {}
    for k, v in vars(obj).items():
        if isinstance(v, np.ndarray) and v.dtype.kind in "fiub":
            out[k] = v
        elif isinstance(v, _SCALARS):
            out[k] = v
    return out


def restore(obj, state: dict) -> None:
    """Set the saved attributes on ``obj``; arrays are written in place
    (same shape and dtype as the fresh object's) so kernels keep their views."""
    for k, v in state.items():
        cur = getattr(obj, k, None)
        if isinstance(cur, np.ndarray):
            if cur.shape != v.shape:
                raise ValueError(f"checkpoint: {type(obj).__name__}.{k} has shape {v.shape}, "
                                 f"the run has {cur.shape}: not the same config")
            cur[...] = v
        elif isinstance(cur, bool):
            setattr(obj, k, bool(v))
        elif isinstance(cur, int):
            setattr(obj, k, int(v))
        elif isinstance(cur, float):
            setattr(obj, k, float(v))
        elif isinstance(v, np.ndarray):
            setattr(obj, k, v.copy())
        else:
            setattr(obj, k, v)


def _put(group, name, value):
    if isinstance(value, np.ndarray):
        dims = []
        for i, n in enumerate(value.shape):
            d = f"{name}_d{i}"
            group.createDimension(d, n)
            dims.append(d)
        dt = "u1" if value.dtype.kind == "b" else value.dtype.str.lstrip("<>=|")
        var = group.createVariable(name, dt, tuple(dims))
        var.setncattr("kind", "bool" if value.dtype.kind == "b" else "array")
        if value.ndim:
            var[...] = value.astype(np.uint8) if value.dtype.kind == "b" else value
        else:
            var.assignValue(value)
    else:
        kind = "bool" if isinstance(value, (bool, np.bool_)) else \
            "int" if isinstance(value, (int, np.integer)) else "float"
        group.setncattr(name, int(value) if kind != "float" else float(value))
        group.setncattr(f"{name}__kind", kind)


def _get_group(group) -> dict:
    out = {}
    for name, var in group.variables.items():
        a = var[...]
        a = np.array(a.data if np.ma.isMaskedArray(a) else a)
        out[name] = a.astype(bool) if var.getncattr("kind") == "bool" else a
    for name in group.ncattrs():
        if name.endswith("__kind"):
            continue
        kind = group.getncattr(f"{name}__kind") if f"{name}__kind" in group.ncattrs() else None
        v = group.getncattr(name)
        if kind == "bool":
            out[name] = bool(v)
        elif kind == "int":
            out[name] = int(v)
        elif kind == "float":
            out[name] = float(v)
    return out


def nbytes(objects: dict) -> int:
    """Bytes of the arrays a checkpoint of ``objects`` holds (about the
    file's size: what a write needs on disk)."""
    return sum(v.nbytes for obj in objects.values() if obj is not None
               for v in state_of(obj).values() if isinstance(v, np.ndarray))


def config_differences(old: dict, new: dict, prefix: str = "") -> list[str]:
    """``section.key: OLD -> NEW`` for every key whose value differs
    between two config dicts (TOML layout; a missing key shows as
    ``(unset)``), sorted."""
    out = []
    for k in sorted(set(old) | set(new), key=str):
        a, b = old.get(k, _UNSET), new.get(k, _UNSET)
        name = f"{prefix}{k}"
        if isinstance(a, dict) or isinstance(b, dict):      # a table, or a table on one side only
            out += config_differences(a if isinstance(a, dict) else {}, b if isinstance(b, dict) else {},
                                      name + ".")
        elif a != b:
            out.append(f"{name}: {_shown(a)} -> {_shown(b)}")
    return out


_UNSET = object()


def _shown(v) -> str:
    return "(unset)" if v is _UNSET else repr(v)


def save(path: str, objects: dict, loop: dict, config_toml: str) -> str:
    """Write a checkpoint: ``objects`` {group name: solver object}, ``loop``
    {name: scalar, array or JSON-able value}."""
    with atomic(path) as tmp:
        with netCDF4.Dataset(tmp, "w", format="NETCDF4") as nc:
            nc.setncattr("title", "meso_ddt transient restart file")
            nc.setncattr("comment", INTERNAL)
            nc.setncattr("format_version", FORMAT_VERSION)
            nc.setncattr("config", config_toml)
            for gname, obj in objects.items():
                if obj is None:
                    continue
                g = nc.createGroup(gname)
                for k, v in state_of(obj).items():
                    _put(g, k, v)
            g = nc.createGroup("loop")
            for k, v in loop.items():
                if isinstance(v, (np.ndarray, list, tuple)) and not isinstance(v, str) and \
                        np.asarray(v).dtype.kind in "fiub":
                    _put(g, k, np.asarray(v))
                elif isinstance(v, _SCALARS):
                    _put(g, k, v)
                else:
                    g.setncattr(k, json.dumps(v))
                    g.setncattr(f"{k}__kind", "json")
    return path


def load(path: str) -> tuple[dict, dict, str]:
    """Read a checkpoint: ({group: state dict}, loop dict, config TOML text)."""
    with netCDF4.Dataset(path, "r") as nc:
        if "format_version" not in nc.ncattrs() or "loop" not in nc.groups:
            raise ValueError(f"{path!r} is not a meso_ddt restart file")
        groups = {name: _get_group(g) for name, g in nc.groups.items() if name != "loop"}
        lg = nc.groups["loop"]
        loop = _get_group(lg)
        for name in lg.ncattrs():
            if name.endswith("__kind") and lg.getncattr(name) == "json":
                key = name[: -len("__kind")]
                loop[key] = json.loads(lg.getncattr(key))
        return groups, loop, str(nc.getncattr("config"))


# the keys a restart may change: how far the resumed run goes
CONTINUATION_KEYS = (("run", "t_end"), ("run", "front_fraction"))


def read_restart(path, cfg, output):
    """Checkpoint state for ``cfg``; refuses a file of another config."""
    import tomllib
    from ..spec import ParameterError
    from .config import config_from_dict
    from .zones import IgnitionLog
    if not os.path.isfile(path):
        raise ParameterError([f"restart = {str(path)!r}: file not found"])
    try:
        groups, loop, toml_text = load(path)
    except (OSError, ValueError) as e:
        raise ParameterError([f"restart = {str(path)!r}: {e}"]) from None
    msg = IgnitionLog.restart_problem(loop)
    if msg is None and not {"next_profile", "profiles_written"} <= set(loop):
        msg = "it has no profile cadence (next_profile, profiles_written): written by an older meso_ddt"
    if msg:
        raise ParameterError([f"restart = {str(path)!r}: {msg}"])
    try:        # the old file's config with today's defaults filled in (a section added since)
        old = tomllib.loads(config_from_dict(tomllib.loads(toml_text)).to_toml())
    except (ParameterError, tomllib.TOMLDecodeError):
        old = tomllib.loads(toml_text)
    new = tomllib.loads(cfg.to_toml())
    for s_, k in CONTINUATION_KEYS:
        for d in (old, new):
            d.get(s_, {}).pop(k, None)
    if old != new:
        raise ParameterError([f"restart = {str(path)!r} was written by another configuration "
                              f"(only run.t_end and run.front_fraction may change on restart); "
                              f"differing keys (restart file -> now): "
                              + "; ".join(config_differences(old, new))])
    if output is None or not os.path.isfile(output):
        raise ParameterError([f"output = {output!r}: a restart appends to the output file of the "
                              f"interrupted run, which must exist"])
    return groups, loop
