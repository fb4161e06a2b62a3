"""Where a hot spot ignited: at the piston face, in the start-up transient,
or in the steady compaction wave (issue 4, DESIGN 1.6 and 3).

The piston start overheats hot spots near the piston, and how far that
reaches depends on the drive (a 20 us ramp still leaves the wave
overdriven by ~1e-3 at 15 mm). A fixed distance therefore cannot say
whether an ignition is the steady wave's; the wave's own history can:

* ``face``: the cell started within ``x_face`` (default 4 R) of the piston,
  a layer thinner than a few grains, outside the continuum model;
* ``steady-wave``: from the time the compaction front reached the cell
  until its hot spot peaked (or ignited), the local wave speed ``D(t)``
  stayed within ``steady_tol`` (relative, default 1e-3) of the steady
  wave's ``D`` for the same piston speed (:func:`meso_ddt.steady.end_state`);
* ``start-up``: anything else beyond the face.

``D(t)`` is the least-squares slope of the front position (``phi`` half way
from ``phi0`` to ``phi_f``) over a window of ``WINDOW`` seconds centred on
each sample (one-sided at the ends). A fixed ``x_startup`` (m) may still be
given, in which case the zones are by initial distance, as before.
"""
from __future__ import annotations

import numpy as np

WINDOW = 2e-6          # s: the front crosses ~60 cells of 10 um in that time


