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

from ..material import EV_B, EV_BETA, EV_E_COLD, EV_P_S
from ..model import model_for
from ..output import check_writable, global_attrs
from ..params import ParameterError
from ..steady.endstate import end_state
from .boundaries import DRIVES, piston_velocity, steady_history
from .config import RunConfig, config_from_dict, load_config
from .muscl import LIMITERS
from .stepper import ACC_NEWTON_MAX, Bulk, front_position
from .writer import CELL_FIELDS, FRAME_SCALARS, PROFILE_FIELDS, SPHERE_FIELDS, FrameWriter, attrs_for
from .zones import speed_deviation, steady_since, zone, zones_of_cells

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
                dm=rho0 * dx, model=model_for(p), mu_c=p.mu_c, mu_tilde=p.mu_tilde,
                cfl=cfg.cfl, order=cfg.order, limiter=LIMITERS[cfg.limiter],
                equilibrium=cfg.equilibrium_phi_tilde, compaction=cfg.compaction,
                drive=DRIVES[cfg.drive], u_p=cfg.u_p, t_ramp=cfg.t_ramp, t_tab=t_tab, u_tab=u_tab,
                u_wall=0.0)


def cell_fields(b: Bulk, params) -> dict:
    """Output fields per cell (SI): x, phi, phi_tilde, rho, u, P, P_s, beta,
    T = T0 + (e - e_cold - B)/c_v, e_diss, e_num."""
    rho_s = b.rho_s
    ev = b.model.evaluate(b.phi, b.phi_tilde, rho_s)
    P_s = ev[EV_P_S]
    beta = ev[EV_BETA]
    e_th = b.E - 0.5 * b.u ** 2 - ev[EV_E_COLD] - ev[EV_B]
    return {"x": b.x, "phi": b.phi.copy(), "phi_tilde": b.phi_tilde.copy(), "rho": b.rho,
            "u": b.u.copy(), "P": b.phi * P_s, "P_s": P_s, "beta": beta,
            "T": params.T0 + e_th / params.c_v, "e_diss": b.e_diss.copy(), "e_num": b.e_num.copy()}


def make_spheres(cfg: RunConfig):
    """The cells' hot-spot spheres for a config (None if [spheres] enabled = false)."""
    sp = cfg.spheres
    if not sp.get("enabled", False):
        return None
    from .. import localization as loc
    from ..sphere import make_grid
    from .coupled import Spheres
    p = cfg.params
    errs = loc.check_geometry(p)
    if errs:
        raise ParameterError(errs)
    r_o = loc.r_o(p)
    grid = make_grid(int(sp["N"]), r_o, p.alpha)
    return Spheres(cfg.n_cells, grid, p, (loc.r_c0(p) / r_o) ** 3, inert=bool(sp["inert"]),
                   skip=bool(sp["skip"]), skip_e=float(sp["skip_energy"]), T_cut=float(sp["T_cut"]),
                   k=int(sp["substeps"]), tol=float(sp["newton_tol"]))


def sphere_fields(s, params) -> dict:
    """Per-cell sphere outputs (SI): T (volume average), lam, r_c, S_hat
    (rho_s0 de/dt / sigma over the last sphere step), T_hat_max, T_hat_centre,
    T_hat_peak (running peak of the centre), e_uniform, sphere_state, and the
    profiles T_hat, lam_hat (cell, r)."""
    from .coupled import D_ENUM, D_LAVG, D_SRATE, D_TAVG, D_TMAX, D_TPEAK
    d = s.diag
    return {"T": d[:, D_TAVG].copy(), "lam": d[:, D_LAVG].copy(), "r_c": s.r_c,
            "S_hat": params.rho_s0 * d[:, D_SRATE], "T_hat_max": d[:, D_TMAX].copy(),
            "T_hat_centre": s.T[:, 0].copy(), "T_hat_peak": d[:, D_TPEAK].copy(),
            "e_uniform": d[:, D_ENUM].copy(), "sphere_state": s.state.astype(float),
            "T_hat": s.T.copy(), "lam_hat": s.lam.copy()}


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


