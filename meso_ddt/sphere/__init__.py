"""Hot-spot sphere: radial finite volumes and an implicit TR-BDF2 step
(paper Eqs. 13-14 and 21; docs/model.md).

Modules, one job each: :mod:`.layout` (named rows of the kernels' arrays),
:mod:`.grid` (the radial grid), :mod:`.linalg` (tridiagonal solves),
:mod:`.deposit` (Eq. 21 deposition, exact as ``r_c`` grows), :mod:`.stage`
(the TR-BDF2 step, Newton on the Arrhenius term), :mod:`.errest` (its
error estimate), :mod:`.melt` (the enthalpy form with melting),
:mod:`.driver` (the one sub-stepping driver and the batched kernel). All
kernels take arrays and floats only.
"""
from .driver import advance_spheres, sphere_step
from .grid import SphereGrid, make_grid, sphere_energy
from .layout import N_SP
from .stage import C_STAGE, GAMMA, ignited

__all__ = ["SphereGrid", "make_grid", "sphere_energy", "sphere_step", "advance_spheres", "ignited",
           "GAMMA", "C_STAGE", "N_SP", "settings"]


def settings(params, inert=False, T_cut=1500.0, maxit=25, tol=1e-10, max_level=50, rtol=1e-4, atol=1e-3,
             skip_e=-1.0, melt_ok=False):
    """The sphere settings vector (:mod:`.layout` ``SP_*``) for Params
    ``params``: material constants (SI), melting (:mod:`.melt`; ``latent``
    with ``L_melt = 0`` and ``melt_rate = 1`` is the model without melting
    and runs as ``off``) and solver controls. Melting needs the melting
    twins of the kernels (:func:`~meso_ddt.sphere.melt.melt_twin`): a caller
    that has them says ``melt_ok=True``; for any other, ``melt != "off"``
    is refused."""
    import numpy as np
    from . import layout as L
    sp = np.zeros(L.N_SP)
    sp[L.SP_CV] = params.c_v
    sp[L.SP_QC] = params.q / params.c_v
    sp[L.SP_Z] = 0.0 if inert else params.z
    sp[L.SP_TA] = params.T_a
    sp[L.SP_TCUT] = T_cut
    sp[L.SP_MAXIT] = maxit
    sp[L.SP_TOL] = tol
    sp[L.SP_MAXLEVEL] = max_level
    sp[L.SP_RTOL] = rtol
    sp[L.SP_ATOL] = atol
    sp[L.SP_T0] = params.T0
    sp[L.SP_SKIP_E] = skip_e
    melt = getattr(params, "melt", "off")
    if melt != "off" and not melt_ok:
        from ..spec import ParameterError
        raise ParameterError([f"melt = {melt!r} is not available to this caller: it has no melting twins "
                              "of the sphere kernels (the steady and transient solvers have them, "
                              "docs/melting.md); use melt = 'off'"])
    if melt == "latent" and params.L_melt == 0.0 and params.melt_rate == 1.0:
        melt = "off"            # the same model: T(H) = H and z everywhere
    sp[L.SP_MELT] = {"off": 0.0, "latent": float(L.MELT_LATENT), "cap": float(L.MELT_CAP)}[melt]
    sp[L.SP_TM] = params.T_m
    sp[L.SP_LC] = params.L_melt / params.c_v
    sp[L.SP_MRATE] = params.melt_rate
    return sp
