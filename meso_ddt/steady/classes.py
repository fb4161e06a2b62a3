"""Grain-size classes along the steady wave (docs/size_classes.md): one
hot-spot sphere per class, the bulk shared.

The steady bulk (phi, the Eq. 5 dissipation ``e_diss``) does not depend
on the spheres or on the grain radius (Eqs. 22-25), so every class follows
the same particle path: class k is the monodisperse path of radius R_k
(its own ``r_o``, ``r_c0``) whose dissipation is ``a_k e_diss``
(:mod:`meso_ddt.classes`; ``BC_SHARE`` of :mod:`~meso_ddt.steady.path`),
marched by the same kernel. The bed ignites when a class with
``w_k >= 0.01`` ignites; its reaction progress is ``sum w_k lam_k``.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import classes as cl
from .. import localization as loc
from ..output import var_attrs
from ..params import ParameterError
from ..tomlio import params_toml
from . import path
from .problem import STATUS_MESSAGES, SteadySolverError, accepted_rows, build_dataset, run_path, setup

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray
    import xarray as xr

IGNITED = (path.ST_IGNITED_LAM, path.ST_IGNITED_TCUT)


def classes_of(params):
    """[(Params of class k, a_k)], R_k (m), w_k, a_k of polydisperse ``params``."""
    R, w = cl.size_classes(params)
    a = cl.shares(params, R, w)
    return [(cl.class_params(params, R[k]), float(a[k])) for k in range(R.size)], R, w, a


def _march(u_p, pk, a_k, inert, o, record):
    prob = setup(u_p, pk, o.N, o.start_offset, a_k)
    status, scal, rb, rT, rL = run_path(prob, inert, o, record)
    if status < 0:
        raise SteadySolverError(f"u_p = {u_p} m/s, size class R = {pk.R:g} m: {STATUS_MESSAGES[status]} "
                                f"(t = {scal[0]:.6g} s, h = {scal[12]:.3g} s)")
    return prob, int(status), scal, rb, rT, rL


def ignites(u_p: float, params, o) -> bool:
    """True if a class with ``w_k >= 0.01`` ignites on the steady wave at
    ``u_p`` (m/s); classes of the same R and share are marched once."""
    runs, R, w, a = classes_of(params)
    seen = set()
    for k in np.flatnonzero(cl.tested(w)):
        key = (R[k], a[k])
        if key in seen:
            continue
        seen.add(key)
        if _march(u_p, runs[k][0], runs[k][1], False, o, False)[1] in IGNITED:
            return True
    return False


def _marches(u_p, runs, inert, o, record) -> list:
    """The march of every class (classes of the same R and share once)."""
    out, done = [], {}
    for pk, a_k in runs:
        key = (pk.R, a_k)
        if key not in done:
            done[key] = _march(u_p, pk, a_k, inert, o, record)
        out.append(done[key])
    return out


def _dataset(run, inert, o) -> xr.Dataset:
    """The steady Dataset of one class's march (its own ``e_diss``, ``r_c``,
    ``S_hat``: the class's share of the dissipation)."""
    prob, st, sc, rb, rT, rL = run
    p = prob.params
    info = dict(status=st, t_end=sc[0], t_front=sc[1], T_hat_peak=sc[2], t_peak=sc[3], xi_peak=sc[4],
                S_hat_peak=p.rho_s0 * sc[5], phi_at_S_hat_peak=sc[6], t_ignition=sc[7],
                xi_ignition=sc[8], n_steps=int(sc[9]), n_rejected=int(sc[10]), n_newton=int(sc[11]))
    if p.melt != "off":
        info.update(f_melt_peak=sc[13], r_melt_peak=sc[14] * prob.grid.r_o)
    ds = build_dataset(prob, inert, o, info, rb, rT, rL, method="numba")
    ds.attrs["share"] = float(prob.bc[path.BC_SHARE])
    return ds


def class_datasets(u_p: float, params, inert: bool = False, N: int = 100, **opts) -> list:
    """One steady Dataset per size class of ``params`` (each the class's
    own path: its ``e_diss`` is ``a_k`` times the bed's; attribute ``share``
    = a_k), for checking the classes one by one (docs/size_classes.md)."""
    from .problem import _options
    o = _options(N, opts)
    runs = classes_of(params)[0]
    return [_dataset(r, inert, o) for r in _marches(u_p, runs, inert, o, True)]