def simulate(config, output=None, progress=False, keep_frames=True, drive_table=None,
             restart=None):
    """Run one tube problem. Returns (Dataset of frames or None, summary dict, Bulk).

    ``output``: netCDF path to stream frames to (optional). ``restart``: a
    restart file written by an earlier run of the same config (only
    ``run.t_end`` and ``run.front_fraction`` may differ); the run continues
    from it bit for bit, appending to ``output`` (which must hold the frames
    written up to the checkpoint). With ``output.checkpoint_every`` set, a
    restart file ``OUTPUT.restart.nc`` is written every that much simulated
    time and at the end.

    SIGINT/SIGTERM stop the run after the current chunk: a final frame is
    written, the file closed, then KeyboardInterrupt is raised. A non-finite
    state, phi or phi_tilde outside (0, 1), or a non-positive temperature
    stops the run with :class:`HealthError` naming the variable, cell, time
    and step; the last good frame stays in the file."""
    cfg = _as_config(config)
    ck_state = None
    if restart is not None:
        ck_state = _read_restart(restart, cfg, output)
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
    sph = make_spheres(cfg)
    dx = cfg.length / cfg.n_cells
    x0_cells = (np.arange(cfg.n_cells) + 0.5) * dx          # initial distance from the piston
    x_face = cfg.spheres.get("x_face") or 4.0 * p.R
    x_startup = cfg.spheres.get("x_startup")
    x_startup = None if x_startup is None else float(x_startup)
    zone_args = {"x0": x0_cells, "x_face": x_face, "x_startup": x_startup, "D_s": es.D,
                 "tol": float(cfg.spheres.get("steady_tol", 1e-3))}
    t_pass = np.full(cfg.n_cells, np.nan)       # when the front reached each cell (s)
    stop_mode = cfg.spheres.get("stop", "beyond-face")
    ign = {"first": None, "beyond_face": None, "n_ignited": 0}
    fields = CELL_FIELDS + (SPHERE_FIELDS if sph is not None else ())
    with_profiles = sph is not None and cfg.profiles
    x_stop = cfg.front_fraction * cfg.length
    t_end = cfg.t_end if cfg.t_end is not None else np.inf
    info_attrs = {"u_p": cfg.u_p, "ignited": 0, "drive": cfg.drive, "t_ramp": cfg.t_ramp,
                  "dx": cfg.length / cfg.n_cells, "length": cfg.length, "order": cfg.order,
                  "limiter": cfg.limiter, "cfl": cfg.cfl,
                  "equilibrium_phi_tilde": int(cfg.equilibrium_phi_tilde),
                  "D_steady": es.D, "phi_f_steady": es.phi_f, "P_s_f_steady": es.P_s_f}
    toml_text = cfg.to_toml()
    if sph is not None:
        info_attrs.update(N=sph.N, r_o=sph.grid.r_o, inert=int(sph.z == 0.0), substeps=sph.k,
                          skip=int(sph.skip_e >= 0), x_face=x_face, T_cut=sph.T_cut,
                          steady_tol=zone_args["tol"])
        if x_startup is not None:
            info_attrs["x_startup"] = x_startup
    try:
        writer = FrameWriter(output, cells, "meso_ddt transient compaction run", toml_text, info_attrs,
                             fields=fields, r=sph.grid.r if with_profiles else None,
                             append_at=None if ck_state is None else ck_state[1]["frames_written"]) \
            if output is not None else None
    except ValueError as e:
        raise ParameterError([str(e)]) from None
    ck_path = None
    if cfg.checkpoint_every is not None and output is not None:
        ck_path = f"{output}.restart.nc"
    frames = []
    bar = Progress() if progress else None
    hist_t, hist_x = [0.0], [0.0]

    def frame():
        f = cell_fields(b, p)
        if sph is not None:
            sf = sphere_fields(sph, p)
            if not with_profiles:
                for k in PROFILE_FIELDS:
                    sf.pop(k)
            f.update(sf)
        f = {k: v[::stride] for k, v in f.items()}
        xfr = front_position(b.x_f, b.phi, phi_mid)
        sc = {"x_front": xfr, "x_piston": b.x_f[0],
              "u_piston": piston_velocity(b.t, b.drive, b.u_p, b.t_ramp, b.t_tab, b.u_tab),
              "P_piston": float(b.phi[0] * b.P_s()[0])}
        bad = _bad_value("T", f["T"], b, lo=0.0, hi=None, cells=cells)
        if bad:
            raise HealthError(bad)
        if writer is not None:
            writer.write(b.t, f, sc)
        if keep_frames:
            frames.append((b.t, f, sc))

    def checkpoint():
        _write_restart(ck_path, b, sph, toml_text, {
            "next_frame": next_frame, "next_ckpt": next_ckpt, "hist_t": np.array(hist_t),
            "hist_x": np.array(hist_x), "frames_written": writer.k if writer is not None else 0,
            "ign": ign, "t_pass": t_pass})

    wall0 = _time.perf_counter()
    signals = _SignalFlag()
    try:
        x_front = 0.0
        if ck_state is None:
            frame()
            next_frame = cfg.frame_every
            next_ckpt = cfg.checkpoint_every if cfg.checkpoint_every else np.inf
        else:
            groups, loop = ck_state
            from .checkpoint import restore
            restore(b, groups["bulk"])
            if sph is not None:
                restore(sph, groups["spheres"])
            next_frame, next_ckpt = loop["next_frame"], loop["next_ckpt"]
            hist_t, hist_x = list(loop["hist_t"]), list(loop["hist_x"])
            ign.update(loop["ign"])
            t_pass[:] = loop["t_pass"]
        while True:
            t_stop = min(next_frame, t_end)
            stop_now = False
            if sph is None:
                b.advance(t_stop, CHUNK_STEPS)
            else:
                sph.advance_chunk(b, t_stop)
            bad = _health(b, sph, full=b.t >= next_frame)
            if bad:
                raise HealthError(bad)
            x_front = front_position(b.x_f, b.phi, phi_mid)
            hist_t.append(b.t)
            hist_x.append(x_front)
            passed = np.flatnonzero(b.phi >= phi_mid)
            if passed.size:
                new = passed[-1] + 1
                t_pass[:new][np.isnan(t_pass[:new])] = b.t
            if sph is not None:
                stop_now = _record_ignition(sph, b, ign, zone_args, t_pass, hist_t, hist_x, stop_mode)
            done = b.t >= t_end or x_front >= x_stop or stop_now or signals.caught is not None
            if b.t >= next_frame or done:
                frame()
                next_frame = (np.floor(b.t / cfg.frame_every + 1e-9) + 1.0) * cfg.frame_every
                if ck_path is not None and (b.t >= next_ckpt or (done and signals.caught is None)):
                    next_ckpt = (np.floor(b.t / cfg.checkpoint_every + 1e-9) + 1.0) * cfg.checkpoint_every
                    checkpoint()
            if bar is not None:
                frac = max(x_front / x_stop, b.t / t_end if np.isfinite(t_end) else 0.0)
                bar.update(frac, b.t, x_front, force=done)
            if done:
                break
    except BaseException as e:
        if writer is not None:
            writer.close({"status": f"stopped: {type(e).__name__}: {' '.join(str(e).split())}"})
        raise
    finally:
        signals.restore()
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
    if sph is not None:
        summary.update(_sphere_summary(sph, ign, zone_args, t_pass, hist_t, hist_x, stop_mode, wall))
        info_attrs["ignited"] = summary["ignited"]
    summary["front_history"] = (hist_t, hist_x)
    summary["status"] = "completed" if signals.caught is None else f"interrupted by {signals.caught}"
    if ck_path is not None:
        summary["restart_file"] = os.path.abspath(ck_path)
    if writer is not None:
        writer.close({k: v for k, v in summary.items()
                      if isinstance(v, (int, float, str)) and v is not None and k not in ("u_p", "output")})
    if signals.caught is not None:
        raise KeyboardInterrupt(f"{signals.caught}: stopped at t = {b.t:.6e} s after {b.steps} steps; "
                                f"{summary['frames']} frames in {output}")
    ds = _dataset(frames, cells, info_attrs, toml_text, summary, fields,
                  sph.grid.r if with_profiles else None) if keep_frames else None
    b.spheres = sph
    return ds, summary, b


