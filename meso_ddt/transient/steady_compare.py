"""Measurements of a bulk tube run against the steady wave (docs/model.md),
shared by the tests and the benchmarks of the implicit scheme.

In a steady wave every material element goes through the same history, so
a cell initially at ``x0`` (at rest ahead of the wave) has the cumulative
Eq. 5 dissipation ``e_i(t) = e_ss(t - tau_i)`` with ``tau_i = tau_0 +
x0/D``. From the per-step records of ``e_i`` (:func:`record_bulk`):

* ``tau_i`` from the time at which ``e_i`` crosses half the steady total
  (cubic interpolation in time through the four records around it);
  ``D`` = 1/slope of ``tau_i`` against ``x0`` (least squares): the wave
  speed relative to the material ahead, without the cell-crossing ripple of
  a front position;
* the rate over each recorded step, ``(e_i(t_k+1) - e_i(t_k))/(t_k+1 - t_k)``,
  against the steady one over the same (shifted) window, ``(e_ss(t_k+1 -
  tau_i) - e_ss(t_k - tau_i))/(...)``: the same windows on both sides, so no
  sampling bias; the *rate-peak error* of a cell is ``|max_k r_i -
  max_k r_ss|/max_k r_ss`` and the *history error* ``max_k |r_i - r_ss| /
  max_k r_ss``;
* the *total error*: ``|e_i(t_end) - e_ss(t_end - tau_i)|/e_ss_total``
  (the steady cumulative at the same aligned time, so that the tail still
  to come does not count).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ..output import result


class SteadyReference:
    """The steady wave for ``u_p`` (m/s) and ``params`` from
    :func:`meso_ddt.steady.solve` (inert, densely recorded): cumulative Eq. 5
    dissipation ``e(t)`` (J/kg) along the particle path as a cubic spline,
    its total, and D (m/s)."""

    def __init__(self, u_p, params):
        from ..steady import solve
        ds = solve(u_p, params=params, inert=True, N=8, h_max=1e-8, t_obs=60e-6)
        # the file holds accepted steps only: t_particle strictly increases
        self.t = np.asarray(ds.t_particle.values, dtype=float)
        self.e = np.asarray(ds.e_diss.values, dtype=float)
        self.total = float(self.e[-1])
        self.D = float(result(ds, "D"))
        self.spline = CubicSpline(self.t, self.e)
        self.t_half = float(self._crossing(self.t, self.e, 0.5 * self.total))
        self.ds = ds

    @staticmethod
    def _crossing(t, e, level):
        k = int(np.argmax(e >= level))
        lo, hi = max(k - 2, 0), min(k + 2, t.size)
        if hi - lo < 2:
            return np.nan
        tt, ee = t[lo:hi], e[lo:hi]
        c = np.polyfit(tt - t[k], ee - level, min(3, tt.size - 1))
        r = np.roots(c)
        r = r[np.isreal(r)].real + t[k]
        r = r[(r >= tt[0]) & (r <= tt[-1])]
        return float(r[np.argmin(np.abs(r - t[k]))]) if r.size else float(np.interp(level, ee, tt))

    def e_at(self, t):
        """Steady cumulative dissipation (J/kg) at particle time t (clipped)."""
        t = np.clip(t, self.t[0], self.t[-1])
        return self.spline(t)


def compare_rates(rec_t, rec_e, x0, ref: SteadyReference):
    """Per-cell comparison (see the module docstring) of the records
    ``rec_e[k, c]`` at times ``rec_t[k]`` for cells with initial positions
    ``x0[c]`` (m). Returns a dict of arrays ``tau``, ``peak_err``,
    ``hist_err``, ``total_err`` and the fitted ``D`` (m/s)."""
    rec_t = np.asarray(rec_t, dtype=float)
    n = rec_e.shape[1]
    tau = np.array([SteadyReference._crossing(rec_t, rec_e[:, c], 0.5 * ref.total) for c in range(n)]) - ref.t_half
    D = 1.0 / np.polyfit(x0, tau, 1)[0]
    dt = np.diff(rec_t)
    peak = np.empty(n)
    hist = np.empty(n)
    tot = np.empty(n)
    for c in range(n):
        r = np.diff(rec_e[:, c]) / dt
        es = ref.e_at(rec_t - tau[c])
        rs = np.diff(es) / dt
        m = rs.max()
        peak[c] = abs(r.max() - m) / m
        hist[c] = np.max(np.abs(r - rs)) / m
        tot[c] = abs(rec_e[-1, c] - es[-1]) / ref.total
    return {"tau": tau, "peak_err": peak, "hist_err": hist, "total_err": tot, "D": D}


def steady_history_case(dx, length, front_fraction, scheme="implicit", u_p=85.6, closure="A"):
    """Config dict of the steady-history verification run (bulk only)."""
    return {"params": {"closure": closure},
            "piston": {"u_p": u_p, "drive": "steady-history"}, "grid": {"length": length, "dx": dx},
            "run": {"front_fraction": front_fraction, "scheme": scheme}, "output": {"frame_every": 1.0},
            "spheres": {"enabled": False}}


def record_bulk(config, cells, drive_table=None, steps=1):
    """Bulk-only run of ``config`` (a RunConfig, dict or TOML path) until
    the front (phi mid-level) reaches ``run.front_fraction`` of the bed or
    ``run.t_end``, recording after every ``steps`` bulk steps the time, the
    front position (m) and the cumulative Eq. 5 dissipation (J/kg) of the
    cells ``cells``. Returns (bulk, t, x_front, e_diss[k, cell])."""
    from ..steady.endstate import end_state
    from .stepper import front_position
    from .tuberun import as_config, initial_bulk
    cfg = as_config(config)
    p = cfg.params
    phi_mid = 0.5 * (p.phi0 + end_state(cfg.u_p, p).phi_f)
    b = initial_bulk(cfg, drive_table)
    cells = np.asarray(cells, dtype=np.int64)
    t, x, e = [0.0], [0.0], [b.e_diss[cells].copy()]
    t_end = cfg.t_end if cfg.t_end is not None else np.inf
    x_stop = cfg.front_fraction * cfg.length
    while True:
        b.advance(t_end, steps)
        xf = front_position(b.x_f, b.phi, phi_mid)
        t.append(b.t)
        x.append(xf)
        e.append(b.e_diss[cells].copy())
        if b.t >= t_end or xf >= x_stop:
            break
    return b, np.array(t), np.array(x), np.array(e)
