"""Registry of the bulk closures and solid equations of state.

Plug-ins are modules (protocols in :mod:`meso_ddt.closures` and
:mod:`meso_ddt.solids`), registered by name:

* built in: closures ``A`` and ``B``, solids ``incompressible`` and
  ``murnaghan``;
* from installed packages, through the entry-point groups
  ``meso_ddt.closures`` and ``meso_ddt.solids`` (the entry point names a
  module), loaded the first time a name is looked up;
* from Python, :func:`register_closure` / :func:`register_solid`.

Registration checks the module (protocol functions present and
``@njit``-compiled, parameter names free) and the constraints of docs/closures.md
(closures) or of a cold curve (solids) on the plug-in's default
parameters; a plug-in that fails is refused with one line per problem.
A TOML file or ``--set closure=NAME`` only names a registered plug-in.

Kernels receive a plug-in as a :class:`Plugin` handle, typed for Numba by
:mod:`meso_ddt.dispatch`. Built-in plug-ins keep Numba's on-disk cache;
the kernels of another plug-in compile the first time they are used
(:meth:`meso_ddt.model.Model.compile` says so).
"""
from __future__ import annotations

import hashlib
import importlib
import inspect
import math
import os

import numpy as np

from .dispatch import PluginType, register_handle_class
from .spec import ParameterError, Spec

KINDS = ("closure", "solid")
GROUPS = {"closure": "meso_ddt.closures", "solid": "meso_ddt.solids"}
PROTOCOL = {"closure": ("psi_eq", "B", "dB", "psi_max"), "solid": ("state", "e_cold")}
_PKG = __package__ or "meso_ddt"
BUILTIN = {"closure": (f"{_PKG}.closures.a", f"{_PKG}.closures.b"),
           "solid": (f"{_PKG}.solids.incompressible", f"{_PKG}.solids.murnaghan")}

_REGISTRY: dict = {"closure": {}, "solid": {}}
_BY_TYPE: dict = {}
_STATE = {"builtins": False, "entry_points": False}


@register_handle_class
class Plugin:
    """A registered closure or solid: ``kind``, ``name``, ``module``,
    ``parameters`` ({name: Spec}), ``builtin``, ``digest`` (of its source and
    of the package's kernel sources) and ``nbtype`` (its Numba type)."""

    def __init__(self, kind, module, builtin):
        self.kind = kind
        self.module = module
        self.name = str(module.NAME)
        self.description = str(getattr(module, "DESCRIPTION", ""))
        self.parameters = dict(getattr(module, "PARAMETERS", {}))
        self.builtin = bool(builtin)
        self.digest = _digest(module)
        self.nbtype = PluginType(kind, self.name, self.digest)

    def resolve(self, values: dict, core: dict) -> dict:
        """The plug-in's parameter values: given ones, defaults, derived defaults."""
        out = {k: values.get(k, sp.default) for k, sp in self.parameters.items()}
        hook = getattr(self.module, "resolve", None)
        return hook(out, core) if hook else out

    def vector(self, p) -> tuple:
        """Parameter tuple of the kernels for Params ``p`` (floats; integers
        and None where the plug-in puts an exponent split, see
        :func:`meso_ddt.powers.split_exponent`)."""
        return tuple(x if x is None or isinstance(x, int) else float(x) for x in self.module.vector(p))

    def check(self, p) -> list:
        hook = getattr(self.module, "check", None)
        return list(hook(p)) if hook else []

    @property
    def compressible(self) -> bool:
        return bool(getattr(self.module, "COMPRESSIBLE", True))

    def __repr__(self):
        src = "built in" if self.builtin else self.module.__name__
        return f"<{self.kind} {self.name!r} ({src})>"


# ----------------------------------------------------------------------
def _kernel_sources_digest() -> str:
    """Digest of the package's modules that hold Numba kernels: kernels are
    cached per plug-in type, and this makes an edited kernel module a new
    type (Numba's cache only watches the file of the function itself)."""
    root = os.path.dirname(os.path.abspath(__file__))
    h = hashlib.sha1()
    for dirpath, dirnames, files in sorted(os.walk(root)):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith(("_", ".")))
        for f in sorted(files):
            if f.endswith(".py"):
                with open(os.path.join(dirpath, f), "rb") as fh:
                    data = fh.read()
                if b"njit" in data:
                    h.update(f.encode())
                    h.update(data)
    return h.hexdigest()


