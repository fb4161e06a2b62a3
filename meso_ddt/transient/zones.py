"""Where a hot spot ignited: at the piston face, in the start-up transient,
or in the steady compaction wave (docs/model.md).

The piston start overheats hot spots near the piston, and how far that
reaches depends on the drive (a 20 us ramp still leaves the wave
overdriven by ~1e-3 at 15 mm). A fixed distance therefore cannot say
whether an ignition is the steady wave's; the wave's own history can:

* ``face``: the cell started within ``x_face`` (default 4 R; 0: no face
  layer) of the piston, a layer thinner than a few grains, outside the
  continuum model;
* ``steady-wave``: from the front's arrival at the cell (``t_arr``) until
  its hot spot peaked (or ignited), the wave speed stayed within
  ``steady_tol`` (relative, default 1e-3) of the steady wave's ``D`` for
  the same piston speed (:func:`meso_ddt.steady.end_state`);
* ``start-up``: anything else beyond the face.

**Arrival.** The front arrives at a cell (docs/model.md) when its ``phi`` first
exceeds the foot level ``phi0 + FOOT (phi_f - phi0)``, ``FOOT = 0.01``:
above ~92 m/s the steady wave ignites hot spots before ``phi`` reaches the
mid-level, so the mid-level cannot serve as arrival. ``t_arr`` is
interpolated linearly in time between the samples (the ends of the run's
chunks) around the crossing.

**Wave speed.** ``D(t)`` is the local speed of the *mid-level* front
(``phi`` half way from ``phi0`` to ``phi_f``), the least-squares slope of
its position over a window of ``WINDOW`` seconds centred on each sample
(one-sided at the ends, :func:`local_speed`). It is sampled after every
chunk, but only while that front is inside the bed: before some cell
reaches the mid-level there is no such front, and its speed is unknown,
not unsteady. Nor is it known in the first ``WINDOW / 2`` after that
front entered the bed: the window cannot be centred there, and half a
window fits the front's formation alone (the mid-level crossing moving
in from the first cell; a steady-history drive at 110 m/s gives 2e-3 of
it with the implicit scheme, 6e-4 with the explicit one, against 1e-5 a
window later), so the zones and ``t_steady`` leave those samples out
(the local speed at an ignition, below, takes them). A hot spot whose interval
from ``t_arr`` to its event holds no sample of ``D`` (it ignited before
the mid-level front was in the bed for ``WINDOW / 2``) cannot be shown to
be the steady wave's: it is start-up. At the end of the history the
window stays one-sided: the wave is formed there, and its latest speed is
wanted.

The foot is not used for ``D(t)``: it is a sensitive level, slow to
settle (steady-history drive at 95 m/s: 3.6e-3 fast near the piston,
6e-5 at 5 mm, while the mid-level is within 6e-4 from its first sample),
and it feels the far wall ~2 mm before the mid-level does (the toe).

The **local wave speed at an ignition** (``D_local``) is ``D(t)`` at the
sample nearest the ignition if the mid-level front was in the bed within
``WINDOW / 2`` of it, else the speed of the foot across the igniting cell
(:func:`arrival_speeds`; the bed ahead of the foot is at rest, so ``x0`` is
its lab position). ``D_local_level`` says which ("mid-level" or "foot").
A fixed
``x_startup`` (m) may still be given, in which case the zones are by
initial distance.
"""
from __future__ import annotations

import numpy as np

from ..records import ZONE_NAMES, Ignition, IgnitionRecord, Zone

WINDOW = 2e-6          # s: the front crosses ~60 cells of 10 um in that time
FOOT = 0.01            # the front's foot: this fraction of the way from phi0 to phi_f


def foot_level(phi0, phi_f):
    """phi at the front's foot, phi0 + FOOT (phi_f - phi0) (docs/model.md)."""
    return phi0 + FOOT * (phi_f - phi0)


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


def deviation(D, D_steady):
    """|D / D_steady - 1| of local speeds ``D`` (m/s); inf where D is undefined."""
    dev = np.abs(np.asarray(D, dtype=float) / D_steady - 1.0)
    dev[~np.isfinite(dev)] = np.inf
    return dev


