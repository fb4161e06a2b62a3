"""Piston drives of a tube run, built at set-up (orchestration, not a
kernel): the code and the table each drive of
:mod:`~meso_ddt.transient.boundaries` needs, and the reader of a measured
piston-velocity history (drive ``table``, :func:`read_table`).
"""
from __future__ import annotations

import math
import os
import re

import numpy as np

from ..spec import ParameterError

DRIVES = {"impulsive": 0, "ramp": 1, "steady-history": 2, "table": 3}
_SEP = re.compile(r"[,;\s]+")


def read_table(path, what: str = "table") -> tuple[np.ndarray, np.ndarray]:
    """(times s, speeds m/s) of a piston-velocity history: a two-column
    text file, one ``time, speed`` pair a line (separated by a comma,
    semicolon or white space); ``#`` starts a comment, blank lines are
    skipped, and the first line with content may be a header (non-numeric).
    Times must be finite, the first >= 0 and each after the previous;
    speeds finite and >= 0; at least two rows. Every violation is reported
    at once, as a :class:`ParameterError` naming ``what``, the file and the
    line (``table = 'x.csv' line 7: time 1e-06 s is not after the previous,
    2e-06 s``)."""
    p = str(path)
    head = f"{what} = {p!r}"
    try:
        with open(p, encoding="utf-8", errors="replace") as fh:
            lines = fh.read().splitlines()
    except FileNotFoundError:
        raise ParameterError([f"{head}: file not found"]) from None
    except OSError as e:
        raise ParameterError([f"{head}: cannot read: {e.strerror or e}"]) from None
    errors, ts, us = [], [], []
    first = True
    t_prev = None
    for n, line in enumerate(lines, start=1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        cols = [c for c in _SEP.split(text) if c]
        try:
            vals = [float(c) for c in cols]
        except ValueError:
            vals = None
        if vals is None and first:          # the header
            first = False
            continue
        first = False
        where = f"{head} line {n}"
        if vals is None or len(vals) != 2:
            errors.append(f"{where}: {text!r} is not a pair of numbers 'time, speed' (s, m/s)")
            continue
        t, u = vals
        ok = True
        if not math.isfinite(t):
            errors.append(f"{where}: time {t!r} is not finite: must be a finite number (s)")
            ok = False
        elif t_prev is None and t < 0.0:
            errors.append(f"{where}: time {t!r} is out of range: the first time must be >= 0 s")
            ok = False
        elif t_prev is not None and not t > t_prev:
            errors.append(f"{where}: time {t!r} is not after the previous, {t_prev!r}: times must "
                          f"increase strictly (s)")
            ok = False
        if not (math.isfinite(u) and u >= 0.0):
            errors.append(f"{where}: speed {u!r} is out of range: must be >= 0 m/s and finite")
            ok = False
        if math.isfinite(t):
            t_prev = t if t_prev is None else max(t_prev, t)
        if ok:
            ts.append(t)
            us.append(u)
    if not errors and len(ts) < 2:
        errors.append(f"{head}: {len(ts)} rows of 'time, speed': needs at least 2")
    if errors:
        raise ParameterError(errors)
    return np.array(ts, dtype=float), np.array(us, dtype=float)


def table_path(table: str, base_dir=None) -> str:
    """Absolute path of a ``piston.table`` file: relative paths are taken
    from ``base_dir`` (the run file's directory when the config is loaded
    from a file) or else from the current directory."""
    p = os.path.expanduser(str(table))
    if not os.path.isabs(p) and base_dir is not None:
        p = os.path.join(base_dir, p)
    return os.path.abspath(p)


def steady_history(u_p, params, n_max=20000):
    """Particle-velocity history (t, u) of the steady wave for the drive
    ``steady-history``, from :func:`meso_ddt.steady.solve` (inert, same
    Params, densely recorded: steps <= 10 ns, the bulk followed 60 us past
    the front, a small inert sphere). ``t`` starts at 0 (s), ``u`` in m/s
    (lab frame), ending at ``u_p``."""
    from ..steady import solve
    ds = solve(u_p, params=params, inert=True, N=8, h_max=1e-8, t_obs=60e-6)
    t = np.asarray(ds["t_particle"].values, dtype=float)
    u = np.asarray(ds["u"].values, dtype=float)
    t = t - t[0]
    keep = np.concatenate([[True], np.diff(t) > 0.0])
    t, u = t[keep], u[keep]
    if t.size > n_max:
        idx = np.unique(np.linspace(0, t.size - 1, n_max).round().astype(int))
        t, u = t[idx], u[idx]
    return np.ascontiguousarray(t), np.ascontiguousarray(u)


def full_speed_time(drive, t_ramp, piston_table=None) -> float:
    """Time (s) from which the piston drives the bed at its full speed
    ``u_p``: ``t_ramp`` for the ramp (also when set by ``accel``: t_ramp =
    u_p/accel), 0 for the impulsive start and for the steady-history drive
    (its history is the steady wave's own, so the wave is the steady one
    from the start); for the ``table`` drive (``piston_table`` (2, n):
    times s, speeds m/s) the start of the table's final stretch at its
    last speed: the earliest time from which every later row has the last
    speed (the last time if the row before differs)."""
    if drive == "ramp":
        return float(t_ramp)
    if drive == "table":
        t, u = np.asarray(piston_table[0]), np.asarray(piston_table[1])
        k = t.size - 1
        while k > 0 and u[k - 1] == u[-1]:
            k -= 1
        return float(t[k])
    return 0.0


def drive_table(cfg) -> np.ndarray:
    """The (2, n) table (times s, speeds m/s) of a run's drive: the steady
    wave's particle-velocity history for ``steady-history``, the file's
    history (:func:`read_table` of the resolved ``piston.table``) for
    ``table``, an unused placeholder otherwise."""
    if cfg.drive == "steady-history":
        return np.ascontiguousarray(np.vstack(steady_history(cfg.u_p, cfg.params)))
    if cfg.drive == "table":
        return np.ascontiguousarray(np.vstack(read_table(cfg.table)))
    return np.zeros((2, 2))
