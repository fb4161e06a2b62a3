"""What a steady solve is, whichever path solves it: options, the problem
set-up (end state, grid, boundary vector), status messages and the
Dataset built from the records (docs/model.md, section 7; docs/output.md). Shared by the Numba path
(:mod:`~meso_ddt.steady.solver`) and the method of lines
(:mod:`~meso_ddt.steady.mol`), so neither imports the other's module.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from .. import localization as loc
from ..model import Model, model_for
from ..output import global_attrs, scalar_vars, split_results, var_attrs
from ..params import Params, ParameterError
from ..spec import Spec, field, specs_of, unknown_name
from ..sphere import make_grid
from ..tomlio import params_toml
from . import path
from .endstate import EndState, end_state

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr

STATUS_MESSAGES = {
    path.ST_DONE: "followed the particle to t_front + t_obs: no ignition",
    path.ST_IGNITED_LAM: "ignited: volume-averaged lam reached 0.5",
    path.ST_IGNITED_TCUT: "ignited: T_hat passed T_cut",
    path.ST_STEP_FAIL: "step failure: the step size fell below h_min (Newton or error test)",
    path.ST_MAX_STEPS: "step failure: max_steps exceeded",
    path.ST_NO_FRONT: "step failure: the particle did not reach the wave within 1 s",
}


class SteadySolverError(RuntimeError):
    """The steady solver could not follow the particle (never 'no ignition')."""


def _positive(units, long_name, default, kind="float"):
    return field(Spec(units, long_name, 0.0, kind=kind, default=default))


@dataclass(frozen=True)
class SteadyOptions:
    """Numerical options of the steady solver (each field's Spec gives its
    units and range).

    N: radial cells of the sphere; t_obs: particle time followed after the
    front (phi mid-level) passes (s); T_cut: stop and call it ignition once
    T_hat exceeds this (K); rtol, atol (K): TR-BDF2 error tolerances;
    h0, h_min, h_max: initial, smallest and largest sphere step (s);
    jh: bulk RK4 sub-steps keep |J| h <= jh; start_offset: the path starts
    at phi0 (1 + start_offset) (the start phi0 is an equilibrium).
    """

    N: int = field(Spec("1", "radial cells of the sphere", 2, None, False, kind="int", default=100))
    t_obs: float = _positive("s", "particle time followed after the front", 200e-6)
    T_cut: float = _positive("K", "ignition temperature cut-off", 1500.0)
    rtol: float = _positive("1", "relative error tolerance", 1e-4)
    atol: float = _positive("K", "absolute error tolerance", 1e-3)
    h0: float = _positive("s", "initial sphere step", 1e-9)
    h_min: float = _positive("s", "smallest sphere step", 1e-18)
    h_max: float = _positive("s", "largest sphere step", 5e-6)
    max_steps: int = _positive("1", "most steps", 2_000_000, kind="int")
    newton_tol: float = _positive("1", "Newton tolerance", 1e-10)
    jh: float = _positive("1", "bulk RK4 sub-steps keep |J| h below this", 0.1)
    start_offset: float = _positive("1", "relative offset of the path's start from phi0", 1.1e-4)

    def check(self) -> list[str]:
        """One line per option out of its range."""
        return [m for name, sp in specs_of(SteadyOptions).items()
                if (m := sp.check(name, getattr(self, name)))]


def _options(N, opts) -> SteadyOptions:
    specs = specs_of(SteadyOptions)
    unknown = [k for k in opts if k not in specs]
    if unknown:
        raise ParameterError([unknown_name(k, specs, "solver option") for k in unknown])
    o = replace(SteadyOptions(), N=N, **opts)
    errs = o.check()
    if errs:
        raise ParameterError(errs)
    return o


@dataclass(frozen=True)
class PathProblem:
    """Everything the kernels need for one particle path (arrays and floats)."""

    params: Params
    es: EndState
    grid: object
    bc: np.ndarray
    model: Model
    phi_start: float
    phi_mid: float


D_OVER_C_MAX = 0.95        # the steady compaction wave must stay subsonic: D < 0.95 c_s0


def max_speed(params: Params) -> float:
    """The highest piston speed (m/s) the steady solver admits for
    ``params``: inf for an incompressible solid, else the u_p at which
    D = 0.95 c_s0 (the bracket is found by doubling, then brentq)."""
    from scipy.optimize import brentq
    model = model_for(params)
    if not model.compressible:
        return float("inf")
    limit = D_OVER_C_MAX * float(model.c_s(params.rho_s0))

    def excess(u):
        try:
            return end_state(u, params).D - limit
        except (ParameterError, ValueError, ArithmeticError):
            return 1.0                  # no end state there: beyond the admissible range
    lo, hi = 1.0, 2.0
    while excess(hi) < 0.0:
        lo, hi = hi, 2.0 * hi
        if hi > 1e6:
            return float("inf")
    return float(brentq(excess, lo, hi, xtol=1e-9, rtol=1e-12))


def setup(u_p: float, params: Params, N: int, start_offset: float, share: float = 1.0) -> PathProblem:
    """The path problem at ``u_p`` (m/s) for monodisperse ``params``; ``share``
    is a size class's share a_k of the specific dissipation (:mod:`meso_ddt.classes`)."""
    errs = loc.check_geometry(params)
    if errs:
        raise ParameterError(errs)
    es = end_state(u_p, params)
    model = model_for(params)
    if model.compressible:
        c_s0 = float(model.c_s(params.rho_s0))
        if es.D >= D_OVER_C_MAX * c_s0:
            raise ParameterError([
                f"u_p = {u_p!r} m/s gives D = {es.D:.1f} m/s: the steady compaction wave "
                f"needs D < 0.95 c_s0 = {D_OVER_C_MAX * c_s0:.1f} m/s ({params.solid} solid), "
                f"that is u_p < {max_speed(params):.2f} m/s"])
    r_o = loc.r_o(params)
    grid = make_grid(N, r_o, params.alpha)
    sig0 = (loc.r_c0(params) / r_o) ** 3
    bc = np.array([es.D, params.rho_s0 * params.phi0, params.mu_c, params.P_Y, params.rho_s0, sig0,
                   es.phi_f, params.phi0, share])
    return PathProblem(params, es, grid, bc, model, params.phi0 * (1.0 + start_offset),
                       0.5 * (params.phi0 + es.phi_f))


