"""Sweeps of transient tube runs (README, Transient studies; docs/output.md): the same sweep
file format as the steady sweeps, with a ``base`` run configuration::

    title = "Pop plot of the reference tube"
    base = "tube_threshold.toml"      # a run configuration (relative to this
                                      # file), or an inline table [base.piston] ...
    [solver]                          # all optional
    threshold = false                 # true: each point is the tube threshold
    lo = 80.0                         #   its bracket (m/s; default 0.8x/1.2x
    hi = 95.0                         #   the steady threshold) and tolerance
    tol = 0.05
    x_min = 1.0e-4                    # ignition counts beyond (m; default spheres.x_face)
    [[sweep]]
    name = "pop"
    values."piston.u_p" = { linspace = [80, 200, 13] }   # any section.key
    [sweep.set]                       # fixed changes for this sweep
    "piston.accel" = 5.0e6

Every point must be a valid run configuration: all are checked before
anything runs. Per point: ``ignited``, the first ignition beyond
``x_face`` (``ignition_time``, ``ignition_distance``, ``ignition_x0``,
``ignition_zone``, ``u_piston_at_ignition``, ``D_local_over_D_steady``),
``t_steady``, the peak centre ``T_hat`` per zone of the hot spots that did
not ignite, ``wall_time``, ``compile_time``; with ``threshold = true`` also
``u_p_threshold``, ``u_p_lo``, ``u_p_hi``, ``n_runs`` (serial bisection on
the point's worker).
"""
from __future__ import annotations

import copy
import itertools
import os

from .. import tomlio
from ..output import setting_attrs
from ..params import param_spec
from ..spec import ParameterError, Spec, check_table, is_number
from .sweeps import SweepConfig, SweepSpec, axis_values, run_options

# the keys of a transient sweep file (a base run configuration, the tube
# threshold's [solver]); a steady sweep's are STEADY_* (meso_ddt.studies.config)
TUBE_TOP_KEYS = ("title", "description", "base", "solver", "sweep", "retry_failed", "checkpoint_interval")
TUBE_SWEEP_KEYS = ("name", "label", "values", "set")
TUBE_SOLVER_SPECS = {
    "threshold": Spec(long_name="each point is the tube threshold", kind="bool", default=False),
    "lo": Spec("m s-1", "threshold bracket: does not ignite", 0.0, optional=True, default=None),
    "hi": Spec("m s-1", "threshold bracket: ignites", 0.0, optional=True, default=None),
    "tol": Spec("m s-1", "threshold bracket width", 0.0, default=0.05),
    "x_min": Spec("m", "ignition counts beyond", 0.0, lo_open=False, optional=True, default=None),
}


def flatten(table, prefix="") -> dict:
    """{"section.key": value} of a nested table; a list or a
    {linspace/geomspace = ...} table is a value."""
    out = {}
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, dict) and not ({"linspace", "geomspace"} & set(v)):
            out.update(flatten(v, f"{name}."))
        else:
            out[name] = v
    return out


def key_spec(key: str):
    """(Spec, dimension name) of a ``section.key`` of a run configuration,
    or None if there is no such key."""
    from ..transient.config import SCHEMA
    if "." not in key:
        return None
    section, name = key.split(".", 1)
    if section == "params":
        sp = param_spec(name)
    else:
        sp = SCHEMA.get(section, {}).get(name)
    return None if sp is None else (sp, name)


# the ramp takes one of the two: a point's value replaces the base's other
RAMP_KEYS = {"piston.accel": "t_ramp", "piston.t_ramp": "accel"}


def set_key(data: dict, key: str, value) -> None:
    section, name = key.split(".", 1)
    data.setdefault(section, {})[name] = value
    if key in RAMP_KEYS:
        data[section].pop(RAMP_KEYS[key], None)


def _base(doc, path, errors):
    raw = doc.get("base")
    base_dir = os.path.dirname(os.path.abspath(path)) if path else None   # of a relative piston.table
    if isinstance(raw, str):
        where = os.path.join(os.path.dirname(os.path.abspath(path)) if path else os.getcwd(), raw)
        base_dir = os.path.dirname(os.path.abspath(where))
        try:
            raw, _ = tomlio.read(where, "base")
        except ParameterError as e:
            errors.extend(e.errors)
            return None
    if not isinstance(raw, dict):
        errors.append(f"base = {raw!r} is not allowed: must be a run configuration file or table")
        return None
    from ..transient.config import config_from_dict
    try:
        return tomlio.loads(config_from_dict(raw, base_dir=base_dir).to_toml())
    except ParameterError as e:
        errors.extend(f"base: {m}" for m in e.errors)
        return None


