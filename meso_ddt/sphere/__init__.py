"""Hot-spot sphere: radial finite volumes and an implicit TR-BDF2 step
(paper Eqs. 13-14 and 21; DESIGN 1.4-1.5).

Modules, one job each: :mod:`.layout` (named rows of the kernels' arrays),
:mod:`.grid` (the radial grid), :mod:`.linalg` (tridiagonal solves),
:mod:`.deposit` (Eq. 21 deposition, exact as ``r_c`` grows), :mod:`.stage`
(the TR-BDF2 step, Newton on the Arrhenius term, error estimate),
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
             skip_e=-1.0):
    """The sphere settings vector (:mod:`.layout` ``SP_*``) for Params
    ``params``: material constants (SI) and solver controls."""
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
    return sp