class HealthError(RuntimeError):
    """The solution left the physical range (NaN, phi outside (0, 1), T <= 0)."""


class _SignalFlag:
    """Turn SIGINT/SIGTERM into a flag the time loop checks after each chunk
    (the kernels cannot be interrupted mid-step); a second signal stops at once."""

    def __init__(self):
        import signal
        import threading
        self.caught = None
        self.old = {}
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in (signal.SIGINT, signal.SIGTERM):
            self.old[sig] = signal.signal(sig, self._handler)

    def _handler(self, signum, _frame):
        import signal
        if self.caught is not None:
            raise KeyboardInterrupt(signal.Signals(signum).name)
        self.caught = signal.Signals(signum).name

    def restore(self):
        import signal
        for sig, h in self.old.items():
            signal.signal(sig, h)
        self.old = {}


def _bad_value(name, a, b, lo=None, hi=None, cells=None):
    """Message for the first non-finite or out-of-range entry of ``a``
    (allowed: lo < a < hi where given), else None."""
    a = np.asarray(a)
    ok = np.isfinite(a)
    if lo is not None:
        ok &= a > lo
    if hi is not None:
        ok &= a < hi
    if ok.all():
        return None
    i = np.unravel_index(int(np.argmin(ok)), a.shape)
    c = int(i[0]) if cells is None else int(cells[i[0]])
    allowed = "finite" + (f", > {lo:g}" if lo is not None else "") + (f", < {hi:g}" if hi is not None else "")
    return (f"{name} = {float(a[i])!r} in cell {c} at t = {b.t:.6e} s, step {b.steps} "
            f"(allowed: {allowed}): the run stopped; the last good frame is kept")


