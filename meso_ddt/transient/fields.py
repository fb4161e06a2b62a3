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
# with melting on (docs/melting.md); e_withheld with melt = cap only
MELT_FIELDS = ("f_melt", "r_melt", "f_melt_peak", "r_melt_peak")
CAP_FIELDS = ("e_withheld",)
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


def sphere_field_names(s) -> tuple:
    """The per-cell sphere fields of Spheres ``s``: :data:`SPHERE_FIELDS`,
    with melting on :data:`MELT_FIELDS` (and :data:`CAP_FIELDS` for
    ``melt = cap``)."""
    from ..sphere.layout import MELT_CAP
    if not s.melt:
        return SPHERE_FIELDS
    return SPHERE_FIELDS + MELT_FIELDS + (CAP_FIELDS if s.melt == MELT_CAP else ())


def sphere_fields(s, b, params, profiles=True) -> dict:
    """Per-cell sphere outputs of Spheres ``s``: T (volume average), lam,
    r_c, S_hat (rho_s0 de/dt / sigma over the last sphere step), T_hat_max,
    T_hat_centre, T_hat_peak (running peak of the centre), e_uniform,
    sphere_state, and with ``profiles`` the profiles T_hat, lam_hat (cell, r)
    (copied only then: they are a hundred times the rest). With melting
    on (``s.T`` holds the enthalpy ``H``): the temperatures are ``T(H)``
    (the average ``T_avg = H_avg - (L_melt/c_v) f_avg``), with f_melt,
    r_melt (m) and their running peaks, and for ``cap`` e_withheld (the
    Eq. 5 deposit moved from molten to solid material, J/kg)."""
    from .spheres import (CELL_ENUM, CELL_FMELT, CELL_FMELT_PEAK, CELL_HELD, CELL_LAVG, CELL_RMELT,
                          CELL_RMELT_PEAK, CELL_SRATE, CELL_STATE, CELL_TAVG, CELL_TMAX, CELL_TPEAK)
    d = s.cells
    T_avg = d[:, CELL_TAVG].copy()
    out = {"lam": d[:, CELL_LAVG].copy(), "r_c": s.r_c(b),
           "S_hat": params.rho_s0 * d[:, CELL_SRATE], "T_hat_max": d[:, CELL_TMAX].copy(),
           "T_hat_centre": s.temperature(s.T[:, 0]).copy(), "T_hat_peak": d[:, CELL_TPEAK].copy(),
           "e_uniform": d[:, CELL_ENUM].copy(), "sphere_state": d[:, CELL_STATE].copy()}
    if profiles:
        out.update(T_hat=s.temperature().copy(), lam_hat=s.lam.copy())
    if s.melt:
        from ..sphere.layout import SP_LC
        T_avg -= s.sp[SP_LC] * d[:, CELL_FMELT]
        r_o = s.grid.r_o
        out.update(f_melt=d[:, CELL_FMELT].copy(), r_melt=r_o * d[:, CELL_RMELT],
                   f_melt_peak=d[:, CELL_FMELT_PEAK].copy(), r_melt_peak=r_o * d[:, CELL_RMELT_PEAK])
        if "e_withheld" in sphere_field_names(s):
            out["e_withheld"] = d[:, CELL_HELD].copy()
    return {"T": T_avg, **out}


# sphere fields of a frame inside a bulk step that are not interpolated in
# time: the state (discrete) is the step start's, r_c the frame bulk's
# sigma and S_hat the rate over the step that holds the frame (the end's)
SPHERE_START_FIELDS = ("sphere_state",)
SPHERE_END_FIELDS = ("r_c", "S_hat")


def sphere_weights(t, t0, t1, f0, f1, t_ign):
    """Per cell, the weight of the step's end in the sphere fields of a
    frame at ``t`` (s) inside the bulk step ``[t0, t1]`` (fields ``f0``,
    ``f1`` of :func:`sphere_fields` at its ends; ``t_ign`` the cells'
    ignition times, s): ``(t - t0)/(t1 - t0)``, linear in time, except in a
    sphere that ignited inside the step (it runs away within it, then is
    frozen): its state at the start before ``t_ign``, at the end from
    ``t_ign`` on."""
    import numpy as np

    from .spheres import SPHERE_IGNITED
    w = np.full(f1["sphere_state"].shape, (t - t0) / (t1 - t0))
    ign = (f0["sphere_state"] != SPHERE_IGNITED) & (f1["sphere_state"] == SPHERE_IGNITED)
    w[ign] = np.where(t >= t_ign[ign], 1.0, 0.0)
    return w


def blend_sphere_fields(f0, f1, w) -> dict:
    """The sphere fields of a frame inside a bulk step, from those at the
    step's start ``f0`` and end ``f1`` (:func:`sphere_fields`), ``w`` per
    cell the weight of the end (:func:`sphere_weights`): ``f0 + w (f1 -
    f0)`` (the sphere's energy is linear in ``T_hat``, so its volume average
    follows the deposits to the interpolation error), except
    :data:`SPHERE_START_FIELDS` (``f0``'s, unless ``w = 1``) and
    :data:`SPHERE_END_FIELDS` (``f1``'s)."""
    import numpy as np
    out = {}
    for k, v1 in f1.items():
        if k in SPHERE_END_FIELDS or k not in f0:
            out[k] = v1
        elif k in SPHERE_START_FIELDS:
            out[k] = np.where(w >= 1.0, v1, f0[k])
        else:
            v0 = f0[k]
            ww = w.reshape(w.shape + (1,) * (v0.ndim - 1))      # per cell, over the radial profiles
            out[k] = v0 + ww * (v1 - v0)
    return out
