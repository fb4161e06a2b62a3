"""Orchestration of a transient tube run: config -> initial state -> time
loop (frames, progress, stop at t_end or when the front reaches a fraction
of the bed) -> netCDF frames and a summary (DESIGN 3, 6).

The kernels (:mod:`~meso_ddt.transient.stepper`) see arrays and floats only;
this module is the only one that reads configs, writes files and talks to
the terminal.
"""
from __future__ import annotations

import os
import sys
import time as _time

import numpy as np
import xarray as xr

from ..closures import ClosureA, a_beta
from ..eos import eos_params
from ..output import check_writable, global_attrs
from ..params import ParameterError
from ..steady.endstate import end_state
from .boundaries import DRIVES, piston_velocity, steady_history
from .config import RunConfig, config_from_dict, load_config
from .muscl import LIMITERS
from .stepper import ACC_NEWTON_MAX, Bulk, front_position
from .writer import CELL_FIELDS, FRAME_SCALARS, FrameWriter, attrs_for

CHUNK_STEPS = 50     # steps between front samples / progress updates


# ----------------------------------------------------------------------
def initial_bulk(cfg: RunConfig, drive_table=None) -> Bulk:
    """Bed at rest (phi0, rho_s0, T0, P = 0) on [0, length], piston at x = 0."""
    p = cfg.params
    N = cfg.n_cells
    dx = cfg.length / N
    rho0 = p.rho_s0 * p.phi0
    t_tab = u_tab = None
    if cfg.drive == "steady-history":
        t_tab, u_tab = drive_table if drive_table is not None else steady_history(cfg.u_p, p)
    return Bulk(V=np.full(N, 1.0 / rho0), u=np.zeros(N), E=np.zeros(N), phi=np.full(N, p.phi0),
                phi_tilde=np.full(N, p.phi0), x_faces=np.linspace(0.0, cfg.length, N + 1),
                dm=rho0 * dx, cp=ClosureA(p).cp, ep=eos_params(p), mu_c=p.mu_c, mu_tilde=p.mu_tilde,
                cfl=cfg.cfl, order=cfg.order, limiter=LIMITERS[cfg.limiter],
                equilibrium=cfg.equilibrium_phi_tilde, compaction=cfg.compaction,
                drive=DRIVES[cfg.drive], u_p=cfg.u_p, t_ramp=cfg.t_ramp, t_tab=t_tab, u_tab=u_tab,
                u_wall=0.0)


def cell_fields(b: Bulk, params) -> dict:
    """Output fields per cell (SI): x, phi, phi_tilde, rho, u, P, P_s, beta,
    T = T0 + (e - e_cold - B)/c_v, e_diss, e_num."""
    cl = ClosureA(params)
    rho_s = b.rho_s
    P_s = b.P_s()
    beta = np.array([a_beta(f, ft, r, cl.cp) for f, ft, r in zip(b.phi, b.phi_tilde, rho_s)])
    e_th = b.E - 0.5 * b.u ** 2 - b.e_cold() - cl.B(b.phi, b.phi_tilde)
    return {"x": b.x, "phi": b.phi.copy(), "phi_tilde": b.phi_tilde.copy(), "rho": b.rho,
            "u": b.u.copy(), "P": b.phi * P_s, "P_s": P_s, "beta": beta,
            "T": params.T0 + e_th / params.c_v, "e_diss": b.e_diss.copy(), "e_num": b.e_num.copy()}


def wave_speed(t, x_front, x_lo, x_hi):
    """Wave speed (m/s): least-squares slope of the front position over the
    samples with x_lo <= x_front <= x_hi; nan with fewer than 3 samples."""
    t, x = np.asarray(t), np.asarray(x_front)
    sel = (x >= x_lo) & (x <= x_hi)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(t[sel], x[sel], 1)[0])


def end_state_behind(b: Bulk, x_front):
    """Mean (phi, P_s) of the compacted cells between 1/4 and 1/2 of the way
    from the piston face to the front (clear of start-up and of the wave)."""
    x = b.x
    xp = b.x_f[0]
    d = x_front - xp
    sel = (x >= xp + 0.25 * d) & (x <= xp + 0.5 * d)
    if not sel.any():
        return float("nan"), float("nan")
    return float(b.phi[sel].mean()), float(b.P_s()[sel].mean())


