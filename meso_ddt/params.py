"""Model parameters: the paper's Tables 1-2, the localization geometry,
the bulk model, and the choice of closure and solid with their own
parameters, all in SI units.

One frozen object, :class:`Params`, holds everything a solver needs.
Field names follow the paper's symbols. The closure and the solid are
plug-ins (:mod:`meso_ddt.plugins`) that declare their own parameters
(closure A: ``q_beta``, ``psi_star``, ``K_beta``; Murnaghan: ``K0``,
``n_murnaghan``); they are set and read like the other fields
(``Params(closure="B", psi_star=0.033)``, ``p.psi_star``). Every value is
range-checked on construction and every violation reported at once.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from . import plugins
from .spec import ParameterError, Spec, field, specs_of, unknown_name

__all__ = ["Params", "ParameterError", "DEFAULT", "CORE_NAMES", "param_spec", "parameter_names",
           "check_value", "parse_assignment", "unknown_message"]


@dataclass(frozen=True, init=False)
class Params:
    """All model parameters (SI units).

    Table 1 (HMX): ``E``, ``Y``, ``nu``, ``rho_s0``, ``c_v``, ``k``.
    Table 2 (HMX): ``z``, ``q``, ``T_a``.
    Localization (Sec. 3.2): ``R`` (grain radius), ``gamma`` (contacts per
    grain), ``Pc_over_Y`` (Eq. 10), ``PY_over_Y`` (Eq. 12).
    Bulk: ``phi0`` (initial packing), ``T0``, ``mu_c`` (Eq. 2),
    ``mu_tilde`` (Eq. 3, transient only).
    Melting (beyond the paper, docs/melting.md): ``melt`` (``"off"``,
    ``"latent"`` or ``"cap"``), ``T_melt``, ``L_melt``, ``melt_rate`` (factor
    on ``z`` in molten material), ``dTm_dP`` (at the contact stress ``P_Y``).
    Grain-size classes (beyond the paper, docs/size_classes.md):
    ``size_classes`` (``[[R, w], ...]``), or a lognormal of median ``R``
    and ``R_sigma`` in ln R by ``n_classes`` Gauss-Hermite points;
    ``fine_fraction`` (the finer of two classes' w); ``partition``
    (``"mass"`` or ``"surface"``).
    Plug-ins: ``closure`` (docs/closures.md, default ``"A"``) and ``solid``
    (docs/solids.md, default ``"incompressible"``), and the parameters each
    declares (``plugin_values``; read them as attributes).
    """

    # Table 1
    E: float = field(Spec("Pa", "Young's modulus", 0.0, default=24.0e9))
    Y: float = field(Spec("Pa", "yield strength", 0.0, default=0.37e9))
    nu: float = field(Spec("1", "Poisson's ratio", 0.0, 0.5, lo_open=False, default=0.2))
    rho_s0: float = field(Spec("kg m-3", "solid density", 0.0, default=1903.0))
    c_v: float = field(Spec("J kg-1 K-1", "specific heat", 0.0, default=1500.0))
    k: float = field(Spec("W m-1 K-1", "thermal conductivity", 0.0, lo_open=False, default=0.502))
    # Table 2
    z: float = field(Spec("s-1", "Arrhenius prefactor", 0.0, lo_open=False, default=5.0e19))
    q: float = field(Spec("J kg-1", "heat of reaction", 0.0, lo_open=False, default=5.95e6))
    T_a: float = field(Spec("K", "activation temperature", 0.0, default=2.65e4))
    # localization geometry
    R: float = field(Spec("m", "grain radius", 0.0, 1e-2, default=25.0e-6))
    gamma: float = field(Spec("1", "contact points per grain", 1.0, 16.0, False, False, default=12.0))
    Pc_over_Y: float = field(Spec("1", "contact stress at yield over Y", 0.0, default=1.6))
    PY_over_Y: float = field(Spec("1", "plastic flow stress over Y", 0.0, default=3.0))
    # bulk model
    phi0: float = field(Spec("1", "initial solid volume fraction", 0.0, 1.0, default=0.655))
    T0: float = field(Spec("K", "initial temperature", 0.0, default=300.0))
    mu_c: float = field(Spec("kg m-1 s-1", "compaction viscosity", 0.0, default=100.0))
    mu_tilde: float = field(Spec("s", "no-load relaxation time", 0.0, lo_open=False, default=1.0e-9))
    # melting in the hot-spot sphere (beyond the paper; docs/melting.md)
    melt: str = field(Spec("", "melting in the sphere: off, latent (plastic work continues in the melt) or "
                           "cap (no plastic work in molten material)", kind="choice",
                           choices=("off", "latent", "cap"), default="off"))
    T_melt: float = field(Spec("K", "melting temperature at zero pressure", 0.0, 1.0e4, default=553.0))
    L_melt: float = field(Spec("J kg-1", "latent heat of melting", 0.0, 1.0e7, False, default=2.36e5))
    melt_rate: float = field(Spec("1", "factor on the Arrhenius prefactor z in molten material", 0.0, 1.0e6,
                                  False, default=1.0))
    dTm_dP: float = field(Spec("K Pa-1", "pressure shift of T_melt, taken at the contact stress P_Y",
                               -1.0e-6, 1.0e-6, False, False, default=0.0))
    # grain-size classes in every bulk cell (beyond the paper; docs/size_classes.md)
    size_classes: tuple = field(Spec("", "grain-size classes [[R (m), mass fraction w], ...] (empty: the "
                                     "monodisperse R)", kind="classes", default=()))
    R_sigma: float = field(Spec("1", "standard deviation in ln R of a lognormal grain-size distribution of "
                                "median R (0: monodisperse)", 0.0, 2.0, False, False, default=0.0))
    n_classes: int = field(Spec("1", "Gauss-Hermite classes of the lognormal (R_sigma > 0)", 3, 7, False, False,
                                kind="int", default=5))
    fine_fraction: float = field(Spec("1", "mass fraction of the finer of two size_classes (replaces their w)",
                                      0.0, 1.0, False, False, optional=True, default=None))
    partition: str = field(Spec("", "how a cell's compaction work is shared among size classes: mass (same "
                                "specific dissipation) or surface (in proportion to R32 / R_k)",
                                kind="choice", choices=("mass", "surface"), default="mass"))
    # plug-ins
    closure: str = field(Spec("", "bulk closure (registered plug-in)", kind="str", default="A"))
    solid: str = field(Spec("", "solid equation of state (registered plug-in)", kind="str",
                            default="incompressible"))
    plugin_values: tuple = dataclasses.field(default=(), repr=False)

    def __init__(self, **values):
        core, extra, errors = {}, {}, []
        for name, sp in CORE_SPECS.items():
            core[name] = values.pop(name, sp.default)
        given_plugin = dict(values.pop("plugin_values", ()))
        given_plugin.update(values)
        for name, v in core.items():
            msg = CORE_SPECS[name].check(name, v)
            if msg:
                errors.append(msg)
        pl = {}
        for kind in plugins.KINDS:
            try:
                pl[kind] = plugins.get(kind, core[kind]) if isinstance(core[kind], str) else None
            except ParameterError as e:
                errors.extend(e.errors)
                pl[kind] = None
            if pl[kind] is None and not any(m.startswith(f"{kind} = ") for m in errors):
                errors.append(f"{kind} = {core[kind]!r} is not allowed: must be one of "
                              f"{', '.join(repr(n) for n in plugins.names(kind))}")
        own = {}
        for kind, plugin in pl.items():
            if plugin is not None:
                for name in plugin.parameters:
                    own[name] = plugin
        for name, v in given_plugin.items():
            if name not in own:
                errors.append(unknown_message(name, closure=pl["closure"], solid=pl["solid"]))
                continue
            msg = own[name].parameters[name].check(name, v)
            if msg:
                errors.append(msg)
            extra[name] = v
        for name, v in core.items():
            object.__setattr__(self, name, CORE_SPECS[name].coerce(v) if not errors else v)
        resolved = {}
        if not errors:
            for plugin in pl.values():
                vals = plugin.resolve({k: v for k, v in extra.items() if k in plugin.parameters}, core)
                for k, v in vals.items():
                    resolved[k] = plugin.parameters[k].coerce(v)
        object.__setattr__(self, "plugin_values", tuple(sorted(resolved.items())))
        if not errors:
            for plugin in pl.values():
                errors.extend(plugin.check(self))
            from .classes import class_errors
            errors.extend(class_errors(self))
        if errors:
            raise ParameterError(errors)

    def __getattr__(self, name):
        # plug-in parameters read as attributes (only reached when the normal
        # lookup fails; guard the fields themselves for unpickling)
        if name.startswith("__") or name == "plugin_values":
            raise AttributeError(name)
        for k, v in object.__getattribute__(self, "plugin_values"):
            if k == name:
                return v
        raise AttributeError(f"Params has no parameter {name!r}")

    def __reduce__(self):
        return (_rebuild, (self.as_dict(),))

    # ------------------------------------------------------------------
    def validate(self):
        """[] (a constructed Params is valid; kept for callers that check)."""
        return []

    def replace(self, **changes) -> "Params":
        """A copy with some values changed (validated); unknown names raise.
        Changing ``closure`` or ``solid`` drops the old plug-in's
        parameters; values derived by default (Murnaghan ``K0`` from ``E``
        and ``nu``) follow the values they derive from."""
        d = {k: getattr(self, k) for k in CORE_NAMES}
        plug = dict(self.plugin_values)
        for kind in plugins.KINDS:
            if kind in changes and changes[kind] != d[kind]:
                try:
                    old = plugins.get(kind, d[kind])
                    plug = {k: v for k, v in plug.items() if k not in old.parameters}
                except ParameterError:
                    pass
        # drop derived defaults so that they are derived again
        for kind in plugins.KINDS:
            try:
                plugin = plugins.get(kind, changes.get(kind, d[kind]))
            except ParameterError:
                continue
            given = {k: v for k, v in plug.items() if k in plugin.parameters}
            for k, sp in plugin.parameters.items():
                if sp.default is None and k in given:
                    fresh = plugin.resolve({x: y for x, y in given.items() if x != k}, d).get(k)
                    if fresh == given[k]:
                        plug.pop(k)
        d.update(plug)
        d.update(changes)
        return Params(**d)

    # derived quantities ------------------------------------------------
    @property
    def P_Y(self) -> float:
        """Plastic flow stress P_Y = (P_Y/Y) Y (Pa), Eq. 12."""
        return self.PY_over_Y * self.Y

    @property
    def T_m(self) -> float:
        """Melting temperature in the hot spot, T_melt + dTm_dP P_Y (K): the
        contact region flows plastically at the stress P_Y (Eq. 12)."""
        return self.T_melt + self.dTm_dP * self.P_Y

    @property
    def alpha(self) -> float:
        """Thermal diffusivity k/(rho_s0 c_v) (m^2/s)."""
        return self.k / (self.rho_s0 * self.c_v)

    def as_dict(self) -> dict:
        """Every value by name (core fields, then the plug-ins' parameters)."""
        out = {k: getattr(self, k) for k in CORE_NAMES}
        out.update(self.plugin_values)
        return out


def _rebuild(d):
    return Params(**d)


CORE_SPECS = specs_of(Params)
CORE_NAMES = tuple(CORE_SPECS)
FIELD_NAMES = CORE_NAMES        # (kept name) the core fields


def parameter_names(closure=None, solid=None) -> tuple:
    """Names a Params accepts: the core fields and the parameters of the
    given plug-ins (all registered ones when not given)."""
    names = list(CORE_NAMES)
    for kind, which in (("closure", closure), ("solid", solid)):
        for plugin in ([which] if which is not None else [plugins.get(kind, n) for n in plugins.names(kind)]):
            names += [n for n in plugin.parameters if n not in names]
    return tuple(names)


def param_spec(name: str) -> Spec | None:
    """The Spec of a core field or of a registered plug-in's parameter."""
    if name in CORE_SPECS:
        return CORE_SPECS[name]
    for kind in plugins.KINDS:
        for n in plugins.names(kind):
            sp = plugins.get(kind, n).parameters.get(name)
            if sp is not None:
                return sp
    return None


def check_value(name: str, value) -> str | None:
    """One-line message if ``value`` is not allowed for parameter ``name``."""
    sp = param_spec(name)
    if sp is None:
        return unknown_message(name)
    return sp.check(name, value)


def unknown_message(name: str, closure=None, solid=None) -> str:
    return unknown_name(name, parameter_names(closure, solid))


def parse_assignment(text: str) -> tuple[str, object]:
    """Parse ``name=value`` from the command line into (name, typed value)."""
    if "=" not in text:
        raise ParameterError([f"--set {text!r} is not of the form name=value"])
    name, raw = (s.strip() for s in text.split("=", 1))
    sp = param_spec(name)
    if sp is None:
        raise ParameterError([unknown_message(name)])
    if sp.kind in ("choice", "str"):
        return name, raw
    if sp.kind == "classes":
        from .spec import parse_classes
        return name, parse_classes(name, raw)
    try:
        return name, float(raw)
    except ValueError:
        raise ParameterError([f"{name} = {raw!r} is not a number: must be {sp.range_text()}"]) from None


DEFAULT = Params()
