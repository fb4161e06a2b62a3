"""The checks a closure or solid plug-in passes on registration
(:mod:`meso_ddt.plugins`): its parameter names are free, and its
functions, called in pure Python at its default parameters, meet the
constraints of docs/closures.md (closures) or of a cold curve (solids). One line
per problem. The package installs :func:`check` into the registry on
import (:func:`meso_ddt.plugins.install_checks`)."""
from __future__ import annotations

import math

import numpy as np

from . import plugins
from .params import CORE_NAMES, Params
from .plugins import PROTOCOL, Plugin
from .spec import ParameterError


def check(plugin: Plugin) -> list:
    """Every registration check of ``plugin``: its parameter names, then
    its closure or solid constraints."""
    clash = [p for p in plugin.parameters if p in CORE_NAMES]
    if clash:
        return [f"{plugin.kind} {plugin.name!r}: parameter names {clash} are Params fields already"]
    return check_closure(plugin) if plugin.kind == "closure" else check_solid(plugin)


def _py(module, fname):
    fn = getattr(module, fname)
    return getattr(fn, "py_func", fn)


def _default_params(kind, plugin):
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


plugins.install_checks(check)