def _health(b, sph, full=True):
    """First problem of the state after a chunk, or None. Without ``full``
    the spheres are checked through their per-cell max and average (a NaN
    or inf anywhere in a sphere reaches both; the sphere step itself
    refuses T_hat <= 0), and in full where those are bad."""
    for name, a, lo, hi in (("phi", b.phi, 0.0, 1.0), ("phi_tilde", b.phi_tilde, 0.0, 1.0),
                            ("V", b.V, 0.0, None), ("u", b.u, None, None), ("E", b.E, None, None)):
        msg = _bad_value(name, a, b, lo, hi)
        if msg:
            return msg
    if sph is not None:
        from .coupled import D_TAVG, D_TMAX
        if full or not np.isfinite(sph.diag[:, D_TAVG]).all() or not np.isfinite(sph.diag[:, D_TMAX]).all():
            return _bad_value("T_hat", sph.T, b, lo=0.0)
    return None


def _write_restart(path, b, sph, toml_text, loop):
    from .checkpoint import save
    save(path, {"bulk": b, "spheres": sph}, loop, toml_text)


CONTINUATION_KEYS = (("run", "t_end"), ("run", "front_fraction"))


def _read_restart(path, cfg, output):
    """Checkpoint state for ``cfg``; refuses a file of another config."""
    import tomllib
    from .checkpoint import load
    if not os.path.isfile(path):
        raise ParameterError([f"restart = {str(path)!r}: file not found"])
    try:
        groups, loop, toml_text = load(path)
    except (OSError, ValueError) as e:
        raise ParameterError([f"restart = {str(path)!r}: {e}"]) from None
    old, new = tomllib.loads(toml_text), tomllib.loads(cfg.to_toml())
    for s_, k in CONTINUATION_KEYS:
        for d in (old, new):
            d.get(s_, {}).pop(k, None)
    if old != new:
        raise ParameterError([f"restart = {str(path)!r} was written by another configuration "
                              f"(only run.t_end and run.front_fraction may change on restart)"])
    if output is None or not os.path.isfile(output):
        raise ParameterError([f"output = {output!r}: a restart appends to the output file of the "
                              f"interrupted run, which must exist"])
    return groups, loop


