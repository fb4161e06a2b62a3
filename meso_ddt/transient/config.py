"""Run configuration of the transient tube solver (TOML schema).

Sections (SI units)::

    [params]   any field of meso_ddt.params.Params (solid must be "murnaghan",
               the default here)
    [piston]   u_p (m/s, required), drive ("impulsive" | "ramp" |
               "steady-history", default "ramp"), t_ramp (s, default 2e-6)
    [grid]     length (m, default 0.02), dx (m, default 1e-5)
    [run]      t_end (s, optional), front_fraction (default 0.75; stop when the
               compaction front reaches this fraction of the bed), cfl (0.8),
               order (1 | 2, default 2), limiter ("minmod" | "vanleer" | "mc" |
               "superbee", default "vanleer"), equilibrium_phi_tilde (true:
               phi_tilde = max(phi_tilde, f(phi)); false: Eq. 3 with finite
               params.mu_tilde), compaction (true; false freezes phi)
    [spheres]  every cell's hot-spot sphere (issue 4): enabled (true), N (100
               radial cells), inert (false), substeps (hydro steps per sphere
               step, 20), skip (true: skip cells until their dissipation
               exceeds skip_energy, 1e-3 J/kg), T_cut (1500 K), stop ("any" |
               "beyond-face" (default) | "never": stop the run at the first
               ignition, at the first beyond x_face, or never), x_face (m,
               default 4 R: ignition this close to the piston is face
               ignition; 0: no face layer), steady_tol (1e-3: beyond
               x_face, a hot spot is the steady wave's if the local wave
               speed stayed within this relative tolerance of the steady D
               from the front's arrival (its foot) to its peak or
               ignition, else start-up, meso_ddt.transient.zones),
               x_startup (m, none by default: if set, zones by initial
               distance instead), newton_tol (1e-10)
    [output]   frame_every (s, default 1e-6), cell_stride (default 1; also the
               stride of the T_hat/lam_hat profiles), profiles (true: write
               T_hat(time, cell, r) and lam_hat), checkpoint_every (s of
               simulated time between restart files OUTPUT.restart.nc; none
               by default)

:func:`load_config` reads a file, applies ``--set section.key=value``
overrides and validates everything at once: a :class:`ParameterError`
carries one one-line message per violation (parameter, value, allowed range).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field

from .. import plugins
from ..params import ParameterError, Params, check_value, param_spec, unknown_message

# name: (default, kind, lo, hi, lo_open, hi_open, choices, units)
#   kind: "float", "int", "bool", "choice"; default REQUIRED means required
REQUIRED = object()
SCHEMA = {
    "piston": {
        "u_p": (REQUIRED, "float", 0.0, None, True, True, None, "m/s"),
        "drive": ("ramp", "choice", None, None, True, True, ("impulsive", "ramp", "steady-history"), ""),
        "t_ramp": (2e-6, "float", 0.0, None, True, True, None, "s"),
    },
    "grid": {
        "length": (0.02, "float", 0.0, 10.0, True, False, None, "m"),
        "dx": (1e-5, "float", 0.0, None, True, True, None, "m"),
    },
    "run": {
        "t_end": (None, "float", 0.0, None, True, True, None, "s"),
        "front_fraction": (0.75, "float", 0.0, 1.0, True, False, None, ""),
        "cfl": (0.8, "float", 0.0, 1.0, True, False, None, ""),
        "order": (2, "int", 1, 2, False, False, None, ""),
        "limiter": ("vanleer", "choice", None, None, True, True, ("minmod", "vanleer", "mc", "superbee"), ""),
        "equilibrium_phi_tilde": (True, "bool", None, None, True, True, None, ""),
        "compaction": (True, "bool", None, None, True, True, None, ""),
    },
    "spheres": {
        "enabled": (True, "bool", None, None, True, True, None, ""),
        "N": (100, "int", 2, 10000, False, False, None, ""),
        "inert": (False, "bool", None, None, True, True, None, ""),
        "substeps": (20, "int", 1, 1000, False, False, None, ""),
        "skip": (True, "bool", None, None, True, True, None, ""),
        "skip_energy": (1e-3, "float", 0.0, None, True, True, None, "J/kg"),
        "T_cut": (1500.0, "float", 0.0, None, True, True, None, "K"),
        "stop": ("beyond-face", "choice", None, None, True, True, ("any", "beyond-face", "never"), ""),
        "x_face": (None, "float", 0.0, None, False, True, None, "m"),
        "x_startup": (None, "float", 0.0, None, False, True, None, "m"),
        "steady_tol": (1e-3, "float", 0.0, 1.0, False, False, None, ""),
        "newton_tol": (1e-10, "float", 0.0, 1e-3, True, False, None, ""),
    },
    "output": {
        "frame_every": (1e-6, "float", 0.0, None, True, True, None, "s"),
        "cell_stride": (1, "int", 1, None, False, True, None, ""),
        "profiles": (True, "bool", None, None, True, True, None, ""),
        "checkpoint_every": (None, "float", 0.0, None, True, True, None, "s"),
    },
}
MAX_CELLS = 10_000_000


@dataclass(frozen=True)
class RunConfig:
    """A validated run configuration (SI units); ``data`` is the resolved
    TOML-able dict (all sections, defaults filled in)."""

    params: Params
    u_p: float
    drive: str
    t_ramp: float
    length: float
    dx: float
    t_end: float | None
    front_fraction: float
    cfl: float
    order: int
    limiter: str
    equilibrium_phi_tilde: bool
    compaction: bool
    frame_every: float
    cell_stride: int
    spheres: dict = field(default_factory=dict)
    profiles: bool = True
    checkpoint_every: float | None = None
    data: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n_cells(self) -> int:
        return int(round(self.length / self.dx))

    def to_toml(self) -> str:
        import tomli_w
        return tomli_w.dumps(_toml_clean(self.data))


def _toml_clean(d):
    if isinstance(d, dict):
        return {k: _toml_clean(v) for k, v in d.items() if v is not None}
    return d


def _range_text(lo, hi, lo_open, hi_open, choices, units):
    u = f" {units}" if units else ""
    if choices:
        return "one of " + ", ".join(repr(c) for c in choices)
    if lo is not None and hi is not None:
        return ("(" if lo_open else "[") + f"{lo:g}, {hi:g}" + (")" if hi_open else "]") + u
    if lo is not None:
        return (">" if lo_open else ">=") + f" {lo:g}{u}"
    return "a finite number"


def _check(section, name, value, spec):
    default, kind, lo, hi, lo_open, hi_open, choices, units = spec
    key = f"{section}.{name}"
    rng = _range_text(lo, hi, lo_open, hi_open, choices, units)
    if kind == "choice":
        if value not in choices:
            return f"{key} = {value!r} is not allowed: must be {rng}"
        return None
    if kind == "bool":
        if not isinstance(value, bool):
            return f"{key} = {value!r} is not allowed: must be true or false"
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return f"{key} = {value!r} is not a finite number: must be {rng}"
    if kind == "int" and int(value) != value:
        return f"{key} = {value!r} is not an integer: must be an integer in {rng}"
    bad = (lo is not None and (value < lo or (lo_open and value == lo))) or \
          (hi is not None and (value > hi or (hi_open and value == hi)))
    if bad:
        return f"{key} = {value!r} is out of range: must be {rng}"
    return None


def parse_override(text: str):
    """``section.key=value`` -> (section, key, typed value). Values are read
    as TOML (numbers, true/false, quoted strings); anything else is a string."""
    if "=" not in text or "." not in text.split("=", 1)[0]:
        raise ParameterError([f"--set {text!r} is not of the form section.key=value"])
    lhs, raw = (s.strip() for s in text.split("=", 1))
    section, key = lhs.split(".", 1)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return section, key, value


def config_from_dict(d: dict, overrides=()) -> RunConfig:
    """Validate a config dict (as read from TOML) plus overrides; raises
    :class:`ParameterError` listing every violation."""
    errors = []
    data = {s: dict(v) if isinstance(v, dict) else v for s, v in (d or {}).items()}
    for text in overrides or ():
        try:
            section, key, value = parse_override(text)
        except ParameterError as e:
            errors.extend(e.errors)
            continue
        data.setdefault(section, {})
        if isinstance(data[section], dict):
            data[section][key] = value
    allowed = ("params",) + tuple(SCHEMA)
    for s in data:
        if s not in allowed:
            errors.append(f"unknown section [{s}]: allowed sections are {', '.join(allowed)}")
        elif not isinstance(data[s], dict):
            errors.append(f"[{s}] must be a table of key = value")
    resolved = {}
    for section, spec in SCHEMA.items():
        given = data.get(section, {}) if isinstance(data.get(section, {}), dict) else {}
        out = {}
        for k in given:
            if k not in spec:
                errors.append(f"unknown key {section}.{k}: allowed keys are {', '.join(spec)}")
        for name, sp in spec.items():
            if name in given:
                v = given[name]
                msg = _check(section, name, v, sp)
                if msg:
                    errors.append(msg)
                out[name] = v
            elif sp[0] is REQUIRED:
                errors.append(f"{section}.{name} is missing: must be "
                              f"{_range_text(*sp[2:])}")
                out[name] = None
            else:
                out[name] = sp[0]
        resolved[section] = out
    # params
    praw = data.get("params", {}) if isinstance(data.get("params", {}), dict) else {}
    pvals = {"solid": "murnaghan"}
    for k, v in praw.items():
        if param_spec(k) is None:
            errors.append("[params] " + unknown_message(k))
            continue
        msg = check_value(k, v)
        if msg:
            errors.append("params." + msg)
        pvals[k] = v
    solid = pvals.get("solid")
    if isinstance(solid, str) and solid in plugins.names("solid") and not plugins.get("solid", solid).compressible:
        errors.append(f"params.solid = {solid!r} is not allowed: the transient solver needs a "
                      f"compressible solid (one with a sound speed), e.g. 'murnaghan'")
    params = None
    if not errors:
        try:
            params = Params(**pvals)
        except ParameterError as e:
            errors.extend("params." + m for m in e.errors)
    # cross checks
    g = resolved["grid"]
    ok = lambda sec, key: _check(sec, key, resolved[sec][key], SCHEMA[sec][key]) is None \
        and resolved[sec][key] is not None
    if ok("grid", "length") and ok("grid", "dx"):      # consistency, whatever else is wrong
        n = g["length"] / g["dx"]
        if n < 4:
            errors.append(f"grid.dx = {g['dx']!r} is out of range: must be <= length/4 = {g['length'] / 4:g} m")
        elif n > MAX_CELLS:
            errors.append(f"grid.dx = {g['dx']!r} is out of range: must be >= length/{MAX_CELLS} = "
                          f"{g['length'] / MAX_CELLS:g} m")
        elif ok("output", "cell_stride") and resolved["output"]["cell_stride"] > round(n):
            errors.append(f"output.cell_stride = {resolved['output']['cell_stride']!r} is out of range: "
                          f"must be <= the number of cells, {round(n)}")
    if errors:
        raise ParameterError(errors)
    resolved = {"params": {k: v for k, v in params.as_dict().items() if v is not None}, **resolved}
    r, pi, o = resolved["run"], resolved["piston"], resolved["output"]
    return RunConfig(params=params, u_p=float(pi["u_p"]), drive=pi["drive"], t_ramp=float(pi["t_ramp"]),
                     length=float(g["length"]), dx=float(g["dx"]),
                     t_end=None if r["t_end"] is None else float(r["t_end"]),
                     front_fraction=float(r["front_fraction"]), cfl=float(r["cfl"]), order=int(r["order"]),
                     limiter=r["limiter"], equilibrium_phi_tilde=bool(r["equilibrium_phi_tilde"]),
                     compaction=bool(r["compaction"]), frame_every=float(o["frame_every"]),
                     cell_stride=int(o["cell_stride"]), spheres=dict(resolved["spheres"]),
                     profiles=bool(o["profiles"]),
                     checkpoint_every=None if o["checkpoint_every"] is None else float(o["checkpoint_every"]),
                     data=resolved)


def load_config(path, overrides=()) -> RunConfig:
    """Read a TOML run file and validate it (with ``--set`` overrides)."""
    try:
        with open(path, "rb") as fh:
            d = tomllib.load(fh)
    except FileNotFoundError:
        raise ParameterError([f"config = {str(path)!r}: file not found"]) from None
    except tomllib.TOMLDecodeError as e:
        raise ParameterError([f"config = {str(path)!r} is not valid TOML: {e}"]) from None
    return config_from_dict(d, overrides)