def speed_deviation(t, x, D_steady, window=WINDOW):
    """|D(t) / D_steady - 1| at each sample (inf where D is undefined)."""
    return deviation(local_speed(t, x, window), D_steady)


def steady_since(t, x_front, dev, tol):
    """(time, front position) from which the wave stays within ``tol`` of
    steady to the end of the history; (nan, nan) if it is not steady at
    the end or there is no history."""
    if len(t) == 0:
        return float("nan"), float("nan")
    bad = np.flatnonzero(dev > tol)
    if bad.size == 0:
        return float(t[0]), float(x_front[0])
    k = int(bad[-1]) + 1
    if k >= len(t):
        return float("nan"), float("nan")
    return float(t[k]), float(x_front[k])


def arrival_speeds(x0, t_arr, window=WINDOW):
    """Local wave speed (m/s) of the front's foot at each cell: the
    :func:`local_speed` of the arrivals ``(t_arr, x0)`` (s, m) in order of
    arrival, i.e. the least-squares slope of ``x0`` against ``t_arr`` over
    the cells with ``|t_arr - t_arr[c]| <= window / 2``; nan where the foot
    has not arrived or the window holds fewer than 3 cells or a single
    arrival time."""
    x0 = np.asarray(x0, dtype=float)
    t_arr = np.asarray(t_arr, dtype=float)
    out = np.full(t_arr.size, np.nan)
    ok = np.flatnonzero(np.isfinite(t_arr))
    order = ok[np.argsort(t_arr[ok], kind="stable")]
    out[order] = local_speed(t_arr[order], x0[order], window)
    return out


def zones_of_cells(x0, x_face, x_startup, t_arr, t_event, t, dev, tol):
    """Zone per cell (0 face, 1 start-up, 2 steady wave, -1 the front has
    not reached the cell) for cells initially ``x0`` (m) from the piston,
    reached by the front's foot at ``t_arr`` and whose hot spot peaked or
    ignited at ``t_event`` (s); ``dev`` the deviations |D/D_steady - 1| of
    the wave at the times ``t`` (sorted; :func:`speed_deviation`, or the
    events of :meth:`IgnitionLog.events`). A cell is start-up if any of
    ``t_arr <= t <= t_event`` deviates by more than ``tol``, or if there is
    no ``t`` in that interval (the wave's speed is not known there)."""
    out = np.full(len(x0), -1, dtype=np.int64)
    bad = np.concatenate(([0], np.cumsum(dev > tol)))     # unsteady samples before index k
    for c in range(len(x0)):
        if x0[c] <= x_face:
            out[c] = 0
        elif not np.isfinite(t_arr[c]) or len(t) == 0:
            continue
        elif x_startup is not None:
            out[c] = 1 if x0[c] <= x_startup else 2
        else:
            i0 = np.searchsorted(t, t_arr[c], side="left")
            i1 = np.searchsorted(t, t_event[c], side="right")
            out[c] = 1 if i1 <= i0 or bad[i1] - bad[i0] > 0 else 2
    return out


def zone(x0, x_face, x_startup, t_arr, t_event, t, dev, tol):
    """Zone name of one hot spot (see :func:`zones_of_cells`); a cell the
    front has not reached counts as start-up."""
    k = zones_of_cells(np.array([x0]), x_face, x_startup, np.array([t_arr]), np.array([t_event]),
                       t, dev, tol)[0]
    return ZONE_NAMES[max(k, 1) if k < 0 else k]


