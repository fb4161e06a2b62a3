"""Piston drives of a tube run, built at set-up (orchestration, not a
kernel): the code and the table each drive of
:mod:`~meso_ddt.transient.boundaries` needs.
"""
from __future__ import annotations

import numpy as np

DRIVES = {"impulsive": 0, "ramp": 1, "steady-history": 2}


def steady_history(u_p, params, n_max=20000):
    """Particle-velocity history (t, u) of the steady wave for the drive
    ``steady-history``, from :func:`meso_ddt.steady.solve` (inert, same
    Params, densely recorded: steps <= 10 ns, the bulk followed 60 us past
    the front, a small inert sphere). ``t`` starts at 0 (s), ``u`` in m/s
    (lab frame), ending at ``u_p``."""
    from ..steady import solve
    ds = solve(u_p, params=params, inert=True, N=8, h_max=1e-8, t_obs=60e-6)
    t = np.asarray(ds["t"].values, dtype=float)
    u = np.asarray(ds["u"].values, dtype=float)
    t = t - t[0]
    keep = np.concatenate([[True], np.diff(t) > 0.0])
    t, u = t[keep], u[keep]
    if t.size > n_max:
        idx = np.unique(np.linspace(0, t.size - 1, n_max).round().astype(int))
        t, u = t[idx], u[idx]
    return np.ascontiguousarray(t), np.ascontiguousarray(u)


def full_speed_time(drive, t_ramp) -> float:
    """Time (s) from which the piston drives the bed at its full speed
    ``u_p``: ``t_ramp`` for the ramp, 0 for the impulsive start and for the
    steady-history drive (its history is the steady wave's own, so the wave
    is the steady one from the start, DESIGN 3)."""
    return float(t_ramp) if drive == "ramp" else 0.0


def drive_table(cfg) -> np.ndarray:
    """The (2, n) table (times s, speeds m/s) of a run's drive: the steady
    wave's particle-velocity history for ``steady-history``, an unused
    placeholder otherwise."""
    if cfg.drive == "steady-history":
        return np.ascontiguousarray(np.vstack(steady_history(cfg.u_p, cfg.params)))
    return np.zeros((2, 2))
