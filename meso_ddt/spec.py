"""Field specifications and the one range checker of the package.

Every user-settable value (a ``Params`` field, a plug-in parameter, a key
of a run or sweep configuration, a solver option) is described by a
:class:`Spec`: units (CF/UDUNITS text), long name, kind, allowed range or
choices, default. :meth:`Spec.check` turns a value into ``None`` or one
line naming the parameter, the value and the allowed range; every
validator of the package calls it, so messages read the same everywhere.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass

REQUIRED = object()       # default of a value that must be given


class ParameterError(ValueError):
    """A parameter is outside its allowed range.

    ``errors`` is a list of one-line messages, one per violation, each naming
    the parameter, the value and the allowed range.
    """

    def __init__(self, errors):
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


@dataclass(frozen=True)
class Spec:
    """What a value may be.

    ``kind``: ``"float"``, ``"int"``, ``"bool"``, ``"choice"`` (one of
    ``choices``), ``"str"`` or ``"classes"`` (grain-size classes: a list of
    ``[R, w]`` pairs, :mod:`meso_ddt.classes`). Numbers must be finite and lie in the range
    given by ``lo``/``hi`` (open ends unless ``lo_open``/``hi_open`` is
    False). ``optional`` allows ``None`` (meaning "not set").
    """

    units: str = "1"
    long_name: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = True
    hi_open: bool = True
    kind: str = "float"
    choices: tuple | None = None
    default: object = None
    optional: bool = False

    def range_text(self) -> str:
        """Human text of the allowed values, with units."""
        u = f" {self.units}" if self.units not in ("", "1") else ""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "str":
            return "a string"
        if self.kind == "classes":
            return ("a list of 1 to 16 [R, w] pairs, R in (0, 0.01) m, w in [0, 1], "
                    "the w summing to 1 (empty: the monodisperse R)")
        lo, hi = self.lo, self.hi
        if lo is not None and hi is not None:
            return ("(" if self.lo_open else "[") + f"{lo:g}, {hi:g}" + (")" if self.hi_open else "]") + u
        if lo is not None:
            return (">" if self.lo_open else ">=") + f" {lo:g}{u}"
        if hi is not None:
            return ("<" if self.hi_open else "<=") + f" {hi:g}{u}"
        return "a finite number" + (f" ({self.units})" if u else "")

    def check(self, name: str, value) -> str | None:
        """One-line message if ``value`` is not allowed for ``name``, else None."""
        if value is None and self.optional:
            return None
        rng = self.range_text()
        if self.kind == "choice":
            return None if value in self.choices else f"{name} = {value!r} is not allowed: must be {rng}"
        if self.kind == "bool":
            return None if isinstance(value, bool) else f"{name} = {value!r} is not allowed: must be {rng}"
        if self.kind == "str":
            return None if isinstance(value, str) else f"{name} = {value!r} is not allowed: must be {rng}"
        if self.kind == "classes":
            if isinstance(value, str):          # the command line's R:w,R:w
                try:
                    value = parse_classes(name, value)
                except ParameterError as e:
                    return e.errors[0]
            return _classes_message(name, value, rng)
        if not is_number(value):
            return f"{name} = {value!r} is not a finite number: must be {rng}"
        if self.kind == "int" and int(value) != value:
            return f"{name} = {value!r} is not an integer: must be an integer in {rng}"
        lo, hi = self.lo, self.hi
        bad = (lo is not None and (value < lo or (self.lo_open and value == lo))) or \
              (hi is not None and (value > hi or (self.hi_open and value == hi)))
        return f"{name} = {value!r} is out of range: must be {rng}" if bad else None

    def coerce(self, value):
        """A checked value in its kind's Python type (ints stay ints)."""
        if value is None:
            return None
        if self.kind == "float":
            return float(value)
        if self.kind == "int":
            return int(value)
        if self.kind == "classes":
            value = parse_classes("", value) if isinstance(value, str) else value
            return tuple((float(R), float(w)) for R, w in value)
        return value


CLASS_SUM_TOL = 1e-9        # |sum w - 1| allowed for grain-size classes (round-off of typed fractions)


