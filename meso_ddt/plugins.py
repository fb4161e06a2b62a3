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
``@njit``-compiled) and, with :mod:`meso_ddt.plugin_checks`, its parameter
names and the constraints of docs/closures.md (closures) or of a cold curve
(solids) on the plug-in's default parameters; a plug-in that fails is
refused with one line per problem.
A TOML file or ``--set closure=NAME`` only names a registered plug-in.

Kernels receive a plug-in as a :class:`Plugin` handle, typed for Numba by
:mod:`meso_ddt.dispatch` (which maps each handle's type to its module).
Built-in plug-ins keep Numba's on-disk cache; the kernels of another
plug-in compile the first time they are used.
"""
from __future__ import annotations

import hashlib
import importlib
import inspect
import os

from .dispatch import PluginType, bind, register_handle_class, unbind
from .spec import ParameterError, Spec

KINDS = ("closure", "solid")
GROUPS = {"closure": "meso_ddt.closures", "solid": "meso_ddt.solids"}
PROTOCOL = {"closure": ("psi_eq", "B", "dB", "psi_max"), "solid": ("state", "e_cold")}
_PKG = __package__ or "meso_ddt"
BUILTIN = {"closure": (f"{_PKG}.closures.a", f"{_PKG}.closures.b"),
           "solid": (f"{_PKG}.solids.incompressible", f"{_PKG}.solids.murnaghan")}

_REGISTRY: dict = {"closure": {}, "solid": {}}
_CHECKS: list = []           # the registration check (install_checks)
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
    bind(plugin.nbtype, module)
    if check:
        # checked while registered (its default Params need the name)
        problems = _checks()(plugin)
        if problems:
            del _REGISTRY[kind][plugin.name]
            unbind(plugin.nbtype)
            raise ParameterError(problems)
    return plugin


def install_checks(check) -> None:
    """Install ``check(plugin) -> [problem, ...]``, the checks a plug-in
    passes on registration (:func:`meso_ddt.plugin_checks.check`, which
    the package installs on import: the checks need :class:`Params`,
    which needs this registry)."""
    _CHECKS[:] = [check]


def _checks():
    if not _CHECKS:
        raise RuntimeError("the plug-in registration checks are not installed: import meso_ddt first")
    return _CHECKS[0]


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



__all__ = ["Plugin", "register_closure", "register_solid", "unregister", "names", "get", "install_checks",
           "KINDS", "GROUPS", "PROTOCOL"]