def run_path(prob: PathProblem, inert: bool, o: SteadyOptions, record: bool):
    """Call the Numba kernel; returns (status, scalars, rec_b, rec_T, rec_L)."""
    from ..sphere import settings
    from ..sphere.layout import SP_MELT
    p = prob.params
    sp = settings(p, inert=inert, T_cut=o.T_cut, maxit=25, tol=o.newton_tol, max_level=0, rtol=o.rtol,
                  atol=o.atol, melt_ok=True)
    ct = np.zeros(path.N_CT)
    ct[path.CT_T_INIT] = p.T0
    ct[path.CT_PHI_START] = prob.phi_start
    ct[path.CT_PHI_MID] = prob.phi_mid
    ct[path.CT_T_OBS] = o.t_obs
    ct[path.CT_H0], ct[path.CT_H_MIN], ct[path.CT_H_MAX] = o.h0, o.h_min, o.h_max
    ct[path.CT_MAX_STEPS] = o.max_steps
    ct[path.CT_RECORD] = 1.0 if record else 0.0
    ct[path.CT_JH] = o.jh
    march = path.march_melt if sp[SP_MELT] != 0.0 else path.march
    return march(prob.grid.g, sp, prob.bc, prob.model.m, ct)


def accepted_rows(t: np.ndarray) -> np.ndarray:
    """Rows of the kernel's records that are accepted steps: the kernel
    records its state before every attempt, so a rejected attempt repeats
    the row before it (same particle time ``t``, s); the first row and every
    row with a later time are kept (none of none: an unrecorded solve)."""
    return np.concatenate([np.ones(min(t.size, 1), dtype=bool), np.diff(t) > 0.0])


