"""Steady wave-frame solver: orchestration of the Numba particle-path kernel
(:mod:`meso_ddt.steady.path`) and the SciPy method-of-lines path
(:mod:`meso_ddt.steady.mol`), returning ``xarray.Dataset``s (docs/model.md, section 7; docs/output.md).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..params import DEFAULT, Params, ParameterError
from . import path
from .problem import (STATUS_MESSAGES, PathProblem, SteadyOptions, SteadySolverError, _options,  # noqa: F401
                      build_dataset, setup)

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr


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


def solve(u_p: float, params: Params | None = None, inert: bool = False, N: int = 100,
          method: str = "numba", record: bool = True, **opts) -> xr.Dataset:
    """Steady compaction wave for piston speed ``u_p`` (m/s) with one
    hot-spot sphere followed along a particle path (paper Eqs. 22-25).

    Returns an ``xarray.Dataset`` on ``xi`` (m, wave frame; only differences
    are physical) and ``r`` (m) in the schema of docs/output.md, with attributes
    ``status`` (0 done, 1/2 ignited, <0 failure), ``message``, ``ignited``,
    the end state (``D``, ``phi_f``, ``P_s_f``) and peaks (``T_hat_peak``,
    ``S_hat_peak``...). ``method`` is ``"numba"`` (adaptive TR-BDF2, exact
    deposition) or ``"scipy"`` (method of lines with ``solve_ivp``).
    A step that cannot converge raises :class:`SteadySolverError`.
    """
    params = DEFAULT if params is None else params
    o = _options(N, opts)
    if method == "scipy":
        from .mol import solve_mol      # SciPy is imported only when asked for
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
    if params.melt != "off":
        info.update(f_melt_peak=scal[13], r_melt_peak=scal[14] * prob.grid.r_o)
    return build_dataset(prob, inert, o, info, rb, rT, rL, method="numba")


def ignites(u_p: float, params: Params, N: int = 100, method: str = "numba", **opts) -> bool:
    """True if the steady wave at ``u_p`` ignites its hot spot (docs/model.md, section 6)."""
    if method == "scipy":
        ds = solve(u_p, params, inert=False, N=N, method="scipy", record=False, **opts)
        from ..output import result
        return bool(result(ds, "ignited"))
    o = _options(N, opts)
    prob = setup(u_p, params, o.N, o.start_offset)
    status, scal, *_ = run_path(prob, False, o, False)
    if status < 0:
        raise SteadySolverError(f"u_p = {u_p} m/s: {STATUS_MESSAGES[status]} "
                                f"(t = {scal[0]:.6g} s, h = {scal[12]:.3g} s)")
    return status in (path.ST_IGNITED_LAM, path.ST_IGNITED_TCUT)


def warm(params: Params) -> None:
    """Compile (or load) the steady kernels for the closure and solid of
    ``params``: one short inert path."""
    solve(85.6, params, inert=True, N=4, record=False, t_obs=1e-6)
