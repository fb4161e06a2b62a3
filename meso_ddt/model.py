"""The kernel factory: the (closure, solid) pair of a :class:`Params` as
the kernels receive it, and its Python face.

``Model(params).m`` is the tuple ``(closure handle, cp, solid handle, ep)``
that every model-dependent kernel takes (:mod:`meso_ddt.material`); Numba
compiles each kernel once per pair of plug-ins (and keeps it in its disk
cache), whatever the parameter values; the steady kernels are compiled
ahead of a run by :func:`meso_ddt.steady.solver.warm`. The methods ``f``,
``beta``, ``P_s``, ... evaluate the same formulas on NumPy arrays (or
scalars) for orchestration code.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import material as mat
from . import plugins
from .dispatch import ModelTuple
from .params import Params


class Model:
    """The closure and solid of ``params`` (SI units throughout)."""

    def __init__(self, params: Params):
        self.params = params
        self.closure = plugins.get("closure", params.closure)
        self.solid = plugins.get("solid", params.solid)
        self.cp = self.closure.vector(params)
        self.ep = self.solid.vector(params)
        self.m = ModelTuple((self.closure, self.cp, self.solid, self.ep))

    @property
    def builtin(self) -> bool:
        return self.closure.builtin and self.solid.builtin

    @property
    def compressible(self) -> bool:
        return self.solid.compressible

    # Python face ------------------------------------------------------
    def evaluate(self, phi, phi_tilde=None, rho_s=None) -> np.ndarray:
        """``material.evaluate`` rows (``EV_*``) at broadcast arrays."""
        phi = np.asarray(phi, dtype=float)
        pt = phi if phi_tilde is None else np.asarray(phi_tilde, dtype=float)
        rs = self.params.rho_s0 if rho_s is None else rho_s
        a, b, c = (np.array(x, dtype=float).ravel() for x in np.broadcast_arrays(phi, pt, np.asarray(rs, dtype=float)))
        shape = np.broadcast_shapes(np.shape(phi), np.shape(pt), np.shape(rs))
        out = np.empty((mat.N_EV, a.size))
        mat.evaluate(self.m, a, b, c, out)
        return out.reshape((mat.N_EV,) + shape)

    def _row(self, row, *args):
        v = self.evaluate(*args)[row]
        return float(v) if v.ndim == 0 else v

    def f(self, phi):
        """Equilibrium no-load volume fraction."""
        return self._row(mat.EV_F, phi)

    def fprime(self, phi):
        return self._row(mat.EV_FPRIME, phi)

    def B(self, phi, phi_tilde):
        """Recoverable energy (J/kg)."""
        return self._row(mat.EV_B, phi, phi_tilde)

    def beta(self, phi, phi_tilde, rho_s):
        """Intragranular stress (Pa)."""
        return self._row(mat.EV_BETA, phi, phi_tilde, rho_s)

    def beta_eq(self, phi, rho_s=None):
        """beta on the equilibrium branch (Pa)."""
        return self._row(mat.EV_BETA_EQ, phi, None, rho_s)

    def P_s(self, rho_s):
        """Solid pressure of the cold curve (Pa)."""
        return self._row(mat.EV_P_S, self.params.phi0, None, rho_s)

    def c2(self, rho_s):
        """dP_s/drho_s (m2 s-2)."""
        return self._row(mat.EV_C2, self.params.phi0, None, rho_s)

    def c_s(self, rho_s):
        """Solid sound speed (m/s)."""
        return np.sqrt(self.c2(rho_s))

    def e_cold(self, rho_s):
        """Cold energy (J/kg)."""
        return self._row(mat.EV_E_COLD, self.params.phi0, None, rho_s)


@lru_cache(maxsize=64)
def model_for(params: Params) -> Model:
    """The :class:`Model` of ``params`` (memoized; Params are immutable)."""
    return Model(params)