MELT_RESULTS = ("f_melt_peak", "r_melt_peak")     # results of a steady file with melting on


def melt_vars(rb, r_o: float, c_v: float) -> dict:
    """The melting variables along the path (docs/melting.md) from the
    record columns 12-14 of :func:`meso_ddt.steady.path.march`: melt
    fraction averaged over the sphere, molten radius (m) and the Eq. 5
    dissipation withheld from molten material by ``melt = cap`` (J/kg)."""
    return {"f_melt": ("xi", rb[:, 12]), "r_melt": ("xi", r_o * rb[:, 13]),
            "e_withheld": ("xi", c_v * rb[:, 14])}


def build_dataset(prob: PathProblem, inert: bool, o: SteadyOptions, info: dict,
                  rb, rT, rL, method: str) -> xr.Dataset:
    """Assemble the steady Dataset from the kernel's records (columns of
    :func:`meso_ddt.steady.path.march`), accepted steps only, so ``xi`` is
    strictly decreasing; results as 0-d variables, settings as attributes
    (:mod:`meso_ddt.output`)."""
    import xarray as xr
    p, es, g = prob.params, prob.es, prob.grid
    cl = prob.model
    keep = accepted_rows(rb[:, 0])
    rb, rT, rL = rb[keep], rT[keep], rL[keep]
    t, xi, phi, E, sig, rho_s, P_s, dEdt = (rb[:, j] for j in range(8))
    r_o = g.r_o
    r_c = r_o * np.cbrt(np.minimum(sig, 1.0))
    rho = rho_s * phi
    v = -prob.bc[1] * es.D / rho
    phi_tilde = cl.f(phi)
    data = {
        "t_particle": ("xi", t), "phi": ("xi", phi), "phi_tilde": ("xi", phi_tilde),
        "rho": ("xi", rho), "rho_s": ("xi", rho_s), "u": ("xi", v + es.D),
        "P": ("xi", phi * P_s), "P_s": ("xi", P_s), "beta": ("xi", cl.beta_eq(phi, rho_s)),
        "e_diss": ("xi", E), "r_c": ("xi", r_c),
        "S_hat": ("xi", p.rho_s0 * dEdt / np.minimum(sig, 1.0)),
        "n": ("xi", loc.grain_density(phi, p)), "n_c": ("xi", loc.site_density(phi, p)),
        "T": ("xi", rb[:, 11]), "lam": ("xi", rb[:, 10]),
        "T_hat_centre": ("xi", rb[:, 8]), "T_hat_max": ("xi", rb[:, 9]),
    }
    if p.melt != "off" and rb.shape[1] > 12:
        data.update(melt_vars(rb, r_o, p.c_v))
    if rT.shape[1] == g.N:
        data["T_hat"] = (("xi", "r"), rT)
        data["lam_hat"] = (("xi", "r"), rL)
    data = {k: (dims, val, var_attrs(k, "steady")) for k, (dims, val) in data.items()}
    ignited = info["status"] in (path.ST_IGNITED_LAM, path.ST_IGNITED_TCUT)
    values = dict(u_p=es.u_p, D=es.D, phi_f=es.phi_f, P_s_f=es.P_s_f, rho_s_f=es.rho_s_f,
                  solid=p.solid, inert=int(inert), ignited=int(ignited), method=method,
                  message=STATUS_MESSAGES[info["status"]], N=g.N, r_o=r_o,
                  r_c0=loc.r_c0(p), t_obs=o.t_obs, T_cut=o.T_cut, rtol=o.rtol, atol=o.atol, **info)
    melt_peaks = {k: values.pop(k) for k in MELT_RESULTS if k in values}
    results, settings = split_results(values, "steady")
    data.update(scalar_vars({**results, **melt_peaks}, "steady"))
    ds = xr.Dataset(data, coords={"xi": ("xi", xi, var_attrs("xi")), "r": ("r", g.r, var_attrs("r"))})
    ds.attrs = {**global_attrs("meso_ddt steady compaction wave", params_toml(p)), **settings}
    return ds
