"""What a transient frame holds: the per-cell output fields of the bulk
and of the spheres (SI units), and the finished frames as a Dataset
(DESIGN 6). The names and their units are the output schema's
(:mod:`meso_ddt.output`)."""
from __future__ import annotations

import numpy as np
import xarray as xr

from ..material import EV_BETA, EV_P_S
from ..output import dtype_of, global_attrs, scalar_vars, split_results, var_attrs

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


def sphere_fields(s, b, params) -> dict:
    """Per-cell sphere outputs of Spheres ``s``: T (volume average), lam,
    r_c, S_hat (rho_s0 de/dt / sigma over the last sphere step), T_hat_max,
    T_hat_centre, T_hat_peak (running peak of the centre), e_uniform,
    sphere_state, and the profiles T_hat, lam_hat (cell, r)."""
    from .spheres import CELL_ENUM, CELL_LAVG, CELL_SRATE, CELL_STATE, CELL_TAVG, CELL_TMAX, CELL_TPEAK
    d = s.cells
    return {"T": d[:, CELL_TAVG].copy(), "lam": d[:, CELL_LAVG].copy(), "r_c": s.r_c(b),
            "S_hat": params.rho_s0 * d[:, CELL_SRATE], "T_hat_max": d[:, CELL_TMAX].copy(),
            "T_hat_centre": s.T[:, 0].copy(), "T_hat_peak": d[:, CELL_TPEAK].copy(),
            "e_uniform": d[:, CELL_ENUM].copy(), "sphere_state": d[:, CELL_STATE].copy(),
            "T_hat": s.T.copy(), "lam_hat": s.lam.copy()}


def frames_dataset(frames, cells, info_attrs, toml_text, summary, fields=CELL_FIELDS, r=None) -> xr.Dataset:
    """The frames kept in memory, ``[(t, fields, scalars), ...]``, as a
    Dataset on ``t_frame``, ``cell`` (and ``t_profile``, ``r``: the frames
    whose fields hold the profiles), in the schema of the streamed file
    (:mod:`meso_ddt.transient.writer`): ``x(t_frame, cell)`` a coordinate,
    the :data:`CELL_VARS` on ``cell`` from the last frame, the scalar
    results (of ``info_attrs`` and ``summary``) as 0-d variables."""
    kind = "transient"
    at = lambda name: var_attrs(name, kind)  # noqa: E731
    t = np.array([f[0] for f in frames])
    data = {}
    for name in fields:
        if name == "x":
            continue
        data[name] = (("t_frame", "cell"), np.array([f[1][name] for f in frames]).astype(dtype_of(name)), at(name))
    coords_r = {}
    if r is not None:
        prof = [f for f in frames if PROFILE_FIELDS[0] in f[1]]
        for name in PROFILE_FIELDS:
            data[name] = (("t_profile", "cell", "r"), np.array([f[1][name] for f in prof]), at(name))
        coords_r = {"t_profile": ("t_profile", np.array([f[0] for f in prof]), at("t_profile")),
                    "r": ("r", np.asarray(r), at("r"))}
    for name in FRAME_SCALARS:
        data[name] = (("t_frame",), np.array([f[2][name] for f in frames]), at(name))
    for name in CELL_VARS:
        data[name] = (("cell",), np.asarray(frames[-1][1][name]), at(name))
    scal = {**info_attrs, **{k: v for k, v in summary.items()
                             if isinstance(v, (int, float, str)) and k not in ("u_p", "output")}}
    results, settings = split_results(scal, kind)
    data.update(scalar_vars(results, kind))
    ds = xr.Dataset(data, coords={"t_frame": ("t_frame", t, at("t_frame")), "cell": ("cell", cells, at("cell")),
                                  "x": (("t_frame", "cell"), np.array([f[1]["x"] for f in frames]), at("x")),
                                  **coords_r})
    ds.attrs.update(global_attrs("meso_ddt transient compaction run", toml_text))
    ds.attrs.update(settings)
    return ds
