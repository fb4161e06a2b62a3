"""Ignition threshold of the tube (issue 4, DESIGN 1.6): bisection on the
piston speed of coupled transient runs.

A run "ignites" when a sphere of a cell initially farther than ``x_min``
from the piston ignites (volume-averaged ``lam >= 0.5`` or ``T_hat >
T_cut``); the run stops there. Cells closer than ``x_min`` are still
followed (and may ignite) but do not count: ``x_min = 0`` gives the lowest
speed at which any cell ignites, ``x_min = x_face`` the threshold beyond the
face layer, ``x_min = 1 mm`` the one of the tests.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

from ..bisection import bisect
from ..params import ParameterError


@dataclass
class TubeThreshold:
    """``u_p_lo`` does not ignite, ``u_p_hi`` does; ``u_p_threshold`` is the midpoint (m/s)."""

    u_p_threshold: float
    u_p_lo: float
    u_p_hi: float
    tol: float
    n_runs: int
    x_min: float
    runs: list = field(default_factory=list, repr=False)


def ignites(base: dict, u_p: float, x_min: float, drive_table=None):
    """Run the config dict ``base`` at ``u_p``; returns (ignited beyond
    x_min, summary)."""
    from .tuberun import TubeRun
    cfg = copy.deepcopy(base)
    cfg.setdefault("piston", {})["u_p"] = float(u_p)
    sp = cfg.setdefault("spheres", {})
    sp.update(enabled=True, inert=False, stop="beyond-face", x_face=float(x_min))
    cfg.setdefault("output", {}).update(frame_every=1.0, profiles=False)
    run = TubeRun(cfg, keep_frames=False, drive_table=drive_table)
    run.run()
    return bool(run.summary["ignited"]), run.summary


def threshold(base: dict, lo: float, hi: float, tol: float = 0.005, x_min: float = 1e-3,
              drive_table=None, check_bracket: bool = True) -> TubeThreshold:
    """Bisection on u_p in [lo, hi] until hi - lo <= tol (m/s). ``lo`` must
    not ignite and ``hi`` must (checked unless ``check_bracket`` is False)."""
    if not (0 < lo < hi) or not tol > 0:
        raise ParameterError([f"bracket lo = {lo!r}, hi = {hi!r}, tol = {tol!r} is not allowed: "
                              f"need 0 < lo < hi, tol > 0"])
    runs = []

    def test(u):
        ig, s = ignites(base, u, x_min, drive_table)
        runs.append((u, ig, s.get("ignition_time"), s.get("ignition_x0")))
        return ig

    if check_bracket:
        if test(lo):
            raise ParameterError([f"lo = {lo!r} m/s already ignites beyond {x_min:g} m: give a lower bracket"])
        if not test(hi):
            raise ParameterError([f"hi = {hi!r} m/s does not ignite beyond {x_min:g} m: give a higher bracket"])
    lo, hi = bisect(test, lo, hi, tol)
    return TubeThreshold(0.5 * (lo + hi), lo, hi, tol, len(runs), x_min, runs)