_KERNELS_DIGEST = None


def _digest(module) -> str:
    global _KERNELS_DIGEST
    if _KERNELS_DIGEST is None:
        _KERNELS_DIGEST = _kernel_sources_digest()
    h = hashlib.sha1(_KERNELS_DIGEST.encode())
    try:
        h.update(inspect.getsource(module).encode())
    except (OSError, TypeError):
        # no source (built in memory): the functions' code objects
        for name in sorted(vars(module)):
            fn = getattr(getattr(module, name), "py_func", None)
            if fn is not None:
                h.update(fn.__code__.co_code)
                h.update(repr(fn.__code__.co_consts).encode())
    return h.hexdigest()[:16]


def _as_module(obj):
    if isinstance(obj, str):
        return importlib.import_module(obj)
    return obj


def _check_module(kind, module) -> list:
    errors = []
    name = getattr(module, "NAME", None)
    if not (isinstance(name, str) and name and name.replace("_", "").replace("-", "").isalnum()):
        return [f"{kind} module {getattr(module, '__name__', module)!r}: NAME = {name!r} is not allowed: "
                f"must be a non-empty name of letters, digits, '_' or '-'"]
    where = f"{kind} {name!r}"
    for fname in PROTOCOL[kind]:
        fn = getattr(module, fname, None)
        if fn is None:
            errors.append(f"{where}: the protocol function {fname}() is missing")
        elif not hasattr(fn, "py_func"):
            errors.append(f"{where}: {fname}() must be compiled with numba's @njit")
    if not callable(getattr(module, "vector", None)):
        errors.append(f"{where}: vector(p) is missing (the parameter tuple of the kernels)")
    if kind == "solid" and not isinstance(getattr(module, "COMPRESSIBLE", None), bool):
        errors.append(f"{where}: COMPRESSIBLE must be True or False")
    params = getattr(module, "PARAMETERS", {})
    if not isinstance(params, dict) or not all(isinstance(s, Spec) for s in params.values()):
        errors.append(f"{where}: PARAMETERS must be a dict of meso_ddt.spec.Spec")
    else:
        from .params import CORE_NAMES
        clash = [p for p in params if p in CORE_NAMES]
        if clash:
            errors.append(f"{where}: parameter names {clash} are Params fields already")
    return errors


def _register(kind, module, builtin, check) -> Plugin:
    module = _as_module(module)
    errors = _check_module(kind, module)
    if errors:
        raise ParameterError(errors)
    plugin = Plugin(kind, module, builtin)
    old = _REGISTRY[kind].get(plugin.name)
    if old is not None and old.module is not module:
        raise ParameterError([f"{kind} {plugin.name!r} is registered already (by {old.module.__name__})"])
    _REGISTRY[kind][plugin.name] = plugin
    _BY_TYPE[plugin.nbtype] = plugin
    if check:
        # checked while registered (its default Params need the name)
        problems = check_closure(plugin) if kind == "closure" else check_solid(plugin)
        if problems:
            del _REGISTRY[kind][plugin.name]
            del _BY_TYPE[plugin.nbtype]
            raise ParameterError(problems)
    return plugin


def register_closure(module, check: bool = True) -> Plugin:
    """Register a closure module (or its import name); returns its handle.
    Raises :class:`ParameterError` if it breaks the protocol or the constraints of docs/closures.md."""
    _load_builtins()
    return _register("closure", module, False, check)


def register_solid(module, check: bool = True) -> Plugin:
    """Register a solid EOS module (or its import name); returns its handle."""
    _load_builtins()
    return _register("solid", module, False, check)


def unregister(kind: str, name: str) -> None:
    """Remove a plug-in that is not built in (tests)."""
    plugin = _REGISTRY[kind].get(name)
    if plugin is not None and not plugin.builtin:
        del _REGISTRY[kind][name]