def local_speed(t, x, window=WINDOW):
    """Local wave speed (m/s) at each sample of the front history
    ``(t, x)``: least-squares slope over ``[t_k - window/2, t_k + window/2]``;
    nan where the window holds fewer than 3 samples."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n = t.size
    if n == 0:
        return np.zeros(0)
    ts = t - t.mean()                     # shifted: the sums below cancel less
    c1 = np.concatenate(([0.0], np.cumsum(ts)))
    c2 = np.concatenate(([0.0], np.cumsum(ts * ts)))
    cx = np.concatenate(([0.0], np.cumsum(x)))
    ctx = np.concatenate(([0.0], np.cumsum(ts * x)))
    lo = np.searchsorted(t, t - 0.5 * window, side="left")
    hi = np.searchsorted(t, t + 0.5 * window, side="right")
    m = (hi - lo).astype(float)
    St, Stt = c1[hi] - c1[lo], c2[hi] - c2[lo]
    Sx, Stx = cx[hi] - cx[lo], ctx[hi] - ctx[lo]
    den = m * Stt - St * St
    with np.errstate(invalid="ignore", divide="ignore"):
        D = (m * Stx - St * Sx) / den
    D[(m < 3) | ~(den > 0)] = np.nan
    return D


def speed_deviation(t, x, D_steady, window=WINDOW):
    """|D(t) / D_steady - 1| at each sample (inf where D is undefined)."""
    dev = np.abs(local_speed(t, x, window) / D_steady - 1.0)
    dev[~np.isfinite(dev)] = np.inf
    return dev


def steady_since(t, x_front, dev, tol):
    """(time, front position) from which the wave stays within ``tol`` of
    steady to the end of the history; (nan, nan) if it is not steady at
    the end."""
    bad = np.flatnonzero(dev > tol)
    if bad.size == 0:
        return float(t[0]), float(x_front[0])
    k = int(bad[-1]) + 1
    if k >= len(t):
        return float("nan"), float("nan")
    return float(t[k]), float(x_front[k])


def zones_of_cells(x0, x_face, x_startup, t_pass, t_event, t, dev, tol):
    """Zone per cell (0 face, 1 start-up, 2 steady wave, -1 the front has
    not reached the cell) for cells initially ``x0`` (m) from the piston,
    reached by the front at ``t_pass`` and whose hot spot peaked or ignited
    at ``t_event`` (s); ``dev`` from :func:`speed_deviation` on the samples
    ``t`` (see the module docstring)."""
    out = np.full(len(x0), -1, dtype=np.int64)
    if len(t) == 0:
        return out
    bad = np.concatenate(([0], np.cumsum(dev > tol)))     # unsteady samples before index k
    for c in range(len(x0)):
        if x0[c] <= x_face:
            out[c] = 0
        elif not np.isfinite(t_pass[c]):
            continue
        elif x_startup is not None:
            out[c] = 1 if x0[c] <= x_startup else 2
        else:
            i0 = np.searchsorted(t, t_pass[c], side="left")
            i1 = max(np.searchsorted(t, t_event[c], side="right"), i0 + 1)
            out[c] = 1 if bad[min(i1, len(t))] - bad[min(i0, len(t) - 1)] > 0 else 2
    return out


ZONE_NAMES = ("face", "start-up", "steady-wave")


def zone(x0, x_face, x_startup, t_pass, t_event, t, dev, tol):
    """Zone name of one hot spot (see :func:`zones_of_cells`); a cell the
    front has not reached counts as start-up."""
    k = zones_of_cells(np.array([x0]), x_face, x_startup, np.array([t_pass]), np.array([t_event]),
                       t, dev, tol)[0]
    return ZONE_NAMES[max(k, 1) if k < 0 else k]


class IgnitionLog:
    """The ignition bookkeeping of a tube run: the front's history, when
    the front reached each cell, the first ignition anywhere and the first
    beyond the face layer, each with its zone (module docstring).

    ``x0`` (m): the cells' initial distances from the piston; ``x_face``,
    ``x_startup`` (m, or None), ``D_s`` the steady wave speed (m/s),
    ``tol`` the steadiness tolerance, ``stop`` the run's stop mode ("any",
    "beyond-face", "never")."""

    def __init__(self, x0, x_face, x_startup, D_s, tol, stop):
        self.x0 = np.asarray(x0, dtype=float)
        self.x_face = float(x_face)
        self.x_startup = None if x_startup is None else float(x_startup)
        self.D_s = float(D_s)
        self.tol = float(tol)
        self.stop = stop
        self.t_pass = np.full(self.x0.size, np.nan)   # when the front reached each cell (s)
        self.hist_t = [0.0]
        self.hist_x = [0.0]
        self.ign = {"first": None, "beyond_face": None, "n_ignited": 0}

    # loop state (restart files) -----------------------------------------
    def state(self) -> dict:
        return {"hist_t": np.array(self.hist_t), "hist_x": np.array(self.hist_x), "ign": self.ign,
                "t_pass": self.t_pass}

    def restore(self, loop: dict) -> None:
        self.hist_t, self.hist_x = list(loop["hist_t"]), list(loop["hist_x"])
        self.ign.update(loop["ign"])
        self.t_pass[:] = loop["t_pass"]

    # ------------------------------------------------------------------
    def note_front(self, t, x_front, phi, phi_mid) -> None:
        """After a chunk: the front position at ``t`` (s) and the cells the
        front (``phi >= phi_mid``) has reached."""
        self.hist_t.append(t)
        self.hist_x.append(x_front)
        passed = np.flatnonzero(phi >= phi_mid)
        if passed.size:
            new = passed[-1] + 1
            self.t_pass[:new][np.isnan(self.t_pass[:new])] = t

    def deviation(self):
        t = np.asarray(self.hist_t)
        return t, speed_deviation(t, self.hist_x, self.D_s)

    def note_spheres(self, ignited_cells, t_ign, x_cells, x_piston) -> bool:
        """Record newly ignited spheres (indices ``ignited_cells``, ignition
        times ``t_ign`` per cell, positions ``x_cells`` now); returns True if
        the run should stop."""
        ig = np.asarray(ignited_cells)
        if ig.size == self.ign["n_ignited"]:
            return False
        self.ign["n_ignited"] = int(ig.size)
        x0 = self.x0
        t, dev = self.deviation()
        for key, sel in (("first", ig), ("beyond_face", ig[x0[ig] > self.x_face])):
            if self.ign[key] is None and sel.size:
                c = int(sel[np.argmin(t_ign[sel])])
                tc = float(t_ign[c])
                self.ign[key] = {"cell": c, "time": tc, "x0": float(x0[c]),
                                 "distance": float(x_cells[c] - x_piston), "x": float(x_cells[c]),
                                 "zone": zone(x0[c], self.x_face, self.x_startup, self.t_pass[c], tc, t, dev,
                                              self.tol)}
        if self.stop == "any":
            return True
        if self.stop == "beyond-face":
            return self.ign["beyond_face"] is not None
        return False

    def summary(self, T_peak, t_peak) -> dict:
        """The ignition report: ignited flags, first ignitions (cell, time,
        initial position, distance from the piston, zone), steadiness of the
        wave, and the peak centre T_hat per zone (``T_peak`` at ``t_peak``
        per cell)."""
        t, dev = self.deviation()
        t_st, x_st = steady_since(t, np.asarray(self.hist_x), dev, self.tol)
        ign = self.ign
        out = {"ignited": int(ign["beyond_face"] is not None),
               "face_ignited": int(ign["first"] is not None and ign["first"]["zone"] == "face"),
               "n_ignited_cells": ign["n_ignited"], "x_face": self.x_face, "steady_tol": self.tol,
               "t_steady": t_st, "x_front_steady": x_st, "stop": self.stop}
        if self.x_startup is not None:
            out["x_startup"] = self.x_startup
        for key, pre in (("first", "first_ignition"), ("beyond_face", "ignition")):
            g = ign[key]
            out[f"{pre}_zone"] = "none" if g is None else g["zone"]
            for f in ("cell", "time", "x0", "distance"):
                out[f"{pre}_{f}"] = (-1 if f == "cell" else float("nan")) if g is None else g[f]
        zc = zones_of_cells(self.x0, self.x_face, self.x_startup, self.t_pass, t_peak, t, dev, self.tol)
        for k, name in enumerate(("face", "startup", "steady")):
            sel = zc == k
            out[f"T_hat_peak_{name}"] = float(T_peak[sel].max()) if sel.any() else float("nan")
        return out
