"""Run configuration of the transient tube solver (TOML schema).

Sections (SI units)::

    [params]   any field of meso_ddt.params.Params (solid must be "murnaghan",
               the default here)
    [piston]   u_p (m/s, required except for the table drive), drive
               ("impulsive" | "ramp" | "steady-history" | "table", default
               "ramp"), t_ramp (s, default 2e-6: the ramp's time) or accel
               (m s-2: the ramp's acceleration, t_ramp = u_p/accel; give
               one, not both, and only with drive = "ramp"), table (the
               table drive's file: a two-column CSV of time (s) and speed
               (m/s), read by meso_ddt.transient.drives.read_table, a path
               relative to the run file's directory, or to the current
               directory for a config dict; interpolated linearly; its last
               speed is the run's u_p, so u_p may be left out and, if
               given, must equal it; only with drive = "table")
    [grid]     length (m, default 0.02), dx (m, default 1e-5)
    [run]      t_end (s, optional), front_fraction (default 0.75; stop when the
               compaction front reaches this fraction of the bed), cfl (0.8),
               order (1 | 2, default 2), limiter ("minmod" | "vanleer" | "mc" |
               "superbee", default "vanleer"), equilibrium_phi_tilde (true:
               phi_tilde = max(phi_tilde, f(phi)); false: Eq. 3 with finite
               params.mu_tilde), compaction (true; false freezes phi), scheme
               ("implicit", the default: TR-BDF2 with the compaction
               relaxation in the same Newton solve and adaptive large steps,
               meso_ddt.transient.implicit; "explicit": MUSCL-Hancock with
               Strang-split compaction at the CFL step,
               meso_ddt.transient.stepper, the reference)
    [implicit] the implicit scheme's step control (used with scheme =
               "implicit"): rtol_w (3e-3: Eq. 5 integral per step, relative
               to h times the largest rate so far), atol_phi (3e-7: phi per
               step), h_max (1e-6 s), t_grow (1e-6 s) and grow_multiple (20:
               the step cap grows linearly from one CFL step at t = 0 to
               grow_multiple CFL steps at t_grow), cfl_max (none: a cap in
               CFL steps), tol_u (1e-5 m/s) and tol_phi (1e-9: Newton
               residuals), max_it (8 Newton increments per stage), eps_E
               (1e-3: a step is rejected if it creates more energy than this
               fraction of what it dissipates and exchanges), w_floor (1e3
               W/kg: floor of the Eq. 5 rate scale)
    [spheres]  every cell's hot-spot sphere: enabled (true), N (100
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
               distance instead), newton_tol (1e-10), rate ("single"
               (default): every active sphere steps with every bulk step;
               "multi": each at its own pace, over one or several bulk
               steps, meso_ddt.transient.multirate) with rate_rtol (1e-4)
               and rate_atol (0.05 K: the tolerances of the sphere step's
               error estimate), rate_dT (2 K: received centre heating that
               forces a step), rate_react (0.05: the largest step as a
               fraction of the adiabatic induction time T^2/(T_a qc k)) and
               rate_max_lag (64 bulk steps at most)
    [output]   frame_every (s, default 2e-7: the cadence of the scalar and
               per-cell fields, on ``t_frame``), profile_every (s, default 1e-6:
               the cadence of the radial profiles T_hat, lam_hat, on
               ``t_profile``; they are written with the first frame and the
               first frame at or after each multiple, so a profile_every
               below frame_every gives them every frame), cell_stride
               (default 1; also the stride of the profiles), profiles (true:
               write T_hat(t_profile, cell, r) and lam_hat),
               checkpoint_every (s of simulated time between restart files
               OUTPUT.restart.nc; none by default)

:func:`load_config` reads a file, applies ``--set section.key=value``
overrides and validates everything at once: a :class:`ParameterError`
carries one one-line message per violation (parameter, value, allowed range).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from dataclasses import field as dc_field

from .. import plugins, tomlio
from ..classes import is_polydisperse
from ..params import Params, check_value, param_spec, unknown_message
from ..spec import ParameterError, Spec, check_table, field, specs_of
from .drives import DRIVES as DRIVE_CODES
from .drives import read_table, table_path
from .muscl import LIMITERS as LIMITER_CODES
from .schemes import SCHEMES as SCHEME_CLASSES

DRIVES = tuple(DRIVE_CODES)
LIMITERS = tuple(LIMITER_CODES)
STOPS = ("any", "beyond-face", "never")
RATES = ("single", "multi")
SCHEMES = tuple(SCHEME_CLASSES)


def _flag(long_name, default):
    return field(Spec(long_name=long_name, kind="bool", default=default))


@dataclass(frozen=True)
class Piston:
    """[piston]: the drive u_p(t) (meso_ddt.transient.boundaries)."""
    u_p: float = field(Spec("m s-1", "piston speed", 0.0, optional=True, default=None))   # required
    # unless drive = "table" (config_from_dict)
    drive: str = field(Spec(long_name="piston drive", kind="choice", choices=DRIVES, default="ramp"))
    t_ramp: float = field(Spec("s", "ramp time of the ramp drive", 0.0, default=2e-6))
    accel: float = field(Spec("m s-2", "acceleration of the ramp drive (instead of t_ramp)", 0.0,
                              optional=True, default=None))
    table: str = field(Spec(long_name="piston-velocity history file of the table drive (CSV: time s, "
                            "speed m/s)", kind="str", optional=True, default=None))


@dataclass(frozen=True)
class Grid:
    """[grid]: the tube and its cells."""
    length: float = field(Spec("m", "bed length", 0.0, 10.0, hi_open=False, default=0.02))
    dx: float = field(Spec("m", "cell size", 0.0, default=1e-5))


@dataclass(frozen=True)
class RunOptions:
    """[run]: stop time and scheme."""
    t_end: float = field(Spec("s", "stop time", 0.0, optional=True, default=None))
    front_fraction: float = field(Spec("1", "stop when the front reaches this fraction of the bed",
                                       0.0, 1.0, hi_open=False, default=0.75))
    cfl: float = field(Spec("1", "CFL number", 0.0, 1.0, hi_open=False, default=0.8))
    order: int = field(Spec("1", "spatial order", 1, 2, False, False, kind="int", default=2))
    limiter: str = field(Spec(long_name="slope limiter", kind="choice", choices=LIMITERS, default="vanleer"))
    equilibrium_phi_tilde: bool = _flag("phi_tilde = max(phi_tilde, f(phi))", True)
    compaction: bool = _flag("compaction on (false freezes phi)", True)
    scheme: str = field(Spec(long_name="time integration of the bulk", kind="choice", choices=SCHEMES,
                             default="implicit"))


@dataclass(frozen=True)
class Implicit:
    """[implicit]: step control of the implicit scheme (meso_ddt.transient.implicit); the
    defaults here are the scheme's."""
    rtol_w: float = field(Spec("1", "Eq. 5 integral error per step, relative to h w_ref", 0.0,
                               default=3e-3))
    atol_phi: float = field(Spec("1", "phi error per step", 0.0, 0.1, default=3e-7))
    h_max: float = field(Spec("s", "largest step", 0.0, default=1e-6))
    t_grow: float = field(Spec("s", "start-up time over which the step cap grows", 0.0, lo_open=False,
                               default=1e-6))
    grow_multiple: float = field(Spec("1", "step cap at t_grow, in CFL steps", 1.0, lo_open=False,
                                      default=20.0))
    cfl_max: float = field(Spec("1", "step cap in CFL steps (none: no cap)", 0.0, optional=True,
                                default=None))
    tol_u: float = field(Spec("m s-1", "Newton residual of u and Z V", 0.0, default=1e-5))
    tol_phi: float = field(Spec("1", "Newton residual of phi and phi_tilde", 0.0, 1e-3, hi_open=False,
                                default=1e-9))
    max_it: int = field(Spec("1", "Newton increments per stage", 1, 100, False, False, kind="int",
                             default=8))
    eps_E: float = field(Spec("1", "energy created by a step, relative to the energy it dissipates and "
                              "exchanges, that rejects it", 0.0, default=1e-3))
    w_floor: float = field(Spec("W kg-1", "floor of the Eq. 5 rate scale w_ref", 0.0, default=1e3))


