"""A transient tube run, configured, then run(): the
Controller of the solver, as PyClaw's. It owns the run loop and the output
cadence; the kernels (the bulk schemes of :mod:`.schemes`, :mod:`.spheres`)
see arrays and floats only.

    run = TubeRun("runs/hmx_piston_85p6.toml", output="run.nc", progress=True)
    ds = run.run()            # frames (if kept) as an xarray Dataset
    run.summary               # wave speed, end state, ignition report, costs

Set-up builds the bed at rest, the drive (and the steady wave's history
for the ``steady-history`` drive, the file's for ``table``), the bulk of
the scheme ``[run] scheme`` names (:func:`.schemes.scheme_class`), the
spheres and the ignition log (:class:`~meso_ddt.transient.zones.IgnitionLog`).
Each :meth:`step_chunk` advances the bulk to the next frame time or by one
chunk (a scheme with dense output, ``DENSE``, ignores the frame times: its
frames inside a step are interpolated, :meth:`dense_frames`; it lands on
the restart-file times), then the
spheres over the bulk's stage record, checks the state's health and logs
the front and the ignitions (the zones); :meth:`write_frame` streams a
frame, :meth:`checkpoint` writes a restart file (at a step's end). SIGINT/SIGTERM stop the run after the current chunk: a final frame
is written, the file closed, then KeyboardInterrupt is raised. A
non-finite state, ``phi`` or ``phi_tilde`` outside (0, 1), or a
non-positive temperature stops the run with :class:`HealthError` naming the
variable, cell, time and step; the last good frame stays in the file.
"""
from __future__ import annotations

import os
import time as _time

import numpy as np

from .._numba import CompileTimer
from ..ioerrors import WRITE_ERRORS, Interrupted, failure
from ..output import check_writable
from ..params import ParameterError
from ..progress import Progress
from ..steady.endstate import end_state
from . import state as st
from .boundaries import piston_velocity
from .config import RunConfig, config_from_dict, load_config
from .drives import full_speed_time
from .health import BULK_RANGES, HealthError, bad_value, in_range
from .fields import CELL_FIELDS, blend_sphere_fields, cell_fields, sphere_field_names, sphere_fields, sphere_weights
from ..sphere.layout import SP_SKIP_E
from .spheres import CELL_STATE, CELL_T_IGN, CELL_TAVG, CELL_TMAX, CELL_TPEAK, CELL_TPEAK_TIME, SPHERE_IGNITED
from .front import end_state_behind, wave_formed, wave_speed
from .stepper import front_position
from .layout import TITLE, frames_dataset
from .checkpoint import read_restart
from .signals import SignalFlag
from .writer import FrameWriter
from .build import initial_bulk, make_spheres  # noqa: F401 (the run's pieces; re-exported)
from .cadence import CADENCE_TOL, next_multiple, on_cadence  # noqa: F401 (re-exported)
from .zones import IgnitionLog, foot_level



def as_config(config, overrides=()) -> RunConfig:
    """A RunConfig from a RunConfig, a config dict (TOML layout) or a TOML path."""
    if isinstance(config, RunConfig):
        return config_from_dict(config.data, overrides) if overrides else config
    if isinstance(config, dict):
        return config_from_dict(config, overrides)
    return load_config(config, overrides)


