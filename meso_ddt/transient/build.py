"""The pieces of a tube run built from its config (:class:`~.config.RunConfig`):
the bed at rest advanced by the bulk scheme ``[run] scheme`` names, and the
cells' hot-spot spheres (single rate, multirate or size classes). Used by
:class:`~.tuberun.TubeRun` and by the tests and benchmarks that drive a
bulk or the spheres directly.
"""
from __future__ import annotations

import numpy as np

from .. import localization as loc
from ..classes import is_polydisperse
from ..model import model_for
from ..params import ParameterError
from . import state as st
from .bulk import BulkState
from .config import RunConfig
from .drives import DRIVES, drive_table
from .muscl import LIMITERS
from .schemes import scheme_class
from .spheres import Spheres
from .state import make_settings


def initial_bulk(cfg: RunConfig, piston_table=None) -> BulkState:
    """Bed at rest (phi0, rho_s0, T0, P = 0) on [0, length], piston at x = 0,
    advanced by the scheme of ``run.scheme``
    (:func:`~meso_ddt.transient.schemes.scheme_class`); ``piston_table``: the drive's
    (times, speeds) if already computed."""
    p = cfg.params
    N = cfg.n_cells
    dx = cfg.length / N
    rho0 = p.rho_s0 * p.phi0
    q = np.zeros((st.N_Q, N))
    q[st.V], q[st.PHI], q[st.PHI_TILDE] = 1.0 / rho0, p.phi0, p.phi0
    q[st.SIGMA] = (loc.r_c0(p) / loc.r_o(p)) ** 3
    s = make_settings(dm=rho0 * dx, mu_c=p.mu_c, mu_tilde=p.mu_tilde, cfl=cfg.cfl, order=cfg.order,
                      limiter=LIMITERS[cfg.limiter], drive=DRIVES[cfg.drive], u_p=cfg.u_p, t_ramp=cfg.t_ramp,
                      u_wall=0.0, equilibrium=cfg.equilibrium_phi_tilde, compaction=cfg.compaction, P_Y=p.P_Y)
    piston_table = drive_table(cfg) if piston_table is None else np.vstack(piston_table)
    return scheme_class(cfg.scheme).for_run(q, np.linspace(0.0, cfg.length, N + 1), s, model_for(p), piston_table, cfg)


def make_spheres(cfg: RunConfig):
    """The cells' hot-spot spheres for a config (None if [spheres] enabled = false)."""
    sp = cfg.spheres
    if not sp.enabled:
        return None
    from ..sphere import make_grid, settings
    p = cfg.params
    errs = loc.check_geometry(p)
    if errs:
        raise ParameterError(errs)
    grid = make_grid(int(sp.N), loc.r_o(p), p.alpha)
    sv = settings(p, inert=bool(sp.inert), T_cut=float(sp.T_cut), maxit=25, tol=float(sp.newton_tol),
                  max_level=50, skip_e=float(sp.skip_energy) if sp.skip else -1.0, melt_ok=True)
    if sp.rate == "multi" and (p.melt != "off" or is_polydisperse(p)):
        what = f"params.melt = {p.melt!r}" if p.melt != "off" else "size classes"
        raise ParameterError([f"spheres.rate = 'multi' is not available with {what} yet "
                              "(allowed there: 'single'; docs/numerics.md)"])
    if is_polydisperse(p):          # K spheres per cell (docs/size_classes.md)
        from .classes import make_class_spheres
        return make_class_spheres(cfg, int(sp.N), sv, int(sp.substeps))
    if sp.rate == "multi":
        from .multirate import MultirateSpheres
        return MultirateSpheres(cfg.n_cells, grid, sv, substeps=int(sp.substeps), rtol=float(sp.rate_rtol),
                                atol=float(sp.rate_atol), dT=float(sp.rate_dT), react=float(sp.rate_react),
                                max_lag=int(sp.rate_max_lag))
    return Spheres(cfg.n_cells, grid, sv, substeps=int(sp.substeps))