def _sweep(i, s, names, errors):
    where = f"[[sweep]] #{i + 1}"
    if not isinstance(s, dict):
        errors.append(f"{where} is not a table")
        return None
    for k in s:
        if k not in TUBE_SWEEP_KEYS:
            errors.append(f"{where}: unknown key {k!r}: allowed are {', '.join(TUBE_SWEEP_KEYS)}")
    name = s.get("name", f"sweep{i + 1}")
    if not (isinstance(name, str) and name.isidentifier()):
        errors.append(f"{where}: name = {name!r} is not allowed: must be a letter, then letters, digits, '_'")
        return None
    where = f"sweep {name!r}"
    if name in names:
        errors.append(f"{where}: the name is used twice: sweep names must be unique")
        return None
    names.add(name)
    fixed = flatten(s.get("set", {})) if isinstance(s.get("set", {}), dict) else {}
    values = flatten(s.get("values", {})) if isinstance(s.get("values"), dict) else {}
    if not values:
        errors.append(f"{where}: no values: give values.\"section.key\" = [...] for one or more keys")
        return None
    axes, dims, attrs = {}, [], {}
    for key in list(fixed) + list(values):
        if key_spec(key) is None:
            errors.append(f"{where}: {key!r} is not a key of a run configuration (section.key)")
    if set(RAMP_KEYS) <= set(fixed) | set(values):
        errors.append(f"{where}: piston.accel and piston.t_ramp are both set: the ramp takes one")
    for key, spec in values.items():
        ks = key_spec(key)
        if ks is None:
            continue
        sp, dim = ks
        if sp.kind not in ("float", "int"):
            errors.append(f"{where}: {key!r} is not numeric and cannot be swept")
            continue
        vals = axis_values(where, key, spec, errors)
        bad = [m for v in (vals if vals is not None else ()) if (m := sp.check(key, float(v)))]
        errors.extend(f"{where}: {m}" for m in bad[:3])
        if vals is not None and not bad:
            axes[key] = vals
            dims.append(dim if dim not in dims else key.replace(".", "_"))
            attrs[key] = {**setting_attrs(sp.units, sp.long_name, key), "config_key": key}
    if len(axes) != len(values):
        return None
    return SweepSpec(name, axes, fixed, str(s.get("label", "")), kind="transient", dims=tuple(dims),
                     axis_attrs=attrs)


def _check_points(base, sweeps, errors):
    """Every point must be a valid run configuration; the first five
    violations are reported."""
    from ..transient.config import config_from_dict
    perr = []
    for spec in sweeps:
        for idx in itertools.product(*(range(n) for n in spec.shape)):
            data = copy.deepcopy(base)
            for k, v in spec.point(idx).items():
                set_key(data, k, v)
            try:
                config_from_dict(data)
            except ParameterError as e:
                perr.extend(f"sweep {spec.name!r} point {spec.point(idx)}: {m}" for m in e.errors)
            if len(perr) >= 5:
                break
    errors.extend(perr[:5])


def parse_transient(doc: dict, path: str = "") -> SweepConfig:
    """Validate a transient sweep config; every problem at once."""
    errors: list[str] = []
    for k in doc:
        if k not in TUBE_TOP_KEYS:
            errors.append(f"unknown key {k!r} in a transient sweep config: allowed are {', '.join(TUBE_TOP_KEYS)}")
    base = _base(doc, path, errors)
    stable = doc.get("solver", {})
    if not isinstance(stable, dict):
        errors.append("[solver] must be a table")
        stable = {}
    solver = check_table("solver", TUBE_SOLVER_SPECS, stable, errors)
    if is_number(solver["lo"]) and is_number(solver["hi"]) and not solver["lo"] < solver["hi"]:
        errors.append(f"solver.lo = {solver['lo']!r} is not allowed: must be below solver.hi = {solver['hi']!r}")
    raw = doc.get("sweep")
    raw = [raw] if isinstance(raw, dict) else raw
    if not raw or not isinstance(raw, list):
        errors.append("the sweep config has no [[sweep]] tables: give at least one")
        raw = []
    names: set = set()
    sweeps = [sp for i, s in enumerate(raw) if (sp := _sweep(i, s, names, errors)) is not None]
    if not errors:
        _check_points(base, sweeps, errors)
    retry, ci = run_options(doc, errors)
    if errors:
        raise ParameterError(errors)
    title = str(doc.get("title", "meso_ddt transient sweep"))
    resolved = {"title": title, "retry_failed": retry, "checkpoint_interval": float(ci), "base": base,
                "solver": {k: v for k, v in solver.items() if v is not None},
                "sweep": [{"name": s.name, "label": s.label, "set": s.params,
                           "values": {k: [float(x) for x in v] for k, v in s.axes.items()}} for s in sweeps]}
    return SweepConfig(tuple(sweeps), solver, title, retry, float(ci), path, resolved, kind="transient",
                       base=base)
