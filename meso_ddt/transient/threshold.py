"""Ignition threshold of the tube (DESIGN 1.6, 8): the lowest piston speed
at which a sphere of a cell initially at least ``x_min`` from the piston
ignites before the run ends (the front at ``run.front_fraction`` of the
bed, or ``run.t_end``), by bisection or k-section on the piston speed of
coupled transient runs.

Cells closer than ``x_min`` are still followed (and may ignite) but do not
count: ``x_min = 0`` gives the lowest speed at which any cell ignites,
``x_min = x_face`` the threshold beyond the face layer. The threshold
depends on the drive, the bed length and ``dx``; bisection assumes that
ignition is monotone in ``u_p``, and a non-igniting speed above an
igniting one is reported (``non_monotone``).

The runs of a round go through ``map_runs(speeds) -> records``: serial
here, on Dask workers in :mod:`meso_ddt.studies.tube`.
"""
from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

from .._numba import CompileTimer
from ..bisection import ksection
from ..params import ParameterError

# the ignition record of a run (DESIGN 8), as the run's summary names it
IGNITION_KEYS = ("ignition_time", "ignition_distance", "ignition_x0", "ignition_zone",
                 "u_piston_at_ignition", "D_local_over_D_steady")
# what else a run record keeps of the summary: the wave's steadiness and
# the peak centre T_hat per zone of the spheres that did not ignite
RUN_KEYS = ("t_steady", "T_hat_peak_face", "T_hat_peak_startup", "T_hat_peak_steady")


@dataclass
class TubeThreshold:
    """``u_p_lo`` does not ignite, ``u_p_hi`` does; ``u_p_threshold`` is the
    midpoint (m/s). ``runs``: one record per run (:func:`run_record`), in
    the order they were run; ``non_monotone``: (igniting speed,
    non-igniting speed above it) pairs found."""

    u_p_threshold: float
    u_p_lo: float
    u_p_hi: float
    tol: float
    n_runs: int
    x_min: float
    runs: list = field(default_factory=list, repr=False)
    rounds: int = 0
    non_monotone: list = field(default_factory=list)


def run_config(base: dict, u_p: float, x_min: float) -> dict:
    """The config dict of one threshold run: ``base`` at ``u_p``, reactive
    spheres, stopping at the first ignition beyond ``x_min``, no frames."""
    cfg = copy.deepcopy(base)
    cfg.setdefault("piston", {})["u_p"] = float(u_p)
    cfg.setdefault("spheres", {}).update(enabled=True, inert=False, stop="beyond-face", x_face=float(x_min))
    cfg.setdefault("output", {}).update(frame_every=1.0, profiles=False, checkpoint_every=None)
    return cfg


def run_record(base: dict, u_p: float, x_min: float, drive_table=None) -> dict:
    """Run ``base`` at ``u_p``; the record: ``u_p``, ``ignited`` (beyond
    ``x_min``), the ignition keys of the summary (NaN/"" where it did not
    ignite), ``wall_time`` (s) and ``compile_time`` (s of it compiling)."""
    from .tuberun import TubeRun
    t0 = time.perf_counter()
    with CompileTimer() as ct:
        run = TubeRun(run_config(base, u_p, x_min), keep_frames=False, drive_table=drive_table)
        run.run()
    s = run.summary
    rec = {"u_p": float(u_p), "ignited": bool(s["ignited"])}
    for k in IGNITION_KEYS + RUN_KEYS:
        v = s.get(k)
        rec[k] = ("" if v is None else str(v)) if k == "ignition_zone" else \
            (math.nan if v is None else float(v))
    rec["wall_time"] = time.perf_counter() - t0
    rec["compile_time"] = ct.seconds
    return rec


def ignites(base: dict, u_p: float, x_min: float, drive_table=None):
    """Run the config dict ``base`` at ``u_p``; returns (ignited beyond
    x_min, record)."""
    rec = run_record(base, u_p, x_min, drive_table)
    return rec["ignited"], rec


def _check(lo, hi, tol, k):
    errors = []
    if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and 0 < lo < hi):
        errors.append(f"bracket lo = {lo!r}, hi = {hi!r} is not allowed: need 0 < lo < hi (m/s)")
    if not (isinstance(tol, (int, float)) and tol > 0):
        errors.append(f"tol = {tol!r} is out of range: must be > 0 m s-1")
    if int(k) != k or k < 1:
        errors.append(f"workers = {k!r} is out of range: must be an integer >= 1")
    if errors:
        raise ParameterError(errors)


def bracket_message(lo, hi, lo_rec, hi_rec, x_min) -> list:
    """Lines saying how [lo, hi] fails to bracket the threshold, each with
    a bracket to try."""
    out = []
    if lo_rec["ignited"]:
        out.append(f"lo = {lo:g} m/s ignites beyond x_min = {x_min:g} m (cell initially at "
                   f"{lo_rec['ignition_x0']:.4g} m, t = {lo_rec['ignition_time']:.4g} s): the threshold "
                   f"is lower; try --lo {0.5 * lo:g}")
    if not hi_rec["ignited"]:
        out.append(f"hi = {hi:g} m/s does not ignite beyond x_min = {x_min:g} m before the run ends: "
                   f"the threshold is higher (or the bed too short); try --hi {2.0 * hi:g}")
    return out


def threshold(base: dict, lo: float, hi: float, tol: float = 0.005, x_min: float = 1e-3,
              drive_table=None, check_bracket: bool = True, k: int = 1, map_runs=None,
              on_round=None) -> TubeThreshold:
    """The tube threshold to ``tol`` (m/s) in [lo, hi]: bisection (``k =
    1``) or k-section with ``k`` runs per round through ``map_runs`` (default
    serial). ``lo`` must not ignite and ``hi`` must: checked first (one
    round of two runs) unless ``check_bracket`` is False; a bracket that
    fails raises :class:`ParameterError` saying what to try, with the two
    records in ``e.runs``."""
    _check(lo, hi, tol, k)
    if map_runs is None:
        def map_runs(us):
            return [run_record(base, u, x_min, drive_table) for u in us]
    runs = []
    if check_bracket:
        lo_rec, hi_rec = map_runs([lo, hi])
        runs += [lo_rec, hi_rec]
        bad = bracket_message(lo, hi, lo_rec, hi_rec, x_min)
        if bad:
            e = ParameterError(bad)
            e.runs = runs
            raise e

    def ignites_many(us):
        recs = map_runs(us)
        runs.extend(recs)
        return [r["ignited"] for r in recs]

    r = ksection(ignites_many, lo, hi, tol, k, on_round=on_round)
    return TubeThreshold(r.threshold, r.lo, r.hi, tol, len(runs), x_min, runs, r.rounds, r.non_monotone)