class Progress:
    """One-line progress bar on a stream (stderr): simulated time and front."""

    def __init__(self, stream=None, every=0.2):
        self.stream = stream or sys.stderr
        self.every = every
        self.last = -1e9

    def update(self, frac, t, x_front, force=False):
        now = _time.monotonic()
        if not force and now - self.last < self.every:
            return
        self.last = now
        frac = min(max(frac, 0.0), 1.0)
        n = 30
        bar = "#" * int(frac * n) + "." * (n - int(frac * n))
        self.stream.write(f"\r[{bar}] {100 * frac:5.1f}%  t = {t * 1e6:9.3f} us  front = {x_front * 1e3:8.4f} mm")
        self.stream.flush()

    def close(self):
        self.stream.write("\n")
        self.stream.flush()


# ----------------------------------------------------------------------
def _as_config(config, overrides=()) -> RunConfig:
    if isinstance(config, RunConfig):
        if overrides:
            return config_from_dict(config.data, overrides)
        return config
    if isinstance(config, dict):
        return config_from_dict(config, overrides)
    return load_config(config, overrides)


def simulate(config, output=None, progress=False, keep_frames=True, drive_table=None):
    """Run one tube problem. Returns (Dataset of frames or None, summary dict, Bulk).

    ``output``: netCDF path to stream frames to (optional)."""
    cfg = _as_config(config)
    if output is not None:
        msg = check_writable(output)
        if msg:
            raise ParameterError([msg])
    p = cfg.params
    es = end_state(cfg.u_p, p)
    b = initial_bulk(cfg, drive_table)
    phi_mid = 0.5 * (p.phi0 + es.phi_f)
    stride = cfg.cell_stride
    cells = np.arange(0, cfg.n_cells, stride)
    x_stop = cfg.front_fraction * cfg.length
    t_end = cfg.t_end if cfg.t_end is not None else np.inf
    info_attrs = {"u_p": cfg.u_p, "ignited": 0, "drive": cfg.drive, "t_ramp": cfg.t_ramp,
                  "dx": cfg.length / cfg.n_cells, "length": cfg.length, "order": cfg.order,
                  "limiter": cfg.limiter, "cfl": cfg.cfl,
                  "equilibrium_phi_tilde": int(cfg.equilibrium_phi_tilde),
                  "D_steady": es.D, "phi_f_steady": es.phi_f, "P_s_f_steady": es.P_s_f}
    toml_text = cfg.to_toml()
    writer = FrameWriter(output, cells, "meso_ddt transient compaction run", toml_text, info_attrs) \
        if output is not None else None
    frames = []
    bar = Progress() if progress else None
    hist_t, hist_x = [0.0], [0.0]

    def frame():
        f = cell_fields(b, p)
        f = {k: v[::stride] for k, v in f.items()}
        xfr = front_position(b.x_f, b.phi, phi_mid)
        sc = {"x_front": xfr, "x_piston": b.x_f[0],
              "u_piston": piston_velocity(b.t, b.drive, b.u_p, b.t_ramp, b.t_tab, b.u_tab),
              "P_piston": float(b.phi[0] * b.P_s()[0])}
        if writer is not None:
            writer.write(b.t, f, sc)
        if keep_frames:
            frames.append((b.t, f, sc))

    wall0 = _time.perf_counter()
    try:
        frame()
        next_frame = cfg.frame_every
        x_front = 0.0
        while True:
            t_stop = min(next_frame, t_end)
            b.advance(t_stop, CHUNK_STEPS)
            x_front = front_position(b.x_f, b.phi, phi_mid)
            hist_t.append(b.t)
            hist_x.append(x_front)
            done = b.t >= t_end or x_front >= x_stop
            if b.t >= next_frame or done:
                frame()
                next_frame = (np.floor(b.t / cfg.frame_every + 1e-9) + 1.0) * cfg.frame_every
            if bar is not None:
                frac = max(x_front / x_stop, b.t / t_end if np.isfinite(t_end) else 0.0)
                bar.update(frac, b.t, x_front, force=done)
            if done:
                break
    finally:
        if bar is not None:
            bar.close()
    wall = _time.perf_counter() - wall0
    hist_t, hist_x = np.array(hist_t), np.array(hist_x)
    D = wave_speed(hist_t, hist_x, 0.5 * x_front, x_front)
    phi_f, P_s_f = end_state_behind(b, x_front)
    summary = {
        "output": None if output is None else os.path.abspath(output),
        "u_p": cfg.u_p, "drive": cfg.drive,
        "D_measured": D, "D_steady": es.D, "D_rel_error": (D - es.D) / es.D,
        "phi_f": phi_f, "phi_f_steady": es.phi_f, "P_s_f": P_s_f, "P_s_f_steady": es.P_s_f,
        "x_front": float(x_front), "t_end": b.t, "wall_time": wall, "cells": cfg.n_cells,
        "steps": b.steps, "cell_updates_per_s": cfg.n_cells * b.steps / wall if wall > 0 else float("nan"),
        "frames": len(frames) if keep_frames else (writer.k if writer else 0),
        "newton_max_iterations": int(b.acc[ACC_NEWTON_MAX]),
        "piston_impulse": float(b.acc[0]), "piston_work": float(b.acc[1]),
    }
    summary["front_history"] = (hist_t, hist_x)
    if writer is not None:
        writer.close({k: v for k, v in summary.items()
                      if isinstance(v, (int, float)) and k not in ("u_p",)})
    ds = _dataset(frames, cells, info_attrs, toml_text, summary) if keep_frames else None
    return ds, summary, b