def _record_ignition(sph, b, ign, za, t_pass, hist_t, hist_x, stop_mode):
    """Note newly ignited spheres and their zones (:mod:`.zones`); returns
    True if the run should stop."""
    from .coupled import D_T_IGN, S_IGNITED
    ig = np.flatnonzero(sph.state == S_IGNITED)
    if ig.size == ign["n_ignited"]:
        return False
    ign["n_ignited"] = int(ig.size)
    xc = b.x
    x0 = za["x0"]
    t = np.asarray(hist_t)
    dev = speed_deviation(t, hist_x, za["D_s"])
    for key, sel in (("first", ig), ("beyond_face", ig[x0[ig] > za["x_face"]])):
        if ign[key] is None and sel.size:
            t_i = sph.diag[sel, D_T_IGN]
            c = int(sel[np.argmin(t_i)])
            t_ign = float(sph.diag[c, D_T_IGN])
            ign[key] = {"cell": c, "time": t_ign, "x0": float(x0[c]),
                        "distance": float(xc[c] - b.x_f[0]), "x": float(xc[c]),
                        "zone": zone(x0[c], za["x_face"], za["x_startup"], t_pass[c], t_ign, t, dev,
                                     za["tol"])}
    if stop_mode == "any":
        return True
    if stop_mode == "beyond-face":
        return ign["beyond_face"] is not None
    return False


def _sphere_summary(sph, ign, za, t_pass, hist_t, hist_x, stop_mode, wall):
    from .coupled import D_TPEAK, D_TPEAK_TIME
    t = np.asarray(hist_t)
    dev = speed_deviation(t, hist_x, za["D_s"])
    t_st, x_st = steady_since(t, np.asarray(hist_x), dev, za["tol"])
    out = {"ignited": int(ign["beyond_face"] is not None),
           "face_ignited": int(ign["first"] is not None and ign["first"]["zone"] == "face"),
           "n_ignited_cells": ign["n_ignited"], "x_face": za["x_face"], "steady_tol": za["tol"],
           "t_steady": t_st, "x_front_steady": x_st,
           "stop": stop_mode, "sphere_N": sph.N, "sphere_substeps": sph.k,
           "sphere_steps": sph.chunks, "sphere_node_updates": sph.node_updates,
           "sphere_node_updates_per_s": sph.node_updates / wall if wall > 0 else float("nan"),
           "inert": int(sph.z == 0.0)}
    if za["x_startup"] is not None:
        out["x_startup"] = za["x_startup"]
    for key, pre in (("first", "first_ignition"), ("beyond_face", "ignition")):
        g = ign[key]
        out[f"{pre}_zone"] = "none" if g is None else g["zone"]
        for f in ("cell", "time", "x0", "distance"):
            out[f"{pre}_{f}"] = (-1 if f == "cell" else float("nan")) if g is None else g[f]
    pk = sph.diag[:, D_TPEAK]
    zc = zones_of_cells(za["x0"], za["x_face"], za["x_startup"], t_pass, sph.diag[:, D_TPEAK_TIME], t,
                        dev, za["tol"])
    for k, name in enumerate(("face", "startup", "steady")):
        sel = zc == k
        out[f"T_hat_peak_{name}"] = float(pk[sel].max()) if sel.any() else float("nan")
    return out


def _dataset(frames, cells, info_attrs, toml_text, summary, fields=CELL_FIELDS, r=None):
    t = np.array([f[0] for f in frames])
    data = {}
    for name in fields:
        if name == "x":
            continue
        data[name] = (("time", "cell"), np.array([f[1][name] for f in frames]), attrs_for(name))
    coords_r = {}
    if r is not None:
        for name in PROFILE_FIELDS:
            data[name] = (("time", "cell", "r"), np.array([f[1][name] for f in frames]), attrs_for(name))
        coords_r = {"r": ("r", np.asarray(r), attrs_for("r"))}
    for name in FRAME_SCALARS:
        data[name] = (("time",), np.array([f[2][name] for f in frames]), attrs_for(name))
    ds = xr.Dataset(data, coords={"time": ("time", t, attrs_for("time")),
                                  "cell": ("cell", cells, attrs_for("cell")),
                                  "x": (("time", "cell"), np.array([f[1]["x"] for f in frames]),
                                        attrs_for("x")), **coords_r})
    ds.attrs.update(global_attrs("meso_ddt transient compaction run", toml_text))
    ds.attrs.update(info_attrs)
    ds.attrs.update({k: v for k, v in summary.items()
                     if isinstance(v, (int, float, str)) and k not in ("u_p", "output")})
    return ds


# ----------------------------------------------------------------------
def run(config, output=None, progress=False) -> xr.Dataset:
    """Run a tube problem from a :class:`RunConfig`, a config dict (TOML
    layout) or a TOML path; returns the frames as an ``xarray.Dataset``
    (dimensions ``time``, ``cell``; summary figures in ``attrs``)."""
    ds, _, _ = simulate(config, output=output, progress=progress)
    return ds


