"""Model parameters: the paper's Tables 1-2, the localization geometry, the
bulk closure and the solid equation of state, all in SI units.

One frozen dataclass, :class:`Params`, holds everything a solver needs. Field
names follow the paper's symbols. Every field is range-checked on
construction; :func:`Params.validate` reports *every* violation at once.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields

SOLIDS = ("incompressible", "murnaghan")
CLOSURES = ("A",)


class ParameterError(ValueError):
    """A parameter is outside its allowed range.

    ``errors`` is a list of one-line messages, one per violation, each naming
    the parameter, the value and the allowed range.
    """

    def __init__(self, errors):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


def _meta(units, long_name, lo=None, hi=None, lo_open=True, hi_open=True, choices=None):
    return {"units": units, "long_name": long_name, "lo": lo, "hi": hi,
            "lo_open": lo_open, "hi_open": hi_open, "choices": choices}


@dataclass(frozen=True)
class Params:
    """All model parameters (SI units).

    Table 1 (HMX): ``E``, ``Y``, ``nu``, ``rho_s0``, ``c_v``, ``k``.
    Table 2 (HMX): ``z``, ``q``, ``T_a``.
    Localization (Sec. 3.2): ``R`` (grain radius), ``gamma`` (contacts per
    grain), ``Pc_over_Y`` (Eq. 10), ``PY_over_Y`` (Eq. 12).
    Bulk: ``phi0`` (initial packing), ``T0``, ``mu_c`` (Eq. 2),
    ``mu_tilde`` (Eq. 3, transient only).
    Closure A (DESIGN 1.2): ``q_beta``, ``psi_star``, ``K_beta``.
    Solid EOS (DESIGN 1.3): ``solid`` in {"incompressible", "murnaghan"},
    ``K0`` (bulk modulus; ``None`` means E/(3(1-2 nu))), ``n_murnaghan``.
    """

    # Table 1
    E: float = field(default=24.0e9, metadata=_meta("Pa", "Young's modulus", 0.0))
    Y: float = field(default=0.37e9, metadata=_meta("Pa", "yield strength", 0.0))
    nu: float = field(default=0.2, metadata=_meta("1", "Poisson's ratio", 0.0, 0.5, False))
    rho_s0: float = field(default=1903.0, metadata=_meta("kg m-3", "solid density", 0.0))
    c_v: float = field(default=1500.0, metadata=_meta("J kg-1 K-1", "specific heat", 0.0))
    k: float = field(default=0.502, metadata=_meta("W m-1 K-1", "thermal conductivity", 0.0, lo_open=False))
    # Table 2
    z: float = field(default=5.0e19, metadata=_meta("s-1", "Arrhenius prefactor", 0.0, lo_open=False))
    q: float = field(default=5.95e6, metadata=_meta("J kg-1", "heat of reaction", 0.0, lo_open=False))
    T_a: float = field(default=2.65e4, metadata=_meta("K", "activation temperature", 0.0))
    # localization geometry
    R: float = field(default=25.0e-6, metadata=_meta("m", "grain radius", 0.0, 1e-2))
    gamma: float = field(default=12.0, metadata=_meta("1", "contact points per grain", 1.0, 16.0, False, False))
    Pc_over_Y: float = field(default=1.6, metadata=_meta("1", "contact stress at yield over Y", 0.0))
    PY_over_Y: float = field(default=3.0, metadata=_meta("1", "plastic flow stress over Y", 0.0))
    # bulk model
    phi0: float = field(default=0.655, metadata=_meta("1", "initial solid volume fraction", 0.0, 1.0))
    T0: float = field(default=300.0, metadata=_meta("K", "initial temperature", 0.0))
    mu_c: float = field(default=100.0, metadata=_meta("kg m-1 s-1", "compaction viscosity", 0.0))
    mu_tilde: float = field(default=1.0e-9, metadata=_meta("s", "no-load relaxation time", 0.0, lo_open=False))
    # closure A
    closure: str = field(default="A", metadata=_meta("", "bulk closure", choices=CLOSURES))
    q_beta: float = field(default=1.5, metadata=_meta("1", "closure A exponent", 1.0, 10.0, False))
    psi_star: float = field(default=0.03, metadata=_meta("1", "closure A maximum phi - phi_tilde", 0.0, 1.0))
    K_beta: float = field(default=1.8350e7, metadata=_meta("Pa", "closure A stiffness", 0.0))
    # solid EOS
    solid: str = field(default="incompressible", metadata=_meta("", "solid equation of state", choices=SOLIDS))
    K0: float | None = field(default=None, metadata=_meta("Pa", "solid bulk modulus", 0.0))
    n_murnaghan: float = field(default=9.0, metadata=_meta("1", "Murnaghan exponent", 1.0))

    def __post_init__(self):
        if self.K0 is None and _is_number(self.E) and _is_number(self.nu) and self.nu < 0.5:
            object.__setattr__(self, "K0", self.E / (3.0 * (1.0 - 2.0 * self.nu)))
        errors = self.validate()
        if errors:
            raise ParameterError(errors)

    # ------------------------------------------------------------------
    def validate(self):
        """Return a list of one-line messages, one per invalid field."""
        errors = []
        for f in fields(self):
            msg = check_value(f.name, getattr(self, f.name))
            if msg:
                errors.append(msg)
        if not errors and self.psi_star >= 1.0 - self.phi0:
            errors.append(f"psi_star = {self.psi_star!r} is out of range: must be < 1 - phi0 = {1 - self.phi0:g}")
        if not errors:
            fp_min = 1.0 - self.psi_star * self.q_beta / (1.0 - self.phi0)
            if fp_min <= 0.0:
                errors.append(
                    f"psi_star = {self.psi_star!r} is out of range: closure A needs "
                    f"psi_star * q_beta / (1 - phi0) < 1 so that f(phi) increases")
        return errors

    def replace(self, **changes) -> "Params":
        """A copy with some fields changed (validated); unknown names raise."""
        unknown = [n for n in changes if n not in FIELD_NAMES]
        if unknown:
            raise ParameterError([unknown_message(n) for n in unknown])
        if ("E" in changes or "nu" in changes) and "K0" not in changes:
            changes["K0"] = None
        return dataclasses.replace(self, **changes)

    # derived quantities ------------------------------------------------
    @property
    def P_Y(self) -> float:
        """Plastic flow stress P_Y = (P_Y/Y) Y (Pa), Eq. 12."""
        return self.PY_over_Y * self.Y

    @property
    def alpha(self) -> float:
        """Thermal diffusivity k/(rho_s0 c_v) (m^2/s)."""
        return self.k / (self.rho_s0 * self.c_v)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


FIELD_NAMES = tuple(f.name for f in fields(Params))
FIELD_META = {f.name: f.metadata for f in fields(Params)}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def range_text(meta) -> str:
    """Human text for the allowed range of a field."""
    if meta["choices"]:
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    lo, hi = meta["lo"], meta["hi"]
    if lo is not None and hi is not None:
        return (("(" if meta["lo_open"] else "[") + f"{lo:g}, {hi:g}" + (")" if meta["hi_open"] else "]"))
    if lo is not None:
        return ("> " if meta["lo_open"] else ">= ") + f"{lo:g}"
    if hi is not None:
        return ("< " if meta["hi_open"] else "<= ") + f"{hi:g}"
    return "a finite number"


def check_value(name: str, value) -> str | None:
    """One-line message if ``value`` is not allowed for field ``name``, else None."""
    meta = FIELD_META[name]
    units = f" {meta['units']}" if meta["units"] not in ("", "1") else ""
    if meta["choices"]:
        if value not in meta["choices"]:
            return f"{name} = {value!r} is not allowed: must be {range_text(meta)}"
        return None
    if name == "K0" and value is None:
        return None
    if not _is_number(value):
        return f"{name} = {value!r} is not a finite number: must be {range_text(meta)}{units}"
    lo, hi = meta["lo"], meta["hi"]
    bad = (lo is not None and (value < lo or (meta["lo_open"] and value == lo))) or \
          (hi is not None and (value > hi or (meta["hi_open"] and value == hi)))
    if bad:
        return f"{name} = {value!r} is out of range: must be {range_text(meta)}{units}"
    return None


def unknown_message(name: str) -> str:
    import difflib
    close = difflib.get_close_matches(name, FIELD_NAMES, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown parameter {name!r}{hint}: allowed names are {', '.join(FIELD_NAMES)}"


def parse_assignment(text: str) -> tuple[str, object]:
    """Parse ``name=value`` from the command line into (name, typed value)."""
    if "=" not in text:
        raise ParameterError([f"--set {text!r} is not of the form name=value"])
    name, raw = (s.strip() for s in text.split("=", 1))
    if name not in FIELD_NAMES:
        raise ParameterError([unknown_message(name)])
    if FIELD_META[name]["choices"]:
        return name, raw
    try:
        return name, float(raw)
    except ValueError:
        raise ParameterError([f"{name} = {raw!r} is not a number: must be {range_text(FIELD_META[name])}"]) from None


DEFAULT = Params()