def _main_class(status, scal, w) -> int:
    """The class the file's profiles show: the first to ignite (earliest
    particle time) among the tested ones, else the hottest (peak centre
    T_hat); the lowest index on a tie."""
    test = cl.tested(w)
    ign = [k for k in range(w.size) if test[k] and status[k] in IGNITED]
    if ign:
        return min(ign, key=lambda k: (scal[k][7], k))
    cand = [k for k in range(w.size) if test[k]] or list(range(w.size))
    return max(cand, key=lambda k: (scal[k][2], -k))


def solve(u_p: float, params, inert: bool, o, record: bool) -> xr.Dataset:
    """The steady Dataset of a polydisperse bed (docs/size_classes.md): the
    bulk and sphere profiles of the main class (:func:`_main_class`), the
    bed's ``lam`` as the mass average over classes, grain densities ``n``,
    ``n_c`` of the mixture, and per class (dimension ``size_class``,
    coordinates ``R``, ``w``) its share and peaks; ``ignited_class`` the
    index of the class that ignited the bed (-1: none)."""
    runs, R, w, a = classes_of(params)
    out = _marches(u_p, runs, inert, o, record)
    status = [r[1] for r in out]
    scal = [r[2] for r in out]
    m = _main_class(status, scal, w)
    ds = _dataset(out[m], inert, o)
    ds.attrs["config"] = params_toml(params)
    ds.attrs.pop("share", None)        # per class below
    t = ds["t_particle"].values
    lam = np.zeros(t.size)
    n = np.zeros(t.size)
    phi = ds["phi"].values
    for k, r in enumerate(out):
        lam_k = ds["lam"].values if k == m else _class_lam(r[3], t)
        lam = lam + w[k] * lam_k
        n = n + w[k] * loc.grain_density(phi, runs[k][0])
    ds["lam"] = ("xi", lam, var_attrs("lam", "steady") | {"long_name": "bed reaction progress: mass average "
                                                            "over size classes of the sphere volume averages"})
    ds["n"] = ("xi", n, var_attrs("n"))
    ds["n_c"] = ("xi", 0.5 * params.gamma * n, var_attrs("n_c"))
    ign = [k for k in range(w.size) if cl.tested(w)[k] and status[k] in IGNITED]
    per = {
        "share": a,
        "class_r_o": np.array([loc.r_o(pk) for pk, _ in runs]),
        "class_r_c0": np.array([loc.r_c0(pk) for pk, _ in runs]),
        "class_ignited": np.array([int(s in IGNITED) for s in status], dtype=np.int8),
        "class_T_hat_peak": np.array([s[2] for s in scal]),
        "class_xi_peak": np.array([s[4] for s in scal]),
        "class_S_hat_peak": np.array([params.rho_s0 * s[5] for s in scal]),
        "class_t_ignition": np.array([s[7] for s in scal]),
        "class_xi_ignition": np.array([s[8] for s in scal]),
    }
    for k, v in per.items():
        ds[k] = ("size_class", v, var_attrs(k, "steady"))
    ds["ignited_class"] = ((), np.int32(m if ign else -1), var_attrs("ignited_class"))
    ds = ds.assign_coords(size_class=("size_class", np.arange(w.size, dtype=np.int32), var_attrs("size_class")),
                          R=("size_class", R, var_attrs("R")), w=("size_class", w, var_attrs("w")))
    ds.attrs["partition"] = params.partition
    return ds


def _class_lam(rb, t) -> np.ndarray:
    """A class's volume-averaged lam (record column 10) at particle times
    ``t`` (s), linear in its accepted steps (held at its last value after
    its end, as a burnt or inert sphere stays)."""
    if rb.shape[0] == 0:            # an unrecorded solve (record=False): no profiles
        return np.full(t.size, np.nan)
    keep = accepted_rows(rb[:, 0])
    return np.interp(t, rb[keep, 0], rb[keep, 10])


def check_method(params, method: str) -> None:
    """Size classes run on the Numba path only."""
    if method != "numba" and cl.is_polydisperse(params):
        raise ParameterError([f"method = {method!r} is not allowed with size classes: the steady solver "
                              "marches them on the 'numba' path (docs/size_classes.md)"])


__all__ = ["solve", "ignites", "classes_of", "class_datasets", "check_method", "IGNITED"]