def _dataset(frames, cells, info_attrs, toml_text, summary):
    t = np.array([f[0] for f in frames])
    data = {}
    for name in CELL_FIELDS:
        if name == "x":
            continue
        data[name] = (("time", "cell"), np.array([f[1][name] for f in frames]), attrs_for(name))
    for name in FRAME_SCALARS:
        data[name] = (("time",), np.array([f[2][name] for f in frames]), attrs_for(name))
    ds = xr.Dataset(data, coords={"time": ("time", t, attrs_for("time")),
                                  "cell": ("cell", cells, attrs_for("cell")),
                                  "x": (("time", "cell"), np.array([f[1]["x"] for f in frames]),
                                        attrs_for("x"))})
    ds.attrs.update(global_attrs("meso_ddt transient compaction run", toml_text))
    ds.attrs.update(info_attrs)
    ds.attrs.update({k: v for k, v in summary.items() if isinstance(v, (int, float)) and k != "u_p"})
    return ds


# ----------------------------------------------------------------------
def run(config, output=None, progress=False) -> xr.Dataset:
    """Run a tube problem from a :class:`RunConfig`, a config dict (TOML
    layout) or a TOML path; returns the frames as an ``xarray.Dataset``
    (dimensions ``time``, ``cell``; summary figures in ``attrs``)."""
    ds, _, _ = simulate(config, output=output, progress=progress)
    return ds


def run_from_toml(path, overrides=(), output=None, progress=True) -> dict:
    """``meso-ddt run CONFIG.toml [--set section.key=value ...] -o FILE.nc``.

    Validates everything before the run (a :class:`ParameterError` with one
    one-line message per violation), streams frames to ``output``, shows a
    progress bar on stderr, prints a summary to stderr and returns it as a
    dict (``D_measured``, ``D_steady``, ``phi_f``, ``P_s_f``, ``wall_time``,
    ``cells``, ``steps``, ``output``, ...)."""
    cfg = load_config(path, list(overrides or ()))
    if output is None:
        raise ParameterError(["output = None: an output file (-o FILE.nc) is required"])
    _, summary, _ = simulate(cfg, output=output, progress=progress, keep_frames=False)
    summary.pop("front_history", None)
    if progress:
        sys.stderr.write(format_summary(summary) + "\n")
    return summary


def format_summary(s: dict) -> str:
    return "\n".join([
        f"wave speed D = {s['D_measured']:.4f} m/s (steady {s['D_steady']:.4f}, rel. diff {s['D_rel_error']:+.2e})",
        f"end state phi_f = {s['phi_f']:.6f} (steady {s['phi_f_steady']:.6f}), "
        f"P_s = {s['P_s_f'] / 1e6:.4f} MPa (steady {s['P_s_f_steady'] / 1e6:.4f})",
        f"front at {s['x_front'] * 1e3:.3f} mm, t = {s['t_end'] * 1e6:.3f} us; {s['cells']} cells, "
        f"{s['steps']} steps, wall {s['wall_time']:.2f} s ({s['cell_updates_per_s'] / 1e6:.2f} M cell-updates/s)",
        f"output: {s['output']}",
    ])
