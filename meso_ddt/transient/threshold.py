"""Ignition threshold of the tube (docs/model.md): the lowest piston speed
at which a sphere of a cell initially more than ``x_face`` from the piston
ignites before the run ends (the front at ``run.front_fraction`` of the
bed, or ``run.t_end``), by bisection or k-section on the piston speed of
coupled transient runs.

Cells within ``x_face`` are still followed (and may ignite) but do not
count: ``x_face = 0`` gives the lowest speed at which any cell ignites,
the run's face layer (``spheres.x_face``) the threshold beyond the face
layer. The threshold depends on the drive, the bed length and ``dx``;
bisection assumes that ignition is monotone in ``u_p``, and a
non-igniting speed above an igniting one is reported (``non_monotone``).
The keyword ``x_min``, this distance's former name, is still taken (with
a DeprecationWarning) for one release.

The runs of a round go through ``map_runs(speeds) -> records``
(:class:`~meso_ddt.records.RunRecord`): serial here, on Dask workers in
:mod:`meso_ddt.studies.tube`.
"""
from __future__ import annotations

import copy
import time
import warnings
from dataclasses import dataclass, field

from .._numba import CompileTimer
from ..bisection import ksection
from ..records import RunRecord
from ..spec import ParameterError


@dataclass
class TubeThreshold:
    """``u_p_lo`` does not ignite, ``u_p_hi`` does; ``u_p_threshold`` is the
    midpoint (m/s). ``runs``: one :class:`~meso_ddt.records.RunRecord` per
    run, in the order they were run; ``non_monotone``: (igniting speed,
    non-igniting speed above it) pairs found."""

    u_p_threshold: float
    u_p_lo: float
    u_p_hi: float
    tol: float
    n_runs: int
    x_face: float
    runs: list = field(default_factory=list, repr=False)
    rounds: int = 0
    non_monotone: list = field(default_factory=list)

    @property
    def x_min(self) -> float:
        """Deprecated name of :attr:`x_face` (kept for one release)."""
        return self.x_face


def _x_face(x_face, x_min, default=None):
    """``x_face``, or the deprecated keyword ``x_min`` where that is given."""
    if x_min is not None:
        warnings.warn("x_min is now called x_face (the face layer's depth); x_min goes in the next release",
                      DeprecationWarning, stacklevel=3)
        if x_face is None:
            x_face = x_min
    x_face = default if x_face is None else x_face
    if x_face is None:
        raise TypeError("x_face (m) is required: the distance beyond which an ignition counts")
    return x_face


def run_config(base: dict, u_p: float, x_face: float) -> dict:
    """The config dict of one threshold run: ``base`` at ``u_p``, reactive
    spheres, stopping at the first ignition beyond ``x_face``, no frames."""
    cfg = copy.deepcopy(base)
    cfg.setdefault("piston", {})["u_p"] = float(u_p)
    cfg.setdefault("spheres", {}).update(enabled=True, inert=False, stop="beyond-face", x_face=float(x_face))
    cfg.setdefault("output", {}).update(frame_every=1.0, profiles=False, checkpoint_every=None)
    return cfg


def run_record(base: dict, u_p: float, x_face: float | None = None, drive_table=None, *,
               x_min: float | None = None) -> RunRecord:
    """Run ``base`` at ``u_p`` (stopping at the first ignition beyond
    ``x_face``, m); its record, with ``wall_time`` (s) and
    ``compile_time`` (s of it compiling)."""
    from .tuberun import TubeRun
    x_face = _x_face(x_face, x_min)
    t0 = time.perf_counter()
    with CompileTimer() as ct:
        run = TubeRun(run_config(base, u_p, x_face), keep_frames=False, drive_table=drive_table)
        run.run()
    return RunRecord(float(u_p), run.record, time.perf_counter() - t0, ct.seconds)


def ignites(base: dict, u_p: float, x_face: float | None = None, drive_table=None, *, x_min=None):
    """Run the config dict ``base`` at ``u_p``; returns (ignited beyond
    ``x_face``, record)."""
    rec = run_record(base, u_p, _x_face(x_face, x_min), drive_table)
    return rec.ignited, rec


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


def bracket_message(lo, hi, lo_rec: RunRecord, hi_rec: RunRecord, x_face) -> list:
    """Lines saying how [lo, hi] fails to bracket the threshold, each with
    a bracket to try (``x_face`` named ``x_min``, as the tube-threshold
    study and ``--x-min`` call it)."""
    out = []
    if lo_rec.ignited:
        g = lo_rec.beyond_face
        out.append(f"lo = {lo:g} m/s ignites beyond x_min = {x_face:g} m (cell initially at "
                   f"{g.x0:.4g} m, t = {g.time:.4g} s): the threshold is lower; try --lo {0.5 * lo:g}")
    if not hi_rec.ignited:
        out.append(f"hi = {hi:g} m/s does not ignite beyond x_min = {x_face:g} m before the run ends: "
                   f"the threshold is higher (or the bed too short); try --hi {2.0 * hi:g}")
    return out


def threshold(base: dict, lo: float, hi: float, tol: float = 0.005, x_face: float | None = None,
              drive_table=None, check_bracket: bool = True, k: int = 1, map_runs=None,
              on_round=None, *, x_min: float | None = None) -> TubeThreshold:
    """The tube threshold to ``tol`` (m/s) in [lo, hi], ignition counting
    beyond ``x_face`` (m, default 1 mm): bisection (``k = 1``) or k-section
    with ``k`` runs per round through ``map_runs`` (default serial). ``lo``
    must not ignite and ``hi`` must: checked first (one round of two runs)
    unless ``check_bracket`` is False; a bracket that fails raises
    :class:`ParameterError` saying what to try, with the two records in
    ``e.runs``."""
    x_face = _x_face(x_face, x_min, default=1e-3)
    _check(lo, hi, tol, k)
    if map_runs is None:
        def map_runs(us):
            return [run_record(base, u, x_face, drive_table) for u in us]
    runs = []
    if check_bracket:
        lo_rec, hi_rec = map_runs([lo, hi])
        runs += [lo_rec, hi_rec]
        bad = bracket_message(lo, hi, lo_rec, hi_rec, x_face)
        if bad:
            e = ParameterError(bad)
            e.runs = runs
            raise e

    def ignites_many(us):
        recs = map_runs(us)
        runs.extend(recs)
        return [r.ignited for r in recs]

    r = ksection(ignites_many, lo, hi, tol, k, on_round=on_round)
    return TubeThreshold(r.threshold, r.lo, r.hi, tol, len(runs), x_face, runs, r.rounds, r.non_monotone)
