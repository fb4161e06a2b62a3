"""Sweep configuration (TOML): parsing and validation of every key at once
(see :mod:`meso_ddt.studies` for the file format)."""
from __future__ import annotations

import itertools
import re

from .. import tomlio
from ..params import DEFAULT, ParameterError, check_value, param_spec, unknown_message
from ..spec import Spec, check_table, is_number, specs_of, unknown_name
from ..steady.problem import SteadyOptions
from .sweeps import SweepConfig, SweepSpec, axis_values, run_options
from .tubeconfig import parse_transient

# the keys of a steady sweep file ([solver]: the bisection's, besides the
# SteadyOptions fields); a transient sweep's are TUBE_* (meso_ddt.studies.tubeconfig)
STEADY_SOLVER_SPECS = {
    "N": Spec("1", "radial cells of the sphere", 2, None, False, kind="int", default=100),
    "tol": Spec("m s-1", "bisection tolerance", 0.0, default=0.01),
    "lo": Spec("m s-1", "bisection bracket: does not ignite", 0.0, default=1.0),
    "hi": Spec("m s-1", "bisection bracket: ignites (doubled up to 64x)", 0.0, default=1000.0),
    "u_p_ref": Spec("m s-1", "piston speed of the inert reference solve", 0.0, optional=True, default=85.6),
}
STEADY_SOLVER_DEFAULTS = {k: s.default for k, s in STEADY_SOLVER_SPECS.items()}
STEADY_TOP_KEYS = ("title", "description", "params", "solver", "sweep", "retry_failed",
            "checkpoint_interval")
STEADY_SWEEP_KEYS = ("name", "label", "values", "params")
_NAME_RE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def _check_params_table(where: str, table, errors: list) -> dict:
    if not isinstance(table, dict):
        errors.append(f"{where} = {table!r} is not a table of parameter = value")
        return {}
    out = {}
    for k, v in table.items():
        if param_spec(k) is None:
            errors.append(f"{where}: {unknown_message(k)}")
            continue
        if isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        msg = check_value(k, v)
        if msg:
            errors.append(f"{where}: {msg}")
            continue
        out[k] = v
    return out


def _solver_table(table, errors: list) -> dict:
    """[solver]: the sweep's own keys and any SteadyOptions field, checked
    by their Specs; keys not given keep STEADY_SOLVER_DEFAULTS (and the steady
    solver's defaults), so a point's settings name only what was set."""
    if not isinstance(table, dict):
        errors.append("[solver] must be a table")
        return dict(STEADY_SOLVER_DEFAULTS)
    given = dict(table)
    if given.get("u_p_ref") is False:       # no inert reference solve
        given["u_p_ref"] = None
    specs = {**STEADY_SOLVER_SPECS, **{k: s for k, s in specs_of(SteadyOptions).items() if k != "N"}}
    for k in given:
        if k not in specs:
            errors.append(f"solver.{k}: {unknown_name(k, specs, 'solver option')}")
    checked = check_table("solver", {k: s for k, s in specs.items() if k in given},
                          {k: v for k, v in given.items() if k in specs}, errors)
    return {**STEADY_SOLVER_DEFAULTS, **checked}