def _load_builtins():
    if _STATE["builtins"]:
        return
    _STATE["builtins"] = True
    for kind, mods in BUILTIN.items():
        for m in mods:
            _register(kind, m, True, check=False)     # checked by the test suite


def _load_entry_points():
    if _STATE["entry_points"]:
        return
    _STATE["entry_points"] = True
    from importlib.metadata import entry_points
    for kind, group in GROUPS.items():
        for ep in entry_points(group=group):
            if ep.name in _REGISTRY[kind]:
                continue
            try:
                _register(kind, ep.load(), False, True)
            except ParameterError as e:
                raise ParameterError([f"entry point {ep.name!r} of {group}: {m}" for m in e.errors]) from None
            except Exception as e:  # noqa: BLE001 - a broken package must say which
                raise ParameterError([f"entry point {ep.name!r} of {group} failed to load: "
                                      f"{type(e).__name__}: {e}"]) from None


def names(kind: str) -> tuple:
    """Names of the registered plug-ins of a kind (built-ins first)."""
    _load_builtins()
    _load_entry_points()
    return tuple(_REGISTRY[kind])


def get(kind: str, name: str) -> Plugin:
    """The registered plug-in ``name``; a :class:`ParameterError` names the
    registered ones otherwise."""
    _load_builtins()
    if name not in _REGISTRY[kind]:
        _load_entry_points()
    try:
        return _REGISTRY[kind][name]
    except (KeyError, TypeError):
        raise ParameterError([f"{kind} = {name!r} is not allowed: must be one of "
                              f"{', '.join(repr(n) for n in _REGISTRY[kind])} (registered {kind}s)"]) from None


def implementation(nbtype: PluginType, fname: str):
    """The plug-in attribute ``fname`` for a Numba type (used by
    :mod:`meso_ddt.dispatch` at compile time)."""
    _load_builtins()
    plugin = _BY_TYPE.get(nbtype)
    if plugin is None:
        _load_entry_points()
        plugin = _BY_TYPE.get(nbtype)
    if plugin is None:
        from numba.core.errors import TypingError
        raise TypingError(f"{nbtype} is not a registered meso_ddt plug-in (changed or removed?)")
    return getattr(plugin.module, fname)


# ----------------------------------------------------------------------
# registration checks (pure Python calls of the plug-in's functions)
def _py(module, fname):
    fn = getattr(module, fname)
    return getattr(fn, "py_func", fn)


def _default_params(kind, plugin):
    from .params import Params
    return Params(**{kind: plugin.name})


