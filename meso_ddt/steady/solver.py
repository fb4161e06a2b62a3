"""Steady wave-frame solver: orchestration of the Numba particle-path kernel
(:mod:`meso_ddt.steady.path`) and the SciPy method-of-lines path
(:mod:`meso_ddt.steady.mol`), returning ``xarray.Dataset``s (DESIGN 2, 6).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import xarray as xr

from .. import localization as loc
from ..model import Model, model_for
from ..output import global_attrs, var_attrs
from ..params import DEFAULT, Params, ParameterError
from ..sphere import make_grid
from . import path
from .endstate import EndState, end_state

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


@dataclass(frozen=True)
class SteadyOptions:
    """Numerical options of the steady solver.

    N: radial cells of the sphere; t_obs: particle time followed after the
    front (phi mid-level) passes (s); T_cut: stop and call it ignition once
    T_hat exceeds this (K); rtol, atol (K): TR-BDF2 error tolerances;
    h0, h_min, h_max: initial, smallest and largest sphere step (s);
    jh: bulk RK4 sub-steps keep |J| h <= jh; start_offset: the path starts
    at phi0 (1 + start_offset) (the start phi0 is an equilibrium).
    """

    N: int = 100
    t_obs: float = 200e-6
    T_cut: float = 1500.0
    rtol: float = 1e-4
    atol: float = 1e-3
    h0: float = 1e-9
    h_min: float = 1e-18
    h_max: float = 5e-6
    max_steps: int = 2_000_000
    newton_tol: float = 1e-10
    jh: float = 0.1
    start_offset: float = 1.1e-4

    def check(self) -> list[str]:
        e = []
        if int(self.N) != self.N or self.N < 2:
            e.append(f"N = {self.N!r} is out of range: must be an integer >= 2")
        for name in ("t_obs", "rtol", "atol", "h0", "h_min", "h_max", "newton_tol", "jh", "start_offset"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                e.append(f"{name} = {v!r} is out of range: must be > 0")
        if not (isinstance(self.T_cut, (int, float)) and self.T_cut > 0):
            e.append(f"T_cut = {self.T_cut!r} is out of range: must be > 0 K")
        return e


def _options(N, opts) -> SteadyOptions:
    unknown = [k for k in opts if k not in SteadyOptions.__dataclass_fields__]
    if unknown:
        raise ParameterError([f"unknown solver option {k!r}: allowed are "
                              f"{', '.join(SteadyOptions.__dataclass_fields__)}" for k in unknown])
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


def setup(u_p: float, params: Params, N: int, start_offset: float) -> PathProblem:
    errs = loc.check_geometry(params)
    if errs:
        raise ParameterError(errs)
    es = end_state(u_p, params)
    model = model_for(params)
    if model.compressible:
        c_s0 = float(model.c_s(params.rho_s0))
        if es.D >= 0.95 * c_s0:
            raise ParameterError([
                f"u_p = {u_p!r} m/s gives D = {es.D:.1f} m/s: the steady compaction wave "
                f"needs D < 0.95 c_s0 = {0.95 * c_s0:.1f} m/s ({params.solid} solid)"])
    r_o = loc.r_o(params)
    grid = make_grid(N, r_o, params.alpha)
    sig0 = (loc.r_c0(params) / r_o) ** 3
    bc = np.array([es.D, params.rho_s0 * params.phi0, params.mu_c, params.P_Y, params.rho_s0, sig0,
                   es.phi_f, params.phi0])
    return PathProblem(params, es, grid, bc, model, params.phi0 * (1.0 + start_offset),
                       0.5 * (params.phi0 + es.phi_f))


def run_path(prob: PathProblem, inert: bool, o: SteadyOptions, record: bool):
    """Call the Numba kernel; returns (status, scalars, rec_b, rec_T, rec_L)."""
    from ..sphere import settings
    p = prob.params
    sp = settings(p, inert=inert, T_cut=o.T_cut, maxit=25, tol=o.newton_tol, max_level=0, rtol=o.rtol,
                  atol=o.atol)
    ct = np.zeros(path.N_CT)
    ct[path.CT_T_INIT] = p.T0
    ct[path.CT_PHI_START] = prob.phi_start
    ct[path.CT_PHI_MID] = prob.phi_mid
    ct[path.CT_T_OBS] = o.t_obs
    ct[path.CT_H0], ct[path.CT_H_MIN], ct[path.CT_H_MAX] = o.h0, o.h_min, o.h_max
    ct[path.CT_MAX_STEPS] = o.max_steps
    ct[path.CT_RECORD] = 1.0 if record else 0.0
    ct[path.CT_JH] = o.jh
    return path.march(prob.grid.g, sp, prob.bc, prob.model.m, ct)


def solve(u_p: float, params: Params | None = None, inert: bool = False, N: int = 100,
          method: str = "numba", record: bool = True, **opts) -> xr.Dataset:
    """Steady compaction wave for piston speed ``u_p`` (m/s) with one
    hot-spot sphere followed along a particle path (paper Eqs. 22-25).

    Returns an ``xarray.Dataset`` on ``xi`` (m, wave frame; only differences
    are physical) and ``r`` (m) in the schema of DESIGN 6, with attributes
    ``status`` (0 done, 1/2 ignited, <0 failure), ``message``, ``ignited``,
    the end state (``D``, ``phi_f``, ``P_s_f``) and peaks (``T_hat_peak``,
    ``S_hat_peak``...). ``method`` is ``"numba"`` (adaptive TR-BDF2, exact
    deposition) or ``"scipy"`` (method of lines with ``solve_ivp``).
    A step that cannot converge raises :class:`SteadySolverError`.
    """
    params = DEFAULT if params is None else params
    o = _options(N, opts)
    if method == "scipy":
        from .mol import solve_mol
        return solve_mol(u_p, params, inert, o, record)
    if method != "numba":
        raise ParameterError([f"method = {method!r} is not allowed: must be one of 'numba', 'scipy'"])
    prob = setup(u_p, params, o.N, o.start_offset)
    status, scal, rb, rT, rL = run_path(prob, inert, o, record)
    if status < 0:
        raise SteadySolverError(f"u_p = {u_p} m/s: {STATUS_MESSAGES[status]} "
                                f"(t = {scal[0]:.6g} s, h = {scal[12]:.3g} s)")
    info = dict(status=int(status), t_end=scal[0], t_front=scal[1], T_hat_peak=scal[2],
                t_peak=scal[3], xi_peak=scal[4], S_hat_peak=params.rho_s0 * scal[5],
                phi_at_S_hat_peak=scal[6], t_ignition=scal[7], xi_ignition=scal[8],
                n_steps=int(scal[9]), n_rejected=int(scal[10]), n_newton=int(scal[11]))
    return build_dataset(prob, inert, o, info, rb, rT, rL, method="numba")


def ignites(u_p: float, params: Params, N: int = 100, method: str = "numba", **opts) -> bool:
    """True if the steady wave at ``u_p`` ignites its hot spot (DESIGN 1.6)."""
    if method == "scipy":
        ds = solve(u_p, params, inert=False, N=N, method="scipy", record=False, **opts)
        return bool(ds.attrs["ignited"])
    o = _options(N, opts)
    prob = setup(u_p, params, o.N, o.start_offset)
    status, scal, *_ = run_path(prob, False, o, False)
    if status < 0:
        raise SteadySolverError(f"u_p = {u_p} m/s: {STATUS_MESSAGES[status]} "
                                f"(t = {scal[0]:.6g} s, h = {scal[12]:.3g} s)")
    return status in (path.ST_IGNITED_LAM, path.ST_IGNITED_TCUT)


def build_dataset(prob: PathProblem, inert: bool, o: SteadyOptions, info: dict,
                  rb, rT, rL, method: str) -> xr.Dataset:
    """Assemble the steady Dataset from the kernel's records (columns of
    :func:`meso_ddt.steady.path.march`)."""
    p, es, g = prob.params, prob.es, prob.grid
    cl = prob.model
    t, xi, phi, E, sig, rho_s, P_s, dEdt = (rb[:, j] for j in range(8))
    r_o = g.r_o
    r_c = r_o * np.cbrt(np.minimum(sig, 1.0))
    rho = rho_s * phi
    v = -prob.bc[1] * es.D / rho
    phi_tilde = cl.f(phi)
    data = {
        "t": ("xi", t), "phi": ("xi", phi), "phi_tilde": ("xi", phi_tilde),
        "rho": ("xi", rho), "rho_s": ("xi", rho_s), "u": ("xi", v + es.D),
        "P": ("xi", phi * P_s), "P_s": ("xi", P_s), "beta": ("xi", cl.beta_eq(phi, rho_s)),
        "e_diss": ("xi", E), "r_c": ("xi", r_c),
        "S_hat": ("xi", p.rho_s0 * dEdt / np.minimum(sig, 1.0)),
        "n": ("xi", loc.grain_density(phi, p)), "n_c": ("xi", loc.site_density(phi, p)),
        "T": ("xi", rb[:, 11]), "lam": ("xi", rb[:, 10]),
        "T_hat_centre": ("xi", rb[:, 8]), "T_hat_max": ("xi", rb[:, 9]),
    }
    if rT.shape[1] == g.N:
        data["T_hat"] = (("xi", "r"), rT)
        data["lam_hat"] = (("xi", "r"), rL)
    data = {k: (dims, val, var_attrs(k)) for k, (dims, val) in data.items()}
    ds = xr.Dataset(data, coords={"xi": ("xi", xi, var_attrs("xi")), "r": ("r", g.r, var_attrs("r"))})
    ignited = info["status"] in (path.ST_IGNITED_LAM, path.ST_IGNITED_TCUT)
    from ..tomlio import params_toml
    attrs = global_attrs("meso_ddt steady compaction wave", params_toml(p))
    attrs.update(u_p=es.u_p, D=es.D, phi_f=es.phi_f, P_s_f=es.P_s_f, rho_s_f=es.rho_s_f,
                 solid=p.solid, inert=int(inert), ignited=int(ignited), method=method,
                 message=STATUS_MESSAGES[info["status"]], N=g.N, r_o=r_o,
                 r_c0=loc.r_c0(p), t_obs=o.t_obs, T_cut=o.T_cut, rtol=o.rtol, atol=o.atol)
    attrs.update({k: v for k, v in info.items()})
    ds.attrs = attrs
    return ds


def warm(params: Params) -> None:
    """Compile (or load) the steady kernels for the closure and solid of
    ``params``: one short inert path."""
    solve(85.6, params, inert=True, N=4, record=False, t_obs=1e-6)
