"""Boundary conditions of the piston-driven tube.

Left: a piston driven into the bed, a half Riemann problem with the face
velocity prescribed. The acoustic solver's left-running invariant
``P - Z u`` from the first cell gives the face pressure
``P* = P_R + Z_R (u_p(t) - u_R)``. Drives (``u_p(t)``, m/s):

* ``impulsive`` (code 0): ``u_p`` from ``t = 0``;
* ``ramp`` (code 1): linear from 0 to ``u_p`` over ``t_ramp`` (s);
* ``steady-history`` (code 2): the particle-velocity history ``u(t)`` of
  the steady wave-frame solution for the same ``u_p``, tabulated
  (``piston_table``, built at set-up by :mod:`~meso_ddt.transient.drives`) and
  interpolated (cubic Hermite), ``u_p`` after the table;
* ``table`` (code 3): a measured history ``u(t)`` from a file (``piston_table``,
  read at set-up by :func:`~meso_ddt.transient.drives.read_table`),
  interpolated linearly; the first speed before the first time, the last
  speed (the run's ``u_p``) after the last.

Right: a wall moving at ``u_w`` (a rigid tube end is ``u_w = 0``);
``P* = P_L + Z_L (u_L - u_w)``.
"""
from __future__ import annotations

from .._numba import njit
from .state import S_DRIVE, S_T_RAMP, S_U_P

@njit(cache=True)
def piston_velocity(t, s, piston_table):
    """Piston speed u_p(t) (m/s) at time t (s) for the drive of the run's
    settings ``s`` (``S_DRIVE``, ``S_U_P``, ``S_T_RAMP``); ``piston_table`` (2, n)
    holds the table of the ``steady-history`` and ``table`` drives (times
    s, speeds m/s)."""
    drive = int(s[S_DRIVE])
    u_p = s[S_U_P]
    if drive == 0:
        return u_p
    if drive == 1:
        t_ramp = s[S_T_RAMP]
        if t >= t_ramp:
            return u_p
        return u_p * max(t, 0.0) / t_ramp
    t_tab = piston_table[0]
    u_tab = piston_table[1]
    n = t_tab.shape[0]
    if t <= t_tab[0]:
        return u_tab[0]
    if t >= t_tab[n - 1]:
        return u_tab[n - 1]
    lo = _tab_interval(t, t_tab)
    hi = lo + 1
    h = t_tab[hi] - t_tab[lo]
    if drive == 3:
        # linear between the rows: exact at the rows and for a linear history
        return u_tab[lo] + (u_tab[hi] - u_tab[lo]) * ((t - t_tab[lo]) / h)
    # cubic Hermite with finite-difference slopes
    s = (t - t_tab[lo]) / h
    d0 = _tab_slope(lo, t_tab, u_tab) * h
    d1 = _tab_slope(hi, t_tab, u_tab) * h
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s * s * (3.0 - 2.0 * s)
    h11 = s * s * (s - 1.0)
    return h00 * u_tab[lo] + h10 * d0 + h01 * u_tab[hi] + h11 * d1


@njit(cache=True)
def _tab_interval(t, t_tab):
    """Index ``lo`` of the table interval [t_tab[lo], t_tab[lo + 1]) holding
    ``t`` (s), by bisection; needs t_tab[0] < t < t_tab[-1]."""
    lo, hi = 0, t_tab.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if t_tab[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@njit(cache=True)
def _tab_slope(k, t_tab, u_tab):
    n = t_tab.shape[0]
    if k == 0:
        return (u_tab[1] - u_tab[0]) / (t_tab[1] - t_tab[0])
    if k == n - 1:
        return (u_tab[n - 1] - u_tab[n - 2]) / (t_tab[n - 1] - t_tab[n - 2])
    # three-point (non-uniform) derivative, second order
    h0 = t_tab[k] - t_tab[k - 1]
    h1 = t_tab[k + 1] - t_tab[k]
    return (h0 * h0 * (u_tab[k + 1] - u_tab[k]) + h1 * h1 * (u_tab[k] - u_tab[k - 1])) / (h0 * h1 * (h0 + h1))


@njit(cache=True)
def piston_face(u_face, P_R, u_R, Z_R):
    """Half Riemann problem at the piston: face pressure (Pa) for face speed u_face."""
    return P_R + Z_R * (u_face - u_R)


@njit(cache=True)
def wall_face(u_wall, P_L, u_L, Z_L):
    """Half Riemann problem at the right wall: face pressure (Pa)."""
    return P_L + Z_L * (u_L - u_wall)