@dataclass(frozen=True)
class Spheres:
    """[spheres]: every cell's hot-spot sphere and the ignition test."""
    enabled: bool = _flag("hot-spot spheres on", True)
    N: int = field(Spec("1", "radial cells of a sphere", 2, 10000, False, False, kind="int", default=100))
    inert: bool = _flag("no reaction in the spheres", False)
    substeps: int = field(Spec("1", "hydro steps per sphere step", 1, 1000, False, False, kind="int",
                               default=20))
    skip: bool = _flag("skip cells below skip_energy", True)
    skip_energy: float = field(Spec("J kg-1", "dissipated energy that wakes a sphere", 0.0, default=1e-3))
    T_cut: float = field(Spec("K", "ignition temperature cut-off", 0.0, default=1500.0))
    stop: str = field(Spec(long_name="stop at ignition", kind="choice", choices=STOPS, default="beyond-face"))
    x_face: float = field(Spec("m", "face-ignition distance", 0.0, lo_open=False, optional=True, default=None))
    x_startup: float = field(Spec("m", "start-up length", 0.0, lo_open=False, optional=True, default=None))
    steady_tol: float = field(Spec("1", "relative tolerance of a steady wave speed", 0.0, 1.0, False, False,
                                   default=1e-3))
    newton_tol: float = field(Spec("1", "sphere Newton tolerance", 0.0, 1e-3, hi_open=False, default=1e-10))
    rate: str = field(Spec(long_name="sphere stepping", kind="choice", choices=RATES, default="single"))
    rate_rtol: float = field(Spec("1", "multirate error estimate: relative tolerance", 0.0, 0.1, hi_open=False,
                                  default=1e-4))
    rate_atol: float = field(Spec("K", "multirate error estimate: absolute tolerance", 0.0, 100.0,
                                  hi_open=False, default=0.05))
    rate_dT: float = field(Spec("K", "multirate: received centre heating that forces a sphere step", 0.0,
                                default=2.0))
    rate_react: float = field(Spec("1", "multirate: largest sphere step / adiabatic induction time", 0.0, 1.0,
                                   hi_open=False, default=0.05))
    rate_max_lag: int = field(Spec("1", "multirate: most bulk steps per sphere step", 1, 4096, False, False,
                                   kind="int", default=64))