def check_closure(plugin: Plugin, p=None) -> list:
    """The constraints of docs/closures.md for a closure at Params ``p`` (default: the
    defaults with this closure); one line per violation."""
    try:
        p = _default_params("closure", plugin) if p is None else p
    except ParameterError as e:
        return [f"closure {plugin.name!r} with its default parameters: {m}" for m in e.errors]
    m = plugin.module
    cp = plugin.vector(p)
    psi_eq, B, dB, psi_max = (_py(m, f) for f in PROTOCOL["closure"])
    where = f"closure {plugin.name!r}"
    out = []
    phi0 = p.phi0
    phis = phi0 + (1.0 - phi0) * np.linspace(1e-3, 1.0 - 1e-3, 300)
    ps0 = psi_eq(phi0, cp)[0]
    if abs(ps0) > 1e-14:
        out.append(f"{where}: f(phi0) = {phi0 - ps0!r} != phi0 = {phi0!r} (the bed at rest must be "
                   f"in equilibrium)")
    pe = np.array([psi_eq(x, cp) for x in phis])
    pmax = psi_max(cp)
    for cond, text in ((pe[:, 0] >= 0.0, "f(phi) > phi: must be f <= phi"),
                       (pe[:, 1] <= 1.0, "f'(phi) < 0: f must not decrease"),
                       (pe[:, 0] < pmax, "psi_eq >= psi_max: the equilibrium branch reaches lock-up")):
        if not cond.all():
            out.append(f"{where}: {text} (at phi = {phis[np.argmin(cond)]:.6g})")
    h = 1e-6 * (1.0 - phi0)
    fd = np.array([(psi_eq(x + h, cp)[0] - psi_eq(x - h, cp)[0]) / (2 * h) for x in phis[1:-1]])
    if not np.allclose(pe[1:-1, 1], fd, rtol=1e-5, atol=1e-9):
        out.append(f"{where}: the second value of psi_eq is not d(psi_eq)/dphi")
    top = min(pmax, 1.0 - phi0) * 0.999 if math.isfinite(pmax) else 1.0 - phi0
    psis = top * np.linspace(1e-3, 1.0, 300)
    if B(0.0, cp) != 0.0 or dB(0.0, cp)[0] != 0.0 or B(-0.01, cp) != 0.0 or dB(-0.01, cp)[0] != 0.0:
        out.append(f"{where}: B and B' must vanish for psi <= 0 (no stress in the no-load state)")
    d = np.array([dB(s, cp) for s in psis])
    if not (d[:, 0] >= 0.0).all():
        out.append(f"{where}: B'(psi) < 0 at psi = {psis[np.argmin(d[:, 0] >= 0)]:.6g}: must be B' >= 0")
    hp = 1e-6 * top
    inner = psis[1:-1]
    fdB = np.array([(B(s + hp, cp) - B(s - hp, cp)) / (2 * hp) for s in inner])
    if not np.allclose(d[1:-1, 0], fdB, rtol=1e-5, atol=1e-9 * max(1.0, abs(d[:, 0]).max())):
        out.append(f"{where}: B' is not dB/dpsi, so beta = rho_s phi B' breaks Eq. 6")
    fd2 = np.array([(dB(s + hp, cp)[0] - dB(s - hp, cp)[0]) / (2 * hp) for s in inner])
    if not np.allclose(d[1:-1, 1], fd2, rtol=1e-5, atol=1e-9 * max(1.0, abs(d[:, 1]).max())):
        out.append(f"{where}: B'' is not the derivative of B'")
    return out


def check_solid(plugin: Plugin, p=None) -> list:
    """A solid's cold curve: P_s(rho_s0) = 0, e_cold(rho_s0) = 0,
    de_cold/drho_s = P_s/rho_s^2, c2 = dP_s/drho_s > 0."""
    try:
        p = _default_params("solid", plugin) if p is None else p
    except ParameterError as e:
        return [f"solid {plugin.name!r} with its default parameters: {m}" for m in e.errors]
    m = plugin.module
    ep = plugin.vector(p)
    state, e_cold = (_py(m, f) for f in PROTOCOL["solid"])
    where = f"solid {plugin.name!r}"
    rs0 = p.rho_s0
    out = []
    if e_cold(rs0, ep) != 0.0:
        out.append(f"{where}: e_cold(rho_s0) must be 0")
    if not plugin.compressible:
        return out
    P0, c20 = state(rs0, ep)
    if abs(P0) > 1e-6 * abs(c20) * rs0 or not c20 > 0.0:
        out.append(f"{where}: must have P_s(rho_s0) = 0 and c2 > 0 at rest")
    rhos = rs0 * np.linspace(0.98, 1.2, 200)
    h = 1e-6 * rs0
    st = np.array([state(r, ep) for r in rhos])
    de = np.array([(e_cold(r + h, ep) - e_cold(r - h, ep)) / (2 * h) for r in rhos])
    if not np.allclose(de, st[:, 0] / rhos ** 2, rtol=1e-5, atol=1e-9 * abs(st[:, 0] / rhos ** 2).max()):
        out.append(f"{where}: de_cold/drho_s is not P_s/rho_s^2 (the cold work)")
    dP = np.array([(state(r + h, ep)[0] - state(r - h, ep)[0]) / (2 * h) for r in rhos])
    if not (np.allclose(dP, st[:, 1], rtol=1e-5) and (st[:, 1] > 0).all()):
        out.append(f"{where}: c2 must be dP_s/drho_s and positive")
    return out


__all__ = ["Plugin", "register_closure", "register_solid", "unregister", "names", "get",
           "check_closure", "check_solid", "implementation", "KINDS", "GROUPS"]