def parse_config(doc: dict, path: str = "") -> SweepConfig:
    """Validate a parsed sweep config; raise :class:`ParameterError` with
    one line per problem. A config with a ``base`` run configuration is a
    sweep of transient tube runs (:mod:`meso_ddt.studies.tubeconfig`)."""
    if "base" in doc:
        return parse_transient(doc, path)
    errors: list[str] = []
    for k in doc:
        if k not in STEADY_TOP_KEYS:
            errors.append(f"unknown key {k!r} in sweep config: allowed are {', '.join(STEADY_TOP_KEYS)}")
    base = _check_params_table("[params]", doc.get("params", {}), errors)

    solver = _solver_table(doc.get("solver", {}), errors)
    if is_number(solver["lo"]) and is_number(solver["hi"]) and not solver["lo"] < solver["hi"]:
        errors.append(f"[solver] bracket lo = {solver['lo']!r}, hi = {solver['hi']!r} is not "
                      f"allowed: need 0 < lo < hi (m/s)")

    raw = doc.get("sweep")
    if isinstance(raw, dict):
        raw = [raw]
    if not raw or not isinstance(raw, list):
        errors.append("the sweep config has no [[sweep]] tables: give at least one")
        raw = []
    sweeps, names = [], set()
    for i, s in enumerate(raw):
        where = f"[[sweep]] #{i + 1}"
        if not isinstance(s, dict):
            errors.append(f"{where} is not a table")
            continue
        for k in s:
            if k not in STEADY_SWEEP_KEYS:
                errors.append(f"{where}: unknown key {k!r}: allowed are {', '.join(STEADY_SWEEP_KEYS)}")
        name = s.get("name", f"sweep{i + 1}")
        if not (isinstance(name, str) and _NAME_RE.match(name)):
            errors.append(f"{where}: name = {name!r} is not allowed: must start with a letter and "
                          f"hold only letters, digits and '_'")
            continue
        where = f"sweep {name!r}"
        if name in names:
            errors.append(f"{where}: the name is used twice: sweep names must be unique")
            continue
        names.add(name)
        own = _check_params_table(f"{where} params", s.get("params", {}), errors)
        values = s.get("values")
        if not isinstance(values, dict) or not values:
            errors.append(f"{where}: no values: give values.<parameter> = [...] for one or more "
                          f"parameters")
            continue
        axes = {}
        for pname, spec in values.items():
            if param_spec(pname) is None:
                errors.append(f"{where}: {unknown_message(pname)}")
                continue
            if param_spec(pname).kind != "float":
                errors.append(f"{where}: parameter {pname!r} is not numeric and cannot be swept")
                continue
            if pname in own:
                errors.append(f"{where}: parameter {pname!r} is both swept and set in its params")
                continue
            vals = axis_values(where, pname, spec, errors)
            if vals is not None:
                axes[pname] = vals
        if len(axes) != len(values):
            continue
        spec = SweepSpec(name, axes, {**base, **own}, str(s.get("label", "")))
        sweeps.append(spec)
    # every point must make valid Params (out-of-range values are bad input,
    # not failed points); report the first few
    if not errors:
        perr = []
        for spec in sweeps:
            for name, vals in spec.axes.items():
                for v in vals:
                    msg = check_value(name, float(v))
                    if msg:
                        perr.append(f"sweep {spec.name!r}: {msg}")
            try:
                DEFAULT.replace(**spec.params)
            except ParameterError as e:
                perr.extend(f"sweep {spec.name!r}: {m}" for m in e.errors)
            if not perr:
                for idx in itertools.product(*(range(n) for n in spec.shape)):
                    try:
                        DEFAULT.replace(**spec.point(idx))
                    except ParameterError as e:
                        perr.extend(f"sweep {spec.name!r} point {spec.point(idx)}: {m}"
                                    for m in e.errors)
                    if len(perr) >= 5:
                        break
        errors.extend(perr[:5])
    retry, ci = run_options(doc, errors)
    title = doc.get("title", "meso_ddt ignition-threshold sweep")
    if errors:
        raise ParameterError(errors)
    resolved = {"title": str(title), "retry_failed": retry, "checkpoint_interval": float(ci),
                "params": base, "solver": {k: v for k, v in solver.items() if v is not None},
                "sweep": [{"name": s.name, "label": s.label, "params": s.params,
                           "values": {k: [float(x) for x in v] for k, v in s.axes.items()}}
                          for s in sweeps]}
    return SweepConfig(tuple(sweeps), solver, str(title), retry, float(ci), path, resolved)


def load_config(path: str) -> SweepConfig:
    """Read and validate a sweep config file; errors name their line."""
    return tomlio.load_checked(path, lambda doc: parse_config(doc, str(path)))
