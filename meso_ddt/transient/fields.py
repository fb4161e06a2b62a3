"""What a transient frame holds: the per-cell output fields of the bulk
and of the spheres (SI units, docs/output.md). The names and their units are the
output schema's (:mod:`meso_ddt.output`); how a file lays them out is
:mod:`meso_ddt.transient.layout`'s."""
from __future__ import annotations

from ..material import EV_BETA, EV_P_S

CELL_FIELDS = ("x", "phi", "phi_tilde", "rho", "u", "P", "P_s", "beta", "T", "e_diss", "e_num")
SPHERE_FIELDS = ("lam", "r_c", "S_hat", "T_hat_max", "T_hat_centre", "T_hat_peak", "e_uniform",
                 "sphere_state")
PROFILE_FIELDS = ("T_hat", "lam_hat")
FRAME_SCALARS = ("x_front", "x_piston", "u_piston", "P_piston")
CELL_VARS = ("t_arr",)      # per cell, not per frame: the latest frame's values (front arrival times)


def cell_fields(b, params) -> dict:
    """Per-cell bulk fields of Bulk ``b``: x, phi, phi_tilde, rho, u, P,
    P_s, beta, T = T0 + (e - e_cold - B)/c_v, e_diss, e_num."""
    rho_s = b.rho_s
    ev = b.model.evaluate(b.phi, b.phi_tilde, rho_s)
    P_s = ev[EV_P_S]
    beta = ev[EV_BETA]
    e_th = b.thermal_energy()
    return {"x": b.x, "phi": b.phi.copy(), "phi_tilde": b.phi_tilde.copy(), "rho": b.rho,
            "u": b.u.copy(), "P": b.phi * P_s, "P_s": P_s, "beta": beta,
            "T": params.T0 + e_th / params.c_v, "e_diss": b.e_diss.copy(), "e_num": b.e_num.copy()}


def sphere_fields(s, b, params, profiles=True) -> dict:
    """Per-cell sphere outputs of Spheres ``s``: T (volume average), lam,
    r_c, S_hat (rho_s0 de/dt / sigma over the last sphere step), T_hat_max,
    T_hat_centre, T_hat_peak (running peak of the centre), e_uniform,
    sphere_state, and with ``profiles`` the profiles T_hat, lam_hat (cell, r)
    (copied only then: they are a hundred times the rest)."""
    from .spheres import CELL_ENUM, CELL_LAVG, CELL_SRATE, CELL_STATE, CELL_TAVG, CELL_TMAX, CELL_TPEAK
    d = s.cells
    f = {"T": d[:, CELL_TAVG].copy(), "lam": d[:, CELL_LAVG].copy(), "r_c": s.r_c(b),
         "S_hat": params.rho_s0 * d[:, CELL_SRATE], "T_hat_max": d[:, CELL_TMAX].copy(),
         "T_hat_centre": s.T[:, 0].copy(), "T_hat_peak": d[:, CELL_TPEAK].copy(),
         "e_uniform": d[:, CELL_ENUM].copy(), "sphere_state": d[:, CELL_STATE].copy()}
    if profiles:
        f.update(T_hat=s.T.copy(), lam_hat=s.lam.copy())
    return f
