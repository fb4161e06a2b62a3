"""Steady wave-frame solver: orchestration of the Numba particle-path kernel
(:mod:`meso_ddt.steady.path`) and the SciPy method-of-lines path
(:mod:`meso_ddt.steady.mol`), returning ``xarray.Dataset``s (docs/model.md, section 7; docs/output.md).
"""
from __future__ import annotations

from typing import TYPE_CHECKING


from ..classes import is_polydisperse
from ..params import DEFAULT, Params, ParameterError
from . import classes, path
from .problem import (STATUS_MESSAGES, PathProblem, SteadyOptions, SteadySolverError, _options,  # noqa: F401
                      build_dataset, run_path, setup)

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr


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
    With size classes (``params.size_classes`` or ``R_sigma > 0``) one
    sphere per class follows the path (:mod:`meso_ddt.steady.classes`,
    docs/size_classes.md).
    """
    params = DEFAULT if params is None else params
    o = _options(N, opts)
    classes.check_method(params, method)
    if is_polydisperse(params):
        return classes.solve(u_p, params, inert, o, record)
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
    """True if the steady wave at ``u_p`` ignites its hot spot (docs/model.md,
    section 6); with size classes, a class of mass fraction >= 0.01."""
    classes.check_method(params, method)
    if method == "scipy":
        ds = solve(u_p, params, inert=False, N=N, method="scipy", record=False, **opts)
        from ..output import result
        return bool(result(ds, "ignited"))
    o = _options(N, opts)
    if is_polydisperse(params):
        return classes.ignites(u_p, params, o)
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