@dataclass(frozen=True)
class Output:
    """[output]: frames and restart files."""
    frame_every: float = field(Spec("s", "time between frames", 0.0, default=2e-7))
    profile_every: float = field(Spec("s", "time between frames of the radial profiles", 0.0, default=1e-6))
    cell_stride: int = field(Spec("1", "cells between written cells", 1, None, False, kind="int", default=1))
    profiles: bool = _flag("write T_hat(t_profile, cell, r) and lam_hat", True)
    checkpoint_every: float = field(Spec("s", "simulated time between restart files", 0.0, optional=True,
                                         default=None))


SECTIONS = {"piston": Piston, "grid": Grid, "run": RunOptions, "implicit": Implicit, "spheres": Spheres,
            "output": Output}
SCHEMA = {name: specs_of(cls) for name, cls in SECTIONS.items()}
MAX_CELLS = 10_000_000


@dataclass(frozen=True)
class RunConfig:
    """A validated run configuration (SI units); ``spheres`` and
    ``implicit`` are their sections (:class:`Spheres`, :class:`Implicit`);
    ``data`` is the resolved TOML-able dict (all sections, defaults filled
    in)."""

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
    spheres: Spheres = dc_field(default_factory=Spheres)
    profiles: bool = True
    profile_every: float = 1e-6
    checkpoint_every: float | None = None
    table: str | None = None
    scheme: str = "implicit"
    implicit: Implicit = dc_field(default_factory=Implicit)
    data: dict = dc_field(default_factory=dict, compare=False, repr=False)

    @property
    def n_cells(self) -> int:
        return int(round(self.length / self.dx))

    @property
    def x_face(self) -> float:
        """Face-layer thickness (m): ``spheres.x_face``, 4 R if unset (0 means none)."""
        x = self.spheres.x_face
        return 4.0 * self.params.R if x is None else float(x)

    def to_toml(self) -> str:
        return tomlio.dumps(self.data)


def parse_override(text: str):
    """``section.key=value`` or ``name=value`` (meaning ``params.name``) ->
    (section, key, typed value), by the one ``--set`` grammar
    (:func:`meso_ddt.tomlio.parse_set`)."""
    s = tomlio.parse_set(text)
    return s.section, s.key, s.value


