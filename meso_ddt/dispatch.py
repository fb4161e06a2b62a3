"""How kernels call a plug-in: a Numba type per registered closure or
solid, and generic functions that Numba resolves, at compile time, to the
plug-in's own ``@njit`` functions.

A plug-in handle (:class:`meso_ddt.plugins.Plugin`) passed to a kernel is
typed as a :class:`PluginType` (bound to the plug-in's module here, on
registration: :func:`bind`), whose key is the plug-in's kind, name and
the digest of its source. A kernel compiled for closure A and the
Murnaghan solid is therefore a separate specialization from one compiled
for closure B, each kept in Numba's on-disk cache under its own signature;
editing a plug-in's module changes its digest and so its signature, so a
stale specialization is never loaded. The calls are direct calls of the
plug-in's functions, which LLVM inlines: the plug-in's arithmetic sits in
the kernel's loops as if it had been written there.

Kernels never import a closure or a solid; they call the functions below
with the handle and its parameter vector (a tuple of floats).
"""
from __future__ import annotations

from numba import types
from numba.core.errors import TypingError
from numba.extending import NativeValue, models, overload, register_model, typeof_impl, unbox


class PluginType(types.Type):
    """Numba type of a plug-in handle: ``kind[name:digest]``."""

    def __init__(self, kind: str, plugin_name: str, digest: str):
        self.kind = kind
        self.plugin_name = plugin_name
        self.digest = digest
        super().__init__(name=f"{kind}[{plugin_name}:{digest}]")

    def __reduce__(self):
        # rebuilt from its key alone: a cache index that names a plug-in this
        # process has not registered still loads (that entry never matches)
        return (PluginType, (self.kind, self.plugin_name, self.digest))


register_model(PluginType)(models.OpaqueModel)


@unbox(PluginType)
def _unbox_plugin(typ, obj, c):
    # the handle carries no run-time data: everything is in its type
    return NativeValue(c.context.get_constant_null(typ))


class ModelTuple(tuple):
    """The ``(closure, cp, solid, ep)`` tuple kernels take, with its Numba
    type worked out once: a tuple holding plug-in handles and mixed
    parameter vectors is not typed by Numba's fast (C) path, and typing it
    afresh on every kernel call costs ~0.1 ms."""

    def __new__(cls, items):
        self = super().__new__(cls, items)
        from numba.core.typing.typeof import Purpose, typeof
        self.nbtype = typeof(tuple(self), Purpose.argument)
        return self


@typeof_impl.register(ModelTuple)
def _typeof_model(val, c):
    return val.nbtype


def register_handle_class(cls):
    """Make instances of ``cls`` (with an ``nbtype`` attribute) typable."""
    @typeof_impl.register(cls)
    def _typeof(val, c):
        return val.nbtype
    return cls


# the module of each registered plug-in type (meso_ddt.plugins binds them)
_MODULES: dict = {}


def bind(plugin_type: PluginType, module) -> None:
    """Make ``module`` the implementation of ``plugin_type``."""
    _MODULES[plugin_type] = module


def unbind(plugin_type: PluginType) -> None:
    _MODULES.pop(plugin_type, None)


def implementation(plugin_type, fname: str):
    """The attribute ``fname`` of the plug-in module bound to
    ``plugin_type`` (at compile time: the function a kernel calls)."""
    if not isinstance(plugin_type, PluginType):
        raise TypingError(f"{fname}: expected a meso_ddt plug-in handle, got {plugin_type}")
    module = _MODULES.get(plugin_type)
    if module is None:
        raise TypingError(f"{plugin_type} is not a registered meso_ddt plug-in (changed or removed?)")
    return getattr(module, fname)


# ----------------------------------------------------------------------
# closures (protocol: meso_ddt.closures)
def closure_psi_eq(cl, phi, cp):
    """(psi_eq, dpsi_eq/dphi) = (phi - f(phi), 1 - f'(phi))."""
    raise NotImplementedError


def closure_B(cl, psi, cp):
    """Recoverable compaction energy B(psi) (J/kg), Eq. 6."""
    raise NotImplementedError


def closure_dB(cl, psi, cp):
    """(dB/dpsi, d2B/dpsi2) (J/kg)."""
    raise NotImplementedError


def closure_psi_max(cl, cp):
    """Bound of psi = phi - phi_tilde (B' -> inf there)."""
    raise NotImplementedError


@overload(closure_psi_eq)
def _ol_psi_eq(cl, phi, cp):
    fn = implementation(cl, "psi_eq")

    def impl(cl, phi, cp):
        return fn(phi, cp)
    return impl


@overload(closure_B)
def _ol_B(cl, psi, cp):
    fn = implementation(cl, "B")

    def impl(cl, psi, cp):
        return fn(psi, cp)
    return impl


@overload(closure_dB)
def _ol_dB(cl, psi, cp):
    fn = implementation(cl, "dB")

    def impl(cl, psi, cp):
        return fn(psi, cp)
    return impl


@overload(closure_psi_max)
def _ol_psi_max(cl, cp):
    fn = implementation(cl, "psi_max")

    def impl(cl, cp):
        return fn(cp)
    return impl


# ----------------------------------------------------------------------
# solids (protocol: meso_ddt.solids)
def solid_state(so, rho_s, ep):
    """(P_s (Pa), c2 = dP_s/drho_s (m2 s-2)) at solid density rho_s."""
    raise NotImplementedError


def solid_e_cold(so, rho_s, ep):
    """Cold (elastic) energy e_cold(rho_s) (J/kg), zero at rho_s0."""
    raise NotImplementedError


def solid_compressible(so):
    """True if the solid has a cold curve (the transient solver needs one)."""
    raise NotImplementedError


@overload(solid_state)
def _ol_state(so, rho_s, ep):
    fn = implementation(so, "state")

    def impl(so, rho_s, ep):
        return fn(rho_s, ep)
    return impl


@overload(solid_e_cold)
def _ol_e_cold(so, rho_s, ep):
    fn = implementation(so, "e_cold")

    def impl(so, rho_s, ep):
        return fn(rho_s, ep)
    return impl


@overload(solid_compressible)
def _ol_compressible(so):
    flag = bool(implementation(so, "COMPRESSIBLE"))

    def impl(so):
        return flag
    return impl
