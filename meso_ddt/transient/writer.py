"""Streaming netCDF4 writer for transient frames (docs/output.md), in the file
layout of :mod:`meso_ddt.transient.layout` (dimensions, variables, storage
types, chunking and attributes are defined there, once for this file and
the in-memory Dataset).

:meth:`FrameWriter.write` queues the frame and returns: a writer thread
writes the frames handed to it in blocks, one put per variable for the
frames of the last :data:`SYNC_EVERY` seconds of wall clock, and syncs the
file after each block, so that the solver does not wait for the file.
The frame-by-frame writes, each synced before the solver went on, made
the reference run 1.8 times as long as without a file, most of it the
305 syncs and the puts, one per variable and frame; the deflate now runs
on the thread while the solver steps (netCDF4 releases the GIL in its C
calls; ``scripts/bench_output.py``, docs/reliability.md).

What a crash loses: the file on disk holds every frame of the last block
synced, so a ``kill -9`` loses at most the frames handed over in the last
:data:`SYNC_EVERY` s or so (and the block being written, if the kill lands
in it). :meth:`FrameWriter.flush` (at every restart file) writes and syncs
everything handed over. A write that fails on the thread (a full disk) is
raised in the caller's thread by the next :meth:`~FrameWriter.write`,
:meth:`~FrameWriter.flush` or :meth:`~FrameWriter.close`;
:attr:`FrameWriter.written` says how many frames were written whole.
Only one thread calls the netCDF library at a time: the writer thread
between the first write and a flush or close, the caller's otherwise.

The per-cell variables (``t_arr(cell)``, the front arrival times) are those
of the last frame written. Scalar results are 0-d variables, settings and
the run's record global attributes (:func:`~.layout.split_scalars`).
"""
from __future__ import annotations

import atexit
import threading
import time
import weakref

import netCDF4
import numpy as np

from ..output import dtype_of, global_attrs, nc_attr, var_attrs
from .fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS, PROFILE_FIELDS
from .layout import CELL_INDEX, KIND, RADIUS, FrameLayout, split_scalars

# Wall-clock seconds between block writes, each synced: what a crash loses
# at most. Short enough that a frame is on disk well within a second (the
# kill -9 test reads the frames of half a second before), long enough that
# a block holds many frames of a fast run (a put and a sync cost the same
# for one frame as for fifty).
SYNC_EVERY = 0.25
# bytes of frames waiting for the thread before write() waits too (a disk
# slower than the solver must not fill the memory)
MAX_PENDING = 256 << 20

_OPEN = weakref.WeakSet()


@atexit.register
def _close_all():
    """At exit, write what open writers still hold and close their files (a
    run object dropped without close, or stopped by a second Ctrl-C)."""
    for w in list(_OPEN):
        try:
            w.close(report=False)
        except Exception:       # the process is ending: keep what is on disk
            pass