def config_from_dict(d: dict, overrides=(), base_dir=None) -> RunConfig:
    """Validate a config dict (as read from TOML) plus overrides; raises
    :class:`ParameterError` listing every violation. ``base_dir``: the
    directory relative ``piston.table`` paths are taken from (default: the
    current directory); the resolved config holds the absolute path."""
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
            if isinstance(data[s], dict):
                errors.append(f"unknown section [{s}]: allowed sections are {', '.join(allowed)}")
            else:
                home = "params" if param_spec(s) is not None else \
                    next((sec for sec, sp in SCHEMA.items() if s in sp), None)
                errors.append(f"{s} = {data[s]!r} is a key outside any [section]: "
                              + (f"put it under [{home}]" if home else
                                 f"keys belong in one of the sections {', '.join(allowed)}"))
        elif not isinstance(data[s], dict):
            errors.append(f"[{s}] must be a table of key = value")
    resolved = {}
    for section, specs in SCHEMA.items():
        given = data.get(section, {}) if isinstance(data.get(section, {}), dict) else {}
        resolved[section] = check_table(section, specs, given, errors)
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
    ok = lambda sec, key: resolved[sec][key] is not None and \
        SCHEMA[sec][key].check(key, resolved[sec][key]) is None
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
    table = _check_piston(resolved["piston"], data.get("piston", {}), base_dir, errors)
    ck = resolved["output"]["checkpoint_every"]
    if params is not None and is_polydisperse(params) and ck is not None and resolved["spheres"]["enabled"]:
        errors.append(f"output.checkpoint_every = {ck!r} is not available with size classes yet: the restart "
                      f"file holds one sphere layer (docs/size_classes.md)")
    if errors:
        raise ParameterError(errors)
    resolved = {"params": {k: v for k, v in params.as_dict().items() if v is not None}, **resolved}
    r, pi, o = resolved["run"], resolved["piston"], resolved["output"]
    t_ramp = pi["u_p"] / pi["accel"] if pi["accel"] is not None else pi["t_ramp"]
    return RunConfig(params=params, u_p=float(pi["u_p"]), drive=pi["drive"], t_ramp=float(t_ramp),
                     length=float(g["length"]), dx=float(g["dx"]),
                     t_end=None if r["t_end"] is None else float(r["t_end"]),
                     front_fraction=float(r["front_fraction"]), cfl=float(r["cfl"]), order=int(r["order"]),
                     limiter=r["limiter"], equilibrium_phi_tilde=bool(r["equilibrium_phi_tilde"]),
                     compaction=bool(r["compaction"]), frame_every=float(o["frame_every"]),
                     cell_stride=int(o["cell_stride"]), spheres=Spheres(**resolved["spheres"]),
                     profiles=bool(o["profiles"]), profile_every=float(o["profile_every"]),
                     checkpoint_every=None if o["checkpoint_every"] is None else float(o["checkpoint_every"]),
                     table=table, scheme=r["scheme"], implicit=Implicit(**resolved["implicit"]), data=resolved)


def _check_piston(pi: dict, given, base_dir, errors: list):
    """Cross checks of [piston] (``pi`` resolved, ``given`` as written):
    u_p required unless drive = "table"; ``accel`` only with the ramp and
    not with ``t_ramp``; ``table`` only with, and required by, the table
    drive, whose file is read here (its errors go to ``errors``) and whose
    last speed is u_p. Fills ``pi``: the table's absolute path and u_p, and
    drops t_ramp where accel sets it. Returns the table's path (or None)."""
    given = given if isinstance(given, dict) else {}
    drive, u_sp = pi["drive"], SCHEMA["piston"]["u_p"]
    if pi["u_p"] is None and drive != "table":
        errors.append(f"piston.u_p is missing: must be {u_sp.range_text()}")
    if given.get("accel") is not None:
        if drive != "ramp":
            errors.append(f"piston.accel = {given['accel']!r} is not allowed with drive = {drive!r}: "
                          f"accel (m s-2) sets the ramp drive's t_ramp = u_p/accel; drop it or use "
                          f"drive = 'ramp'")
        elif given.get("t_ramp") is not None:
            errors.append(f"piston.accel = {given['accel']!r} and piston.t_ramp = {given['t_ramp']!r} "
                          f"are both given: the ramp takes one; drop t_ramp (to fix the acceleration) "
                          f"or accel (to fix the ramp time)")
        else:
            pi.pop("t_ramp", None)
    if drive != "table":
        if given.get("table") is not None:
            errors.append(f"piston.table = {given['table']!r} is not allowed with drive = {drive!r}: "
                          f"it is the table drive's file; drop it or use drive = 'table'")
        return None
    if pi["table"] is None or not isinstance(pi["table"], str):
        if pi["table"] is None:
            errors.append("piston.table is missing: drive = 'table' needs table = 'FILE.csv' "
                          "(two columns: time s, speed m/s)")
        return None
    path = table_path(pi["table"], base_dir)
    pi["table"] = path
    try:
        _, u = read_table(path)
    except ParameterError as e:
        errors.extend(e.errors)
        return path
    u_last = float(u[-1])
    if not u_last > 0.0:
        errors.append(f"table = {path!r}: the last speed, {u_last!r} m/s, is the run's u_p and must "
                      f"be > 0 m/s")
    elif pi["u_p"] is None:
        pi["u_p"] = u_last
    elif u_sp.check("piston.u_p", pi["u_p"]) is None and pi["u_p"] != u_last:
        errors.append(f"piston.u_p = {pi['u_p']!r} is not allowed with drive = 'table': must equal the "
                      f"table's last speed, {u_last!r} m/s (or be left out), table = {path!r}")
    return path


def load_config(path, overrides=()) -> RunConfig:
    """Read a TOML run file and validate it (with ``--set`` overrides);
    errors name their line of the file. A relative ``piston.table`` is
    taken from the file's directory."""
    base = os.path.dirname(os.path.abspath(str(path)))
    return tomlio.load_checked(path, lambda d: config_from_dict(d, overrides, base_dir=base))