class IgnitionLog:
    """The ignition bookkeeping of a tube run: the front's history, when
    the front's foot reached each cell (``t_arr``), the first ignition
    anywhere and the first beyond the face layer, each with its zone
    (module docstring).

    ``x0`` (m): the cells' initial distances from the piston; ``x_face``,
    ``x_startup`` (m, or None), ``D_steady`` the steady wave speed (m/s),
    ``tol`` the steadiness tolerance, ``stop`` the run's stop mode ("any",
    "beyond-face", "never"), ``phi0`` the bed's initial solid fraction,
    ``phi_foot`` and ``phi_mid`` the foot and mid levels of the front,
    ``u_piston`` the drive, a function of time (s) giving the piston speed
    (m/s)."""

    def __init__(self, x0, x_face, x_startup, D_steady, tol, stop, phi0, phi_foot, phi_mid, u_piston):
        self.x0 = np.asarray(x0, dtype=float)
        self.x_face = float(x_face)
        self.x_startup = None if x_startup is None else float(x_startup)
        self.D_steady = float(D_steady)
        self.tol = float(tol)
        self.stop = stop
        self.phi_foot = float(phi_foot)
        self.phi_mid = float(phi_mid)
        self.u_piston = u_piston
        self.t_arr = np.full(self.x0.size, np.nan)         # front (foot) arrival per cell (s)
        self.phi_prev = np.full(self.x0.size, float(phi0))  # phi at the last sample
        self.hist_t = [0.0]
        self.hist_x = [0.0]
        self.hist_in = [False]        # the mid-level front is inside the bed at the sample
        # the first ignition anywhere and the first beyond x_face (a cell,
        # time, x0, distance, zone each: :meth:`typed` types them)
        self.ign = {"anywhere": None, "beyond_face": None, "n_ignited": 0}

    # loop state (restart files) -----------------------------------------
    def state(self) -> dict:
        return {"hist_t": np.array(self.hist_t), "hist_x": np.array(self.hist_x),
                "hist_in": np.array(self.hist_in, dtype=bool), "ign": self.ign,
                "t_arr": self.t_arr, "phi_prev": self.phi_prev}

    STATE_KEYS = ("hist_t", "hist_x", "hist_in", "ign", "t_arr", "phi_prev")

    @classmethod
    def restart_problem(cls, loop: dict):
        """Why the loop state of a restart file cannot be restored, or None."""
        missing = [k for k in cls.STATE_KEYS if k not in loop]
        if missing:
            return (f"it holds no {', '.join(missing)} (front arrival times): it was written by an "
                    f"older meso_ddt; start the run again")
        return None

    def restore(self, loop: dict) -> None:
        msg = self.restart_problem(loop)
        if msg:
            raise ValueError(msg)
        self.hist_t, self.hist_x = list(loop["hist_t"]), list(loop["hist_x"])
        self.hist_in = [bool(v) for v in np.atleast_1d(loop["hist_in"])]
        ign = dict(loop["ign"])
        if "first" in ign:                 # a restart file of an earlier release: the same event
            ign["anywhere"] = ign.pop("first")
        self.ign.update(ign)
        self.t_arr[:] = loop["t_arr"]
        self.phi_prev[:] = loop["phi_prev"]

    # ------------------------------------------------------------------
    def note_front(self, t, x_front, phi) -> None:
        """After a chunk: the mid-level front position at ``t`` (s), and the
        cells whose ``phi`` crossed the foot level since the last sample
        (their ``t_arr``, linear in time between the two samples)."""
        t_prev = self.hist_t[-1]
        new = np.isnan(self.t_arr) & (phi > self.phi_foot)
        if new.any():
            p0, p1 = self.phi_prev[new], phi[new]
            frac = np.clip((self.phi_foot - p0) / (p1 - p0), 0.0, 1.0)
            self.t_arr[new] = t_prev + frac * (t - t_prev)
        self.phi_prev[:] = phi
        self.hist_t.append(t)
        self.hist_x.append(x_front)
        self.hist_in.append(bool(phi.max() >= self.phi_mid))

    def events(self, formed=True):
        """The wave's speed samples while the mid-level front is inside the
        bed (with ``formed``, from ``WINDOW / 2`` after it entered: the
        samples the wave's steadiness is judged on): (times s, deviations
        |D/D_steady - 1|, front positions m, local speeds D m/s) (module
        docstring)."""
        t, x = np.asarray(self.hist_t), np.asarray(self.hist_x)
        inside = np.asarray(self.hist_in, dtype=bool)
        t, x = t[inside], x[inside]
        D = local_speed(t, x)
        if formed and t.size:
            known = t >= t[0] + 0.5 * WINDOW
            t, x, D = t[known], x[known], D[known]
        return t, deviation(D, self.D_steady), x, D

    def local_speed_at(self, c, t_ev):
        """(D_local m/s, level) of an ignition of cell ``c`` at ``t_ev`` (s):
        the mid-level front's ``D(t)`` at the sample nearest ``t_ev`` if one
        lies within WINDOW / 2, else the foot's speed across cell ``c``."""
        t, _, _, D = self.events(formed=False)
        if t.size:
            k = int(np.argmin(np.abs(t - t_ev)))
            if abs(t[k] - t_ev) <= 0.5 * WINDOW and np.isfinite(D[k]):
                return float(D[k]), "mid-level"
        return float(arrival_speeds(self.x0, self.t_arr)[c]), "foot"

    def note_spheres(self, ignited_cells, t_ign, x_cells, x_piston) -> bool:
        """Record newly ignited spheres (indices ``ignited_cells``, ignition
        times ``t_ign`` per cell, positions ``x_cells`` now); returns True if
        the run should stop."""
        ig = np.asarray(ignited_cells)
        if ig.size == self.ign["n_ignited"]:
            return False
        self.ign["n_ignited"] = int(ig.size)
        x0 = self.x0
        t, dev, _, _ = self.events()
        for key, sel in (("anywhere", ig), ("beyond_face", ig[x0[ig] > self.x_face])):
            if self.ign[key] is None and sel.size:
                c = int(sel[np.argmin(t_ign[sel])])
                tc = float(t_ign[c])
                self.ign[key] = {"cell": c, "time": tc, "x0": float(x0[c]),
                                 "distance": float(x_cells[c] - x_piston), "x": float(x_cells[c]),
                                 "zone": zone(x0[c], self.x_face, self.x_startup, self.t_arr[c], tc, t, dev,
                                              self.tol)}
        if self.stop == "any":
            return True
        if self.stop == "beyond-face":
            return self.ign["beyond_face"] is not None
        return False

    def cell_zones(self, t_event):
        """Zone code per cell (:func:`zones_of_cells`) for hot-spot events
        (peaks or ignitions) at ``t_event`` (s) per cell."""
        t, dev, _, _ = self.events()
        return zones_of_cells(self.x0, self.x_face, self.x_startup, self.t_arr, t_event, t, dev, self.tol)

    def typed(self, g) -> Ignition | None:
        """The typed event of a logged ignition ``g`` (of :attr:`ign`; None:
        none): its local wave speed (:meth:`local_speed_at`) and the piston
        speed then."""
        if g is None:
            return None
        D_loc, level = self.local_speed_at(g["cell"], g["time"])
        return Ignition(g["cell"], g["time"], g["x0"], g["distance"], g["zone"], float(self.u_piston(g["time"])),
                        D_loc, level, D_loc / self.D_steady)

    def record(self, T_peak, t_peak, t_ign) -> IgnitionRecord:
        """The ignition record (:class:`~meso_ddt.records.IgnitionRecord`):
        the first ignitions anywhere and beyond the face, steadiness of the
        wave, ignited spheres per zone, and the peak centre T_hat per zone
        of the spheres that did not ignite (``T_peak`` at ``t_peak`` per
        cell; ``t_ign`` the ignition time per cell, nan where none: the step
        that crosses T_cut ends on the burnt state, 4000-4800 K, which is no
        peak of the wave's)."""
        t, dev, x_mid, _ = self.events()
        t_st, x_st = steady_since(t, x_mid, dev, self.tol)
        ignited = np.isfinite(t_ign)
        zc = zones_of_cells(self.x0, self.x_face, self.x_startup, self.t_arr, np.where(ignited, t_ign, t_peak),
                            t, dev, self.tol)
        zc[(zc < 0) & ignited] = 1          # ignited before the foot arrived: start-up, as zone() says
        zones = []
        for k, name in enumerate(ZONE_NAMES):
            sel = (zc == k) & ~ignited
            zones.append(Zone(name, int(np.count_nonzero((zc == k) & ignited)),
                              float(T_peak[sel].max()) if sel.any() else float("nan")))
        return IgnitionRecord(self.typed(self.ign["anywhere"]), self.typed(self.ign["beyond_face"]),
                              tuple(zones), self.ign["n_ignited"], self.x_face, self.tol, t_st, x_st, self.stop,
                              self.x_startup)
