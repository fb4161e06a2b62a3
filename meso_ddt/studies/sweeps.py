"""The types and checks every sweep file shares, steady or transient
(:mod:`meso_ddt.studies.config`, :mod:`meso_ddt.studies.tubeconfig`): a
named sweep (:class:`SweepSpec`), a validated sweep file
(:class:`SweepConfig`), the values of an axis and the run options."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import tomlio
from ..spec import is_number


@dataclass(frozen=True)
class SweepSpec:
    """One named sweep: ``axes`` maps each swept ``Params`` field to its
    values (a grid when there are several); ``params`` are the baseline
    changes (global ``[params]`` merged with the sweep's own)."""

    name: str
    axes: dict
    params: dict
    label: str = ""
    kind: str = "steady"
    dims: tuple = ()              # dimension names (default: the axes' names)
    axis_attrs: dict = field(default_factory=dict)   # {axis: CF attributes of its coordinate}

    @property
    def dim_names(self) -> tuple:
        return tuple(self.dims) or tuple(self.axes)

    @property
    def shape(self):
        return tuple(len(v) for v in self.axes.values())

    @property
    def size(self):
        return int(np.prod(self.shape))

    def point(self, index) -> dict:
        """Baseline changes of the point at grid ``index`` (a tuple)."""
        ch = dict(self.params)
        for (name, vals), i in zip(self.axes.items(), index):
            ch[name] = float(vals[i])
        return ch

    def settings(self, solver: dict, base: dict | None = None) -> str:
        """Everything the results depend on besides the swept values (TOML,
        keys sorted; with the base run configuration of a transient sweep)."""
        doc = {"params": self.params, "solver": solver, "parameters": list(self.axes)}
        if base is not None:
            doc["base"] = base
        return tomlio.dumps(tomlio.sorted_doc(doc))


@dataclass(frozen=True)
class SweepConfig:
    sweeps: tuple
    solver: dict
    title: str = "meso_ddt ignition-threshold sweep"
    retry_failed: bool = False
    checkpoint_interval: float = 2.0
    path: str = ""
    resolved: dict = field(default_factory=dict, repr=False)
    kind: str = "steady"          # "steady" (threshold of the steady wave) or "transient" (tube runs)
    base: dict | None = None      # transient: the validated base run configuration (TOML layout)

    @property
    def n_points(self):
        return sum(s.size for s in self.sweeps)


def axis_values(where: str, name: str, spec, errors: list):
    if isinstance(spec, list):
        if not spec:
            errors.append(f"{where}.values.{name} is empty: give at least one value")
            return None
        bad = [v for v in spec if not is_number(v)]
        if bad:
            errors.append(f"{where}.values.{name} = {bad[0]!r} is not a finite number")
            return None
        vals = np.asarray(spec, dtype=float)
    elif isinstance(spec, dict):
        kinds = [k for k in spec if k in ("linspace", "geomspace")]
        if len(kinds) != 1 or len(spec) != 1:
            errors.append(f"{where}.values.{name} = {spec!r} is not allowed: must be a list of "
                          f"numbers, {{linspace = [start, stop, num]}} or {{geomspace = [start, stop, num]}}")
            return None
        kind = kinds[0]
        args = spec[kind]
        if not (isinstance(args, list) and len(args) == 3 and all(is_number(a) for a in args)
                and float(args[2]).is_integer() and args[2] >= 1):
            errors.append(f"{where}.values.{name}.{kind} = {args!r} is not allowed: must be "
                          f"[start, stop, num] with finite start, stop and an integer num >= 1")
            return None
        a, b, n = float(args[0]), float(args[1]), int(args[2])
        if kind == "geomspace":
            if not (a > 0 and b > 0):
                errors.append(f"{where}.values.{name}.geomspace = {args!r} is not allowed: "
                              f"start and stop must be > 0")
                return None
            vals = np.geomspace(a, b, n)
        else:
            vals = np.linspace(a, b, n)
    else:
        errors.append(f"{where}.values.{name} = {spec!r} is not allowed: must be a list of numbers "
                      f"or a {{linspace = [start, stop, num]}} table")
        return None
    if len(np.unique(vals)) != len(vals):
        errors.append(f"{where}.values.{name} has repeated values: each value must appear once")
        return None
    return vals


def run_options(doc: dict, errors: list) -> tuple[bool, float]:
    """(retry_failed, checkpoint_interval s) of a sweep file, steady or
    transient; problems go to ``errors``."""
    retry = doc.get("retry_failed", False)
    if not isinstance(retry, bool):
        errors.append(f"retry_failed = {retry!r} is not allowed: must be true or false")
    ci = doc.get("checkpoint_interval", 2.0)
    if not (is_number(ci) and ci >= 0):
        errors.append(f"checkpoint_interval = {ci!r} is out of range: must be >= 0 s")
    return retry, ci
