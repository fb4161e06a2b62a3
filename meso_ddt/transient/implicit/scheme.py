"""The implicit bulk scheme as the run sees it: :class:`ImplicitBulk` (the
method is in :mod:`meso_ddt.transient.implicit`)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ...tableau import N_STAGES
from ..bulk import BulkState, SolverFailure, StageRecord
from ..config import Implicit
from ..state import (ACC_ENERGY_RES_MIN, ACC_FAIL_CELL, ACC_FAIL_TIME, ACC_H_MAX, ACC_H_MIN, ACC_NEWTON_FAIL,
                     ACC_NEWTON_SUM, ACC_REJECT_ENERGY, ACC_REJECT_ERR, ACC_REJECT_NEWTON, ACC_STEPS,
                     N_ACC_IMPLICIT)
from .layout import N_CTL, N_FS, N_REPORT, N_SREC, OPT_NAMES, R_ETH, SREC_DE, SREC_RS, SREC_SIG, scratch
from .stepping import advance


def make_opt(options=None, slopes=True) -> np.ndarray:
    """Option vector ``opt`` from the ``[implicit]`` section (a
    :class:`~meso_ddt.transient.config.Implicit`, or a dict of some of its
    keys; the others take the section's defaults; ``cfl_max`` None: no
    cap); ``slopes`` False gives first order in space whatever ``run.order``
    says (a test's switch; ``run.order = 1`` is the user's)."""
    if options is None:
        options = Implicit()
    elif isinstance(options, dict):
        unknown = set(options) - {f.name for f in dataclasses.fields(Implicit)}
        if unknown:
            raise ValueError(f"unknown implicit-scheme options: {sorted(unknown)}; allowed: {OPT_NAMES[:-1]}")
        options = Implicit(**options)
    d = dataclasses.asdict(options)
    d["cfl_max"] = math.inf if d["cfl_max"] is None else d["cfl_max"]
    d["slopes"] = 1.0 if slopes else 0.0
    return np.array([float(d[k]) for k in OPT_NAMES])


class ImplicitBulk(BulkState):
    """The bulk advanced by the implicit scheme (``[run] scheme =
    "implicit"``): the state of :class:`~meso_ddt.transient.bulk.BulkState`
    with ``acc`` of length N_ACC_IMPLICIT, plus ``rates`` and ``ctl`` (the
    stage rates, ``rates[0] = F(y^n)``, and the controller: restart
    state), ``opt`` (:func:`make_opt`), the stage record ``stages`` of the
    last accepted step, the scratch ``wk`` and the report of the last step
    tried. One accepted step is one sphere step (:meth:`step`)."""

    name = "implicit"
    CHUNK = 1      # accepted steps per advance() call of a run loop (front samples)
    N_ACC = N_ACC_IMPLICIT

    def __init__(self, q, x_f, s, model, piston_table=None, options=None, slopes=True):
        super().__init__(q, x_f, s, model, piston_table)
        n = self.n
        self.opt = make_opt(options, slopes)
        self.rates = np.zeros((N_STAGES, N_FS, n + 1))
        self.stages = np.zeros((N_SREC, N_STAGES, n))
        self.ctl = np.zeros(N_CTL)
        self.wk = scratch(n)
        self.report = np.zeros(N_REPORT)

    @classmethod
    def for_run(cls, q, x_f, s, model, piston_table, cfg):
        """The bulk of a run of config ``cfg`` (its [implicit] section)."""
        return cls(q, x_f, s, model, piston_table, options=cfg.implicit)

    @property
    def fs(self):
        """F(y^n), the rates the next step starts from (rows FS_*)."""
        return self.rates[0]

    def advance(self, t_stop, max_steps=10 ** 9):
        """Advance to ``t_stop`` (s) or by ``max_steps`` accepted steps;
        returns the accepted steps taken. Raises SolverFailure if the step
        size collapses (Newton or the error test failing far below the CFL
        step)."""
        t, n, _ = advance(self.q, self.x_f, self.t, float(t_stop), int(max_steps),
                          (self.s, self.piston_table, self.model.m, self.opt),
                          (self.rates, self.stages, self.ctl, self.acc, self.wk, self.report))
        self.t = t
        self.steps += n
        self.check()
        return n

    def step(self, t_stop):
        """One accepted step (landing on ``t_stop``): its stage record, exact
        (the stages are the spheres' TR-BDF2 stages), or None if no step
        was taken."""
        t0 = self.t
        if self.advance(float(t_stop), 1) == 0:
            return None
        r = self.stages
        return StageRecord(t0, self.t, r[SREC_DE].copy(), r[SREC_SIG].copy(), r[SREC_RS].copy(),
                           self.wk[R_ETH, : self.n].copy())

    def check(self):
        """Raise :class:`SolverFailure` after a hard failure of the implicit step."""
        a = self.acc
        if a[ACC_NEWTON_FAIL] > 0:
            raise SolverFailure(
                f"implicit bulk step: the step size collapsed (below 1e-6 CFL steps) at "
                f"t = {a[ACC_FAIL_TIME]:.6e} s, step {self.steps}, worst cell {int(a[ACC_FAIL_CELL])} "
                f"({int(a[ACC_REJECT_NEWTON])} Newton, {int(a[ACC_REJECT_ERR])} error and "
                f"{int(a[ACC_REJECT_ENERGY])} energy rejections so far)")

    @property
    def de_stage(self):
        """Eq. 5 dissipation (J/kg) of the last accepted step's first stage."""
        return self.stages[SREC_DE, 1]

    @property
    def rho_s_stage(self):
        """Solid density (kg/m3) at the first stage (t + gamma h) of the last
        accepted step."""
        return self.stages[SREC_RS, 1].copy()

    def energy_residual(self):
        """Total-energy residual over the run relative to the dissipated
        energy: (piston work - wall work - kinetic - stored - Eq. 5)/Eq. 5,
        i.e. sum dm e_num / sum dm e_diss (the numerical dissipation and
        quadrature error; stored = e_cold + B)."""
        d = float(np.sum(self.e_diss))
        return float(np.sum(self.e_num)) / d if d > 0 else 0.0

    def stats(self) -> dict:
        """Step statistics of the run so far (summary entries)."""
        a = self.acc
        return {"implicit_steps": int(a[ACC_STEPS]),
                "newton_per_stage": float(a[ACC_NEWTON_SUM] / max((N_STAGES - 1) * a[ACC_STEPS], 1)),
                "reject_error": int(a[ACC_REJECT_ERR]), "reject_energy": int(a[ACC_REJECT_ENERGY]),
                "reject_newton": int(a[ACC_REJECT_NEWTON]), "h_min": float(a[ACC_H_MIN]),
                "h_max": float(a[ACC_H_MAX]), "energy_residual": self.energy_residual(),
                "energy_residual_min_step": float(a[ACC_ENERGY_RES_MIN])}

    @classmethod
    def describe(cls, summary: dict) -> str:
        s = summary
        if "newton_per_stage" not in s:
            return ""
        return (f", {s['newton_per_stage']:.2f} Newton increments per stage, {s['reject_error']} error / "
                f"{s['reject_energy']} energy / {s['reject_newton']} Newton rejections, energy residual "
                f"{s['energy_residual']:+.1e}")


def warm(model) -> None:
    """Compile (or load) the implicit kernels for a model: a few steps of a
    tiny bed."""
    from ..stepper import warm_bulk
    warm_bulk(model, ImplicitBulk).advance(1e-9, 2)