class FrameWriter:
    """Append frames of ``n_cells`` (already strided) cells to ``path``;
    ``r`` (m) the sphere's radial cell centres if profiles are written.
    ``append_at``/``profile_at``: continue a file (restart) from frame
    ``append_at`` and profile frame ``profile_at``. ``k``/``kp``: frames
    (profile frames) handed over; :attr:`written`/:attr:`t_written`: frames
    in the file written whole and the time of the last (s)."""

    def __init__(self, path, cell_index, title, config_toml="", attrs=None, fields=CELL_FIELDS,
                 r=None, append_at=None, profile_at=0):
        self.path = str(path)
        self.layout = FrameLayout(len(cell_index), tuple(fields), None if r is None else len(r))
        self.fields = self.layout.fields
        self.profiles = self.layout.profiles
        self._cond = threading.Condition()
        self._pending, self._pending_bytes = [], 0
        self._busy = self._closing = False
        self._urgent = 0
        self._error = None
        self._reported = False
        self._thread = None
        self.t_written = None
        if append_at is not None:
            self._reopen(int(append_at), int(profile_at), len(cell_index))
        else:
            self._create(cell_index, title, config_toml, attrs, r)
        self.written, self._kp_file = self.k, self.kp
        _OPEN.add(self)

    def _create(self, cell_index, title, config_toml, attrs, r):
        self.nc = netCDF4.Dataset(self.path, "w", format="NETCDF4")
        nc = self.nc
        results, settings = split_scalars(attrs or {})
        for k, v in {**global_attrs(title, config_toml), **settings}.items():
            nc.setncattr(k, nc_attr(v))
        for name, size in self.layout.dims().items():
            nc.createDimension(name, size)
        known = {CELL_INDEX: np.asarray(cell_index, dtype=np.int32), RADIUS: None if r is None else np.asarray(r)}
        for v in self.layout.variables():
            var = nc.createVariable(v.name, v.dtype, v.dims, **v.nc_args())
            var.setncatts(v.nc_attrs())
            if v.role in known:
                var[:] = known[v.role]
        self._results(results)
        self.k = 0
        self.kp = 0
        nc.sync()

    def _results(self, results: dict):
        """Write (or overwrite) scalar results as 0-d variables."""
        for name, value in results.items():
            if name not in self.nc.variables:
                self.nc.createVariable(name, dtype_of(name), ()).setncatts(var_attrs(name, KIND))
            self.nc[name].assignValue(np.asarray(value, dtype=dtype_of(name)))

    def _reopen(self, k, kp, n_cells):
        """Continue an existing file (restart): frames from index ``k`` on
        (profile frames from ``kp`` on) are (re)written, earlier ones kept."""
        self.nc = netCDF4.Dataset(self.path, "a")
        dims = self.nc.dimensions
        have = len(dims["t_frame"]) if "t_frame" in dims else -1       # -1: not a file of this layout
        have_p = len(dims["t_profile"]) if "t_profile" in dims else 0
        missing = [v.name for v in self.layout.variables() if v.name not in self.nc.variables]
        if have < k or (self.profiles and have_p < kp) or len(self.nc.dimensions["cell"]) != n_cells or missing:
            self.nc.close()
            raise ValueError(f"output = {self.path!r} does not hold the {k} frames of the run being "
                             f"restarted (it has {have if have >= 0 else 'no'} frames; cells or variables differ: {missing})")
        self.k = k
        self.kp = kp
        self.t_written = float(self.nc["t_frame"][k - 1]) if k > 0 else None

    # the caller's side ------------------------------------------------
    def write(self, t, fields, scalars):
        """Hand over the frame at time ``t`` (s): ``fields`` per cell (with
        the profiles, if this frame writes them), ``scalars`` per frame.
        The arrays are the writer's from then on: the caller hands over
        copies of its state (:meth:`.TubeRun.write_frame` builds new
        arrays for each frame) and must not change them. Raises the error
        of a failed write on the thread (once)."""
        self._check()
        profile = bool(self.profiles) and PROFILE_FIELDS[0] in fields
        names = self.fields + (self.profiles if profile else ()) + CELL_VARS
        f = {name: np.asarray(fields[name]) for name in names}
        frame = (t, f, {name: scalars[name] for name in FRAME_SCALARS}, profile)
        size = sum(a.nbytes for a in f.values())
        with self._cond:
            while self._pending_bytes > MAX_PENDING and self._error is None:
                self._cond.wait()
            self._pending.append(frame)
            self._pending_bytes += size
            if self._thread is None:
                self._thread = threading.Thread(target=self._run, name=f"FrameWriter({self.path})", daemon=True)
                self._thread.start()
            self._cond.notify_all()
        self.k += 1
        self.kp += profile

    def flush(self):
        """Write and sync every frame handed over (a restart file is about
        to say the file holds them); returns once the thread is idle, or
        raises the error of a failed write (once)."""
        with self._cond:
            self._urgent += 1
            self._cond.notify_all()
            try:
                while (self._pending or self._busy) and self._error is None and self._alive():
                    self._cond.wait()
            finally:
                self._urgent -= 1
        self._check()

    def close(self, attrs=None, report=True):
        """Write what was handed over, the run's scalars (results as
        variables, the rest as attributes: :func:`~.layout.split_scalars`)
        and close the file. With ``report``, a failed write on the thread
        not yet raised is raised first, the file left open for a close that
        records why the run stopped."""
        if self.nc is None:
            return
        self._stop_thread()
        if report:
            self._check()
        results, rest = split_scalars({}, attrs)
        self._results(results)
        classes = (attrs or {}).get("size_classes")
        if classes:
            from ..classes import class_variables
            for name, (dims, value, va) in class_variables(classes, KIND).items():
                if dims and "size_class" not in self.nc.dimensions:
                    self.nc.createDimension("size_class", len(value))
                if dims and name not in ("size_class", "R", "w"):
                    va = {**va, "coordinates": "R w"}       # CF auxiliary coordinates of size_class
                if name not in self.nc.variables:
                    self.nc.createVariable(name, value.dtype, dims).setncatts(va)
                self.nc[name][...] = value
        for k, v in rest.items():
            self.nc.setncattr(k, nc_attr(v))
        self.nc.close()
        self.nc = None
        _OPEN.discard(self)

    def _check(self):
        if self._error is not None and not self._reported:
            self._reported = True
            raise self._error

    def _alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def _stop_thread(self):
        """Let the thread write what is pending, then end it."""
        if self._thread is None:
            return
        with self._cond:
            self._closing = True
            self._cond.notify_all()
        self._thread.join()
        self._thread = None

    # the thread's side ------------------------------------------------
    def _due(self, last) -> bool:
        return bool(self._pending) and (self._urgent > 0 or self._closing or self._pending_bytes > MAX_PENDING
                                        or time.monotonic() - last >= SYNC_EVERY)

    def _run(self):
        """The writer thread: a block of every frame pending, at most every
        :data:`SYNC_EVERY` s (at once when flushed or closed), then a sync."""
        last = time.monotonic()
        while True:
            with self._cond:
                while not self._due(last):
                    if self._closing and not self._pending:
                        return
                    self._cond.wait(max(0.0, last + SYNC_EVERY - time.monotonic()) if self._pending else None)
                block, self._pending, self._pending_bytes = self._pending, [], 0
                self._busy = True
                self._cond.notify_all()
            try:
                self._write_block(block)
                self.nc.sync()
            except BaseException as e:      # raised in the caller's thread (write, flush, close)
                with self._cond:
                    self._error, self._busy = e, False
                    self._pending, self._pending_bytes = [], 0
                    self._cond.notify_all()
                return
            last = time.monotonic()
            with self._cond:
                self.written += len(block)
                self.t_written = block[-1][0]
                self._busy = False
                self._cond.notify_all()

    def _write_block(self, block):
        """Append the frames of ``block``, ``[(t, fields, scalars, profile), ...]``:
        one put per variable (the frame-by-frame puts cost as much each)."""
        nc, k, n = self.nc, self.written, len(block)
        nc["t_frame"][k:k + n] = np.array([f[0] for f in block])
        for name in self.fields:
            nc[name][k:k + n, :] = np.stack([f[1][name] for f in block])
        prof = [f for f in block if f[3]]
        if prof:
            kp, m = self._kp_file, len(prof)
            nc["t_profile"][kp:kp + m] = np.array([f[0] for f in prof])
            for name in self.profiles:
                nc[name][kp:kp + m, :, :] = np.stack([f[1][name] for f in prof])
            self._kp_file += m
        for name in FRAME_SCALARS:
            nc[name][k:k + n] = np.array([f[2][name] for f in block])
        for name in CELL_VARS:
            nc[name][:] = block[-1][1][name]