class TubeRun:
    """One piston-driven tube run (see the module docstring).

    ``config``: a RunConfig, a config dict (TOML layout) or a TOML path.
    ``output``: netCDF path to stream frames to (optional). ``keep_frames``:
    also keep them in memory for :meth:`run`'s Dataset. ``drive_table``:
    the (2, n) table of the ``steady-history`` drive, if already computed
    (the ``table`` drive reads its file, :func:`~.drives.drive_table`).
    ``restart``: a restart file written by an earlier run of the same
    config (only ``run.t_end`` and ``run.front_fraction`` may differ); the
    run continues from it bit for bit, appending to ``output`` (which must
    hold the frames written up to the checkpoint). With
    ``output.checkpoint_every`` set, a restart file ``OUTPUT.restart.nc`` is
    written every that much simulated time and at the end."""

    def __init__(self, config, output=None, progress=False, keep_frames=True, drive_table=None,
                 restart=None):
        cfg = self.cfg = as_config(config)
        self.output = output
        self.keep_frames = keep_frames
        self._restart = read_restart(restart, cfg, output) if restart is not None else None
        if output is not None:
            msg = check_writable(output)
            if msg:
                raise ParameterError([msg])
        p = self.params = cfg.params
        self.es = end_state(cfg.u_p, p)
        self.bulk = initial_bulk(cfg, drive_table)
        self.phi_mid = 0.5 * (p.phi0 + self.es.phi_f)
        self.cells = np.arange(0, cfg.n_cells, cfg.cell_stride)
        self.spheres = make_spheres(cfg)
        dx = cfg.length / cfg.n_cells
        x0 = (np.arange(cfg.n_cells) + 0.5) * dx           # initial distance from the piston
        sp = cfg.spheres
        self.phi_foot = foot_level(p.phi0, self.es.phi_f)
        self.log = IgnitionLog(x0, cfg.x_face, sp.x_startup, self.es.D, float(sp.steady_tol), sp.stop, p.phi0,
                               self.phi_foot, self.phi_mid, self.u_piston)
        self.fields = CELL_FIELDS + (sphere_field_names(self.spheres) if self.spheres is not None else ())
        self.with_profiles = self.spheres is not None and cfg.profiles
        self.x_stop = cfg.front_fraction * cfg.length
        self.t_end = cfg.t_end if cfg.t_end is not None else np.inf
        self.toml_text = cfg.to_toml()
        self.info = self._info_attrs()
        self.writer = self._open_writer()
        self.ck_path = f"{output}.restart.nc" if (cfg.checkpoint_every is not None and output is not None) else None
        self.frames = []
        self.bar = Progress(enabled=progress)
        self.x_front = 0.0
        self.next_frame = cfg.frame_every
        self.next_profile = cfg.profile_every
        self.next_ckpt = cfg.checkpoint_every if (cfg.checkpoint_every and self.ck_path) else np.inf
        self.summary = None
        self.record = None          # the typed ignition record (meso_ddt.records), with spheres
        self.wall = 0.0
        self.compile_time = 0.0

    # set-up -----------------------------------------------------------
    def u_piston(self, t) -> float:
        """Piston speed (m/s) of the run's drive at time ``t`` (s)."""
        b = self.bulk
        return float(piston_velocity(float(t), b.s, b.piston_table))

    def _info_attrs(self) -> dict:
        cfg, es, sph = self.cfg, self.es, self.spheres
        info = {"u_p": cfg.u_p, "ignited": 0, "scheme": cfg.scheme, "drive": cfg.drive, "t_ramp": cfg.t_ramp,
                "dx": cfg.length / cfg.n_cells, "length": cfg.length, "order": cfg.order,
                "limiter": cfg.limiter, "cfl": cfg.cfl, "equilibrium_phi_tilde": int(cfg.equilibrium_phi_tilde),
                "D_steady": es.D, "phi_f_steady": es.phi_f, "P_s_f_steady": es.P_s_f}
        if cfg.table is not None:
            info["table"] = cfg.table
        if sph is not None:
            lg = self.log
            info.update(N=sph.N, r_o=sph.grid.r_o, inert=int(sph.z == 0.0), substeps=sph.substeps,
                        skip=int(sph.sp[SP_SKIP_E] >= 0), x_face=lg.x_face, T_cut=float(self.cfg.spheres.T_cut),
                        steady_tol=lg.tol)
            if lg.x_startup is not None:
                info["x_startup"] = lg.x_startup
        return info

    def _open_writer(self):
        if self.output is None:
            return None
        try:
            loop = None if self._restart is None else self._restart[1]
            return FrameWriter(self.output, self.cells, TITLE, self.toml_text,
                               self.info, fields=self.fields,
                               r=self.spheres.grid.r if self.with_profiles else None,
                               append_at=None if loop is None else loop["frames_written"],
                               profile_at=0 if loop is None else loop["profiles_written"])
        except ValueError as e:
            raise ParameterError([str(e)]) from None

    # the loop ---------------------------------------------------------
    def run(self):
        """Run to the end (t_end, the front at front_fraction of the bed, or
        the sphere stop mode); returns the frames as an ``xarray.Dataset``
        if they were kept, else None. The summary is in :attr:`summary`."""
        wall0 = _time.perf_counter()
        signals = SignalFlag()
        timer = CompileTimer().__enter__()
        try:
            if self._restart is None:
                self.write_frame()
            else:
                self._resume()
            while True:
                stop_now = self.step_chunk()
                done = (self.bulk.t >= self.t_end or self.x_front >= self.x_stop or stop_now
                        or signals.caught is not None)
                if done and self.spheres is not None:
                    self.spheres.sync()         # multirate spheres behind the bulk catch up
                self.dense_frames()
                frame = self.bulk.t >= self.next_frame or done
                if frame:
                    self.write_frame()
                    self.next_frame = next_multiple(self.bulk.t, self.cfg.frame_every)
                # restart files at a frame, or (dense output) at the step landed on the checkpoint time
                if (frame or self.bulk.DENSE) and self.ck_path is not None and (
                        self.bulk.t >= self.next_ckpt or (done and signals.caught is None)):
                    self.next_ckpt = next_multiple(self.bulk.t, self.cfg.checkpoint_every)
                    self.checkpoint()
                frac = max(self.x_front / self.x_stop, self.bulk.t / self.t_end if np.isfinite(self.t_end) else 0.0)
                self.bar.update(frac, f"t = {self.bulk.t * 1e6:9.3f} us  front = {self.x_front * 1e3:8.4f} mm",
                                force=done)
                if done:
                    break
            self._flush_output()            # the run's wall includes the frames still being written
        except BaseException as e:
            if self.writer is not None:     # (a write failure of the writer's thread, if any, is lost to e)
                self.writer.close({"status": f"stopped: {type(e).__name__}: {' '.join(str(e).split())}"},
                                  report=False)
            raise
        finally:
            timer.__exit__(None, None, None)
            signals.restore()
            self.bar.close()
        self.wall = _time.perf_counter() - wall0
        self.compile_time = timer.seconds
        return self._finish(signals.caught)

    def step_chunk(self) -> bool:
        """Advance to the next frame time (or t_end) by one chunk: the bulk
        (its CHUNK steps, or with spheres the steps of one sphere step), then
        the spheres over the bulk's stage record; check the health of the
        state and log the front and the ignitions. Returns True if the
        sphere stop mode says stop."""
        b, sph = self.bulk, self.spheres
        # a dense-output bulk lands on restart-file times only (a run to t_end = such a time restarts
        # as the longer run goes on), the others on frame times too
        t_stop = min(self.next_ckpt if b.DENSE else self.next_frame, self.t_end)
        self._sph0 = None
        if sph is None:
            b.advance(t_stop, b.CHUNK)
        else:
            rec = b.step(t_stop)
            if rec is not None:
                if b.DENSE and rec.t > self.next_frame:     # frames inside: keep the spheres' start
                    prof = self.with_profiles and rec.t >= self.next_profile
                    self._sph0 = (rec.t0, sphere_fields(sph, b, self.params, profiles=prof))
                sph.advance(rec)
        bad = self._health(full=b.t >= self.next_frame)
        if bad:
            raise HealthError(bad)
        self.x_front = front_position(b.x_f, b.phi, self.phi_mid)
        self.log.note_front(b.t, self.x_front, b.phi)
        if sph is None:
            return False
        ig = np.flatnonzero(sph.cells[:, CELL_STATE] == SPHERE_IGNITED)
        return self.log.note_spheres(ig, sph.cells[:, CELL_T_IGN], b.x, b.x_f[0])

    def profile_due(self, t) -> bool:
        """Whether the frame at ``t`` (s) carries the radial profiles: the
        first frame and the first at or after each multiple of
        ``output.profile_every`` (so a restarted run writes the profiles of
        the run it continues); advances the next profile time."""
        pe = self.cfg.profile_every
        due = self.with_profiles and (t == 0.0 or t >= self.next_profile)
        if due and t >= self.next_profile:
            self.next_profile = next_multiple(t, pe)
        return due

    def dense_frames(self):
        """With a dense-output bulk (``DENSE``), the frames whose times fall
        inside the step just taken (before its end; one at its end is the
        run loop's): the bulk from its interpolant (``at(t)``), the spheres
        between their states at the step's ends
        (:func:`~.fields.sphere_weights`, :func:`~.fields.blend_sphere_fields`)."""
        b = self.bulk
        if not b.DENSE:
            return
        while self.next_frame < b.t:
            t = self.next_frame
            self.write_frame(b.at(t), None if self.spheres is None else (*self._sph0, b.t))
            self.next_frame = next_multiple(t, self.cfg.frame_every)

    def write_frame(self, b=None, step=None):
        """Stream the current state as a frame (and keep it if asked), with
        the profiles where :meth:`profile_due`; or, inside a bulk step
        ``step = (t0, sphere fields at t0, t1)``, the bulk ``b`` at its time
        and the spheres between the step's ends. The arrays are new for each
        frame: the writer's thread writes them later."""
        b = self.bulk if b is None else b
        p, sph = self.params, self.spheres
        f = cell_fields(b, p)
        f["t_arr"] = np.where(self.log.t_arr <= b.t, self.log.t_arr, np.nan)    # arrivals by the frame's time
        if sph is not None:
            sf = sphere_fields(sph, b, p, profiles=self.profile_due(b.t))
            if step is not None:
                t0, sf0, t1 = step
                sf = blend_sphere_fields(sf0, sf, sphere_weights(b.t, t0, t1, sf0, sf, sph.cells[:, CELL_T_IGN]))
            f.update(sf)
        stride = self.cfg.cell_stride
        f = {k: v[::stride] for k, v in f.items()}
        sc = {"x_front": front_position(b.x_f, b.phi, self.phi_mid), "x_piston": b.x_f[0],
              "u_piston": piston_velocity(b.t, b.s, b.piston_table), "P_piston": float(f["P"][0])}
        bad = bad_value("T", f["T"], b.t, b.steps, lo=0.0, hi=None, cells=self.cells)
        if bad:
            raise HealthError(bad)
        if self.writer is not None:
            try:
                self.writer.write(on_cadence(b.t, self.cfg.frame_every), f, sc)
            except WRITE_ERRORS as e:
                raise self._write_failed(e, self.output, sum(v.nbytes for v in f.values()), t=b.t) from None
            self._t_kept, self._k_kept = b.t, self.writer.k
        if self.keep_frames:
            self.frames.append((on_cadence(b.t, self.cfg.frame_every), f, sc))

    # what the files on disk hold (the last frame written, the restart
    # file's time) and where a resumed run started (steps, node updates)
    _t_kept = None
    _k_kept = 0                 # frames written whole (a failed write's frame may be in part)
    _ck_time = None
    _steps0 = 0
    _nodes0 = 0

    def kept_text(self) -> str:
        """What the output and the restart file hold now (one clause)."""
        text = (f"kept: {self._k_kept} frames (t = 0 to {self._t_kept * 1e6:.4g} us) in {self.output}"
                if self._t_kept is not None else f"kept: no frames in {self.output}")
        if self._ck_time is not None:
            return text + f" and the restart file {self.ck_path} (t = {self._ck_time * 1e6:.4g} us)"
        if self.ck_path is None:
            return text + "; no restart file (set output.checkpoint_every to write one): a rerun starts at t = 0"
        return text + "; no restart file written yet: a rerun starts at t = 0"

    def _write_failed(self, exc, path, need=0, t=None):
        """The :class:`~meso_ddt.ioerrors.WriteFailure` of a failed write of
        ``path`` (``need``: bytes the write wanted): says what the files
        keep; the output is closed (its frames so far stay readable)."""
        err = failure(exc, path, self.bulk.t if t is None else t, need=need)      # t: the frame's
        w, self.writer = self.writer, None
        if w is not None:
            try:
                w.close({"status": f"stopped: {err.headline()}"})
            except WRITE_ERRORS:
                pass
            if w.written < self._k_kept:    # handed over, not written whole (the writer's thread failed)
                self._k_kept, self._t_kept = w.written, w.t_written
        err.kept = self.kept_text()
        err.restart = self.ck_path if self._ck_time is not None else None
        return err

    def checkpoint(self):
        """Write the restart file (every array and scalar of the bulk and the
        Spheres, and the loop's state), atomically: a failed write keeps the
        previous restart file."""
        from .checkpoint import nbytes, save
        self._flush_output()                # the restart file says the output holds these frames
        loop = {"next_frame": self.next_frame, "next_ckpt": self.next_ckpt, "next_profile": self.next_profile,
                "frames_written": self.writer.k if self.writer is not None else 0,
                "profiles_written": self.writer.kp if self.writer is not None else 0}
        loop.update(self.log.state())
        objects = {"bulk": self.bulk, "spheres": self.spheres}
        try:
            save(self.ck_path, objects, loop, self.toml_text)
        except WRITE_ERRORS as e:
            raise self._write_failed(e, self.ck_path, nbytes(objects)) from None
        self._ck_time = self.bulk.t

    def _flush_output(self):
        """Write and sync every frame handed to the writer (its thread)."""
        if self.writer is not None:
            try:
                self.writer.flush()
            except WRITE_ERRORS as e:
                raise self._write_failed(e, self.output) from None

    def _resume(self):
        from .checkpoint import restore
        groups, loop = self._restart
        restore(self.bulk, groups["bulk"])
        if self.spheres is not None:
            restore(self.spheres, groups["spheres"])
        self.next_frame, self.next_ckpt, self.next_profile = loop["next_frame"], loop["next_ckpt"], loop["next_profile"]
        self.log.restore(loop)
        self._t_kept = self._ck_time = self.bulk.t
        self._k_kept = loop["frames_written"]
        self._steps0 = self.bulk.steps         # the rates count the resumed part only
        self._nodes0 = self.spheres.node_updates if self.spheres is not None else 0

    def _health(self, full=True):
        """First problem of the state after a chunk, or None. Without ``full``
        the spheres are checked through their per-cell max and average (a NaN
        or inf anywhere in a sphere reaches both; the sphere step itself
        refuses T_hat <= 0), and in full where those are bad."""
        b, sph = self.bulk, self.spheres
        for name, lo, hi in BULK_RANGES:
            a = getattr(b, name)
            if not in_range(a, lo, hi):
                return bad_value(name, a, b.t, b.steps, lo, hi)
        if sph is not None:
            c = sph.cells
            if full or not in_range(c[:, CELL_TAVG]) or not in_range(c[:, CELL_TMAX]):
                return bad_value("T_hat", sph.T, b.t, b.steps, lo=0.0)
        return None

    # the end ----------------------------------------------------------
    def _finish(self, caught):
        b, es, cfg, sph = self.bulk, self.es, self.cfg, self.spheres
        hist_t, hist_x = np.array(self.log.hist_t), np.array(self.log.hist_x)
        x_front = self.x_front
        phi_f, P_s_f = end_state_behind(b, x_front)
        formed = wave_formed(hist_t, hist_x, x_front, full_speed_time(cfg.drive, cfg.t_ramp, b.piston_table), phi_f)
        D = wave_speed(hist_t, hist_x, 0.5 * x_front, x_front) if formed else float("nan")
        wall = self.wall
        work = wall - self.compile_time         # update rates leave the compile out
        steps = b.steps - self._steps0          # ... and, after a restart, the part before it
        s = {
            "output": None if self.output is None else os.path.abspath(self.output),
            "u_p": cfg.u_p, "drive": cfg.drive, "wave_formed": int(formed),
            "D_measured": D, "D_steady": es.D, "D_rel_error": (D - es.D) / es.D,
            "phi_f": phi_f, "phi_f_steady": es.phi_f, "P_s_f": P_s_f, "P_s_f_steady": es.P_s_f,
            "x_front": float(x_front), "t_end": b.t, "wall_time": wall,
            "compile_time": self.compile_time, "cells": cfg.n_cells,
            "steps": b.steps, "cell_updates_per_s": cfg.n_cells * steps / work if work > 0 else float("nan"),
            "frames": len(self.frames) if self.keep_frames else (self.writer.k if self.writer else 0),
            "newton_max_iterations": int(b.acc[st.ACC_NEWTON_MAX]),
            "piston_impulse": float(b.acc[st.ACC_PISTON_IMPULSE]), "piston_work": float(b.acc[st.ACC_PISTON_WORK]),
            "scheme": cfg.scheme,
        }
        s.update(b.stats())
        if sph is not None:
            c = sph.cells
            self.record = self.log.record(c[:, CELL_TPEAK], c[:, CELL_TPEAK_TIME], c[:, CELL_T_IGN])
            s.update(self.record.encode())
            if hasattr(sph, "summary"):         # size classes: per class (docs/size_classes.md)
                s["size_classes"] = sph.summary(self.record)
            s.update({"sphere_N": sph.N, "sphere_substeps": sph.substeps, "sphere_steps": sph.chunks,
                      "sphere_node_updates": sph.node_updates,
                      "sphere_node_updates_per_s":
                          (sph.node_updates - self._nodes0) / work if work > 0 else float("nan"),
                      "inert": int(sph.z == 0.0)})
            if cfg.spheres.rate != "single":       # (the single-rate summary as pinned in tests/data)
                s.update({"sphere_rate": cfg.spheres.rate, "sphere_max_lag": int(cfg.spheres.rate_max_lag)})
            self.info["ignited"] = s["ignited"]
        s["front_history"] = (hist_t, hist_x)
        s["status"] = "completed" if caught is None else f"interrupted by {caught}"
        if self.ck_path is not None:
            s["restart_file"] = os.path.abspath(self.ck_path)
        self.summary = s
        if self.writer is not None:
            try:
                self.writer.close(s)
            except WRITE_ERRORS as e:       # the summary did not fit: the frames are all there
                raise self._write_failed(e, self.output) from None
        if caught is not None:
            restart = self.ck_path if self._ck_time is not None else None
            raise Interrupted(f"{caught}: stopped at t = {b.t * 1e6:.4g} us after {b.steps} steps; "
                              f"{self.kept_text()}", restart, resumable=restart is not None)
        if not self.keep_frames:
            return None
        return frames_dataset(self.frames, self.cells, self.info, self.toml_text, s, self.fields,
                              self.spheres.grid.r if self.with_profiles else None)


def run(config, output=None, progress=False):
    """Run a tube problem from a :class:`RunConfig`, a config dict (TOML
    layout) or a TOML path; returns the frames as an ``xarray.Dataset``
    (dimensions ``time``, ``cell``; summary figures in ``attrs``)."""
    return TubeRun(config, output=output, progress=progress).run()


def run_from_toml(path, overrides=(), output=None, progress=True, restart=None) -> dict:
    """``meso-ddt run CONFIG.toml [--set section.key=value ...] -o FILE.nc``
    (``path`` may also be an already validated RunConfig).

    Validates everything before the run (a :class:`ParameterError` with one
    one-line message per violation), streams frames to ``output``, shows a
    progress bar on stderr, and returns the summary as a dict
    (``D_measured``, ``D_steady``, ``phi_f``, ``P_s_f``, ``wall_time``,
    ``cells``, ``steps``, ``output``, ...)."""
    cfg = as_config(path, list(overrides or ()))
    if output is None:
        raise ParameterError(["output = None: an output file (-o FILE.nc) is required"])
    r = TubeRun(cfg, output=output, progress=progress, keep_frames=False, restart=restart)
    r.run()
    s = dict(r.summary)
    s.pop("front_history", None)
    return s
