"""The output cadence of a tube run: when frames, profiles and restart
files are due, and the time a frame is written with (docs/output.md).
"""
from __future__ import annotations

import numpy as np

CADENCE_TOL = 1e-9             # a time this close below a multiple of a cadence is on it (rounding)


def next_multiple(t, every):
    """The first multiple of ``every`` (s) after ``t`` (s), ``t`` itself
    counting as reached when within 1e-9 ``every`` below a multiple (sums
    of steps land there to rounding): the cadence of frames, profiles and
    restart files."""
    return (np.floor(t / every + CADENCE_TOL) + 1.0) * every


def on_cadence(t, every):
    """The time a frame is written with: ``t`` (s) as the multiple of
    ``every`` (s) it is to round-off (within ``CADENCE_TOL * every``, the
    tolerance of :func:`next_multiple`: the steps land on the frame time),
    to 12 significant digits, since 10 x 1e-6 s is 9.999999999999999e-06
    in floating point and the frame is at 10 us; ``t`` unchanged off the
    cadence (a run's last frame, at its stop)."""
    k = np.round(t / every)
    return float(f"{k * every:.12g}") if abs(t - k * every) <= CADENCE_TOL * every else t
