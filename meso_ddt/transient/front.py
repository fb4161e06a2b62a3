"""The compaction front of a tube run, measured: its speed from the front
history, whether a wave formed, and the end state behind it (the run's
summary, :mod:`.tuberun`, compares them with the steady wave)."""
from __future__ import annotations

import numpy as np


def wave_speed(t, x_front, x_lo, x_hi):
    """Wave speed (m/s): least-squares slope of the front position over the
    samples with x_lo <= x_front <= x_hi; nan with fewer than 3 samples."""
    t, x = np.asarray(t), np.asarray(x_front)
    sel = (x >= x_lo) & (x <= x_hi)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(t[sel], x[sel], 1)[0])


def wave_formed(t, x_front, x_now, t_full, phi_f) -> bool:
    """Whether a compaction wave has formed whose speed can be measured
    (a run that stops before says so and prints no speed): a
    compacted region behind the front (``phi_f``, :func:`end_state_behind`,
    finite), and at least 3 front samples ``(t, x_front)`` in the fit window
    of :func:`wave_speed`, ``[x_now / 2, x_now]`` (m), all taken with the
    piston at full speed (``t >= t_full``, s,
    :func:`~meso_ddt.transient.drives.full_speed_time`)."""
    t, x = np.asarray(t), np.asarray(x_front)
    sel = (x >= 0.5 * x_now) & (x <= x_now)
    return bool(np.isfinite(phi_f) and sel.sum() >= 3 and t[sel].min() >= t_full)


def end_state_behind(b, x_front):
    """Mean (phi, P_s) of the compacted cells of the bulk ``b`` between 1/4 and 1/2 of the way
    from the piston face to the front (clear of start-up and of the wave)."""
    x = b.x
    xp = b.x_f[0]
    d = x_front - xp
    sel = (x >= xp + 0.25 * d) & (x <= xp + 0.5 * d)
    if not sel.any():
        return float("nan"), float("nan")
    return float(b.phi[sel].mean()), float(b.P_s()[sel].mean())