def parse_classes(name: str, text: str) -> tuple:
    """``size_classes=60e-6:0.75,5e-6:0.25`` (the command line's form) into
    ((R, w), ...); ``[[R, w], ...]`` (TOML) is read as TOML."""
    text = text.strip()
    if text.startswith("["):
        import tomllib
        try:
            return tuple(tuple(c) for c in tomllib.loads(f"v = {text}")["v"])
        except (tomllib.TOMLDecodeError, TypeError):
            raise ParameterError([f"{name} = {text!r} is not allowed: not a TOML array of [R, w] pairs"]) from None
    out = []
    for part in (s.strip() for s in text.split(",") if s.strip()):
        try:
            R, w = (float(x) for x in part.split(":"))
        except ValueError:
            raise ParameterError([f"{name} = {text!r} is not allowed: class {part!r} is not R:w "
                                  f"(e.g. {name}=60e-6:0.75,5e-6:0.25)"]) from None
        out.append((R, w))
    return tuple(out)


def _classes_message(name: str, value, rng: str) -> str | None:
    """None if ``value`` is a valid list of grain-size classes ``[[R, w], ...]``."""
    if not isinstance(value, (list, tuple)) or len(value) > 16:
        return f"{name} = {value!r} is not allowed: must be {rng}"
    for c in value:
        if not (isinstance(c, (list, tuple)) and len(c) == 2 and all(is_number(x) for x in c)):
            return f"{name} = {value!r} is not allowed: class {c!r} is not an [R, w] pair of numbers"
        if not 0.0 < c[0] < 1e-2:
            return f"{name} = {value!r} is out of range: class radius R = {c[0]!r} m must be in (0, 0.01) m"
        if not 0.0 <= c[1] <= 1.0:
            return f"{name} = {value!r} is out of range: mass fraction w = {c[1]!r} must be in [0, 1]"
    if value and abs(sum(c[1] for c in value) - 1.0) > CLASS_SUM_TOL:
        return (f"{name} = {value!r} is not allowed: the mass fractions sum to "
                f"{sum(c[1] for c in value)!r}, must sum to 1")
    return None


def is_number(v) -> bool:
    """True for a finite int or float that is not a bool."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def unknown_name(name: str, allowed, what: str = "parameter") -> str:
    """Message for a name that is not one of ``allowed``, with a hint."""
    allowed = list(allowed)
    close = difflib.get_close_matches(name, allowed, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown {what} {name!r}{hint}: allowed names are {', '.join(allowed)}"


def did_you_mean(name: str, allowed, prefix: str = "") -> str:
    """`` (did you mean PREFIXNAME?)`` for the closest of ``allowed`` to
    ``name`` (case and separators ignored first, then difflib), or ''.

    >>> did_you_mean("up", ["u_p", "drive"], "piston.")
    ' (did you mean piston.u_p?)'
    """
    allowed = list(allowed)
    squash = lambda s: s.lower().replace("_", "").replace("-", "")      # noqa: E731
    same = [a for a in allowed if squash(a) == squash(name)]
    close = same or difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
    return f" (did you mean {prefix}{close[0]}?)" if close else ""


def field(spec: Spec, default=dataclasses.MISSING):
    """A dataclass field whose metadata is ``spec`` (and whose default is
    ``spec.default`` unless given)."""
    d = spec.default if default is dataclasses.MISSING else default
    if d is REQUIRED:
        return dataclasses.field(metadata={"spec": spec})
    return dataclasses.field(default=d, metadata={"spec": spec})


def specs_of(cls) -> dict:
    """{name: Spec} of the fields of a dataclass built with :func:`field`."""
    return {f.name: f.metadata["spec"] for f in dataclasses.fields(cls) if "spec" in f.metadata}


def check_table(prefix: str, specs: dict, given: dict, errors: list, allow_unknown=False) -> dict:
    """Check a table of values against ``specs``: every violation goes to
    ``errors`` (prefixed ``prefix.name``); returns the given values coerced,
    with the defaults of the rest (``REQUIRED`` ones missing are errors)."""
    out = {}
    where = f"{prefix}." if prefix else ""
    if not allow_unknown:
        for k in given:
            if k not in specs:
                errors.append(f"unknown key {where}{k}{did_you_mean(k, specs, where)}: "
                              f"allowed keys are {', '.join(specs)}")
    for name, sp in specs.items():
        if name in given:
            v = given[name]
            msg = sp.check(f"{where}{name}", v)
            if msg:
                errors.append(msg)
                out[name] = v
            else:
                out[name] = sp.coerce(v)
        elif sp.default is REQUIRED:
            errors.append(f"{where}{name} is missing: must be {sp.range_text()}")
            out[name] = None
        else:
            out[name] = sp.default
    return out