def run_from_toml(path, overrides=(), output=None, progress=True, restart=None) -> dict:
    """``meso-ddt run CONFIG.toml [--set section.key=value ...] -o FILE.nc``.

    Validates everything before the run (a :class:`ParameterError` with one
    one-line message per violation), streams frames to ``output``, shows a
    progress bar on stderr, and returns the summary as a
    dict (``D_measured``, ``D_steady``, ``phi_f``, ``P_s_f``, ``wall_time``,
    ``cells``, ``steps``, ``output``, ...); :func:`format_summary` makes it text."""
    cfg = load_config(path, list(overrides or ()))
    if output is None:
        raise ParameterError(["output = None: an output file (-o FILE.nc) is required"])
    _, summary, _ = simulate(cfg, output=output, progress=progress, keep_frames=False,
                             restart=restart)
    summary.pop("front_history", None)
    return summary


def format_summary(s: dict) -> str:
    lines = []
    if "ignited" in s and "sphere_N" in s:
        lines += _ignition_lines(s)
    return "\n".join(lines + [
        f"wave speed D = {s['D_measured']:.4f} m/s (steady {s['D_steady']:.4f}, rel. diff {s['D_rel_error']:+.2e})",
        f"end state phi_f = {s['phi_f']:.6f} (steady {s['phi_f_steady']:.6f}), "
        f"P_s = {s['P_s_f'] / 1e6:.4f} MPa (steady {s['P_s_f_steady'] / 1e6:.4f})",
        f"front at {s['x_front'] * 1e3:.3f} mm, t = {s['t_end'] * 1e6:.3f} us; {s['cells']} cells, "
        f"{s['steps']} steps, wall {s['wall_time']:.2f} s ({s['cell_updates_per_s'] / 1e6:.2f} M cell-updates/s)",
        f"output: {s['output']}" + (f" (restart file {s['restart_file']})" if s.get("restart_file") else ""),
    ])


def _ignition_lines(s: dict) -> list:
    us, mm = 1e6, 1e3
    kind = "inert" if s.get("inert") else "reactive"
    out = [f"hot-spot spheres: N = {s['sphere_N']}, {kind}, {s['sphere_steps']} sphere steps "
           f"({s['sphere_substeps']} hydro steps each), "
           f"{s['sphere_node_updates_per_s'] / 1e6:.1f} M node-updates/s"]
    if s.get("first_ignition_zone", "none") == "none":
        out.append("no ignition")
    else:
        out.append(f"first ignition: cell {s['first_ignition_cell']} at t = {s['first_ignition_time'] * us:.3f} us, "
                   f"{s['first_ignition_distance'] * mm:.3f} mm from the piston "
                   f"(initially {s['first_ignition_x0'] * mm:.3f} mm): {s['first_ignition_zone']} ignition")
        if s["ignition_zone"] == "none":
            out.append(f"face ignition only (within x_face = {s['x_face'] * mm:.3f} mm of the piston): "
                       f"ignited = 0")
        elif s["ignition_cell"] != s["first_ignition_cell"]:
            out.append(f"ignition beyond the face: cell {s['ignition_cell']} at t = {s['ignition_time'] * us:.3f} us, "
                       f"{s['ignition_distance'] * mm:.3f} mm from the piston: {s['ignition_zone']} ignition")
    out.append(f"peak centre T_hat: {s['T_hat_peak_face']:.1f} K at the face, {s['T_hat_peak_startup']:.1f} K "
               f"in the start-up zone, {s['T_hat_peak_steady']:.1f} K in the steady wave")
    tol = s["steady_tol"]
    if "x_startup" in s:
        out.append(f"zones by distance: start-up to x_startup = {s['x_startup'] * mm:.3f} mm")
    elif np.isfinite(s["t_steady"]):
        out.append(f"wave steady (|D/D_steady - 1| <= {tol:g}) from t = {s['t_steady'] * us:.3f} us, "
                   f"front at {s['x_front_steady'] * mm:.3f} mm")
    else:
        out.append(f"wave not yet steady (|D/D_steady - 1| > {tol:g} at the end): all ignition beyond "
                   f"the face is start-up ignition")
    return out
