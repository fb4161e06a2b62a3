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
                     N_ACC_IMPLICIT, S_EQUILIBRIUM)
from .dense import dense_state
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
    tried. One accepted step is one sphere step (:meth:`step`).

    Dense output (``DENSE``): after a call that took one accepted step,
    :meth:`at` gives the state at any time inside it (:mod:`.dense`), so a
    run's frames need not clip the steps; ``q0``, ``xf0``, ``acc0`` keep
    the step's start for it."""

    name = "implicit"
    CHUNK = 1      # accepted steps per advance() call of a run loop (front samples)
    N_ACC = N_ACC_IMPLICIT
    DENSE = True   # frames are interpolated inside the steps (at()), which do not land on them

    def __init__(self, q, x_f, s, model, piston_table=None, options=None, slopes=True):
        super().__init__(q, x_f, s, model, piston_table)
        n = self.n
        self.opt = make_opt(options, slopes)
        self.rates = np.zeros((N_STAGES + 1, N_FS, n + 1))     # + the dense output's F_0 (layout.DENSE_F0)
        self.stages = np.zeros((N_SREC, N_STAGES, n))
        self.ctl = np.zeros(N_CTL)
        self.wk = scratch(n)
        self.report = np.zeros(N_REPORT)
        self.q0 = self.q.copy()          # the last accepted step's start (dense output)
        self.xf0 = self.x_f.copy()
        self.acc0 = self.acc.copy()
        self.t0 = -1.0                   # its start time (s); < 0: no single step to interpolate in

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
        t0 = self.t
        self.q0[...] = self.q
        self.xf0[...] = self.x_f
        self.acc0[...] = self.acc
        t, n, _ = advance(self.q, self.x_f, self.t, float(t_stop), int(max_steps),
                          (self.s, self.piston_table, self.model.m, self.opt),
                          (self.rates, self.stages, self.ctl, self.acc, self.wk, self.report))
        self.t = t
        self.steps += n
        # one accepted step: the dense output interpolates in it (else the
        # start kept is not the last step's)
        self.t0 = t0 if (n == 1 and t > t0) else -1.0
        self.check()
        return n

    def at(self, t) -> BulkState:
        """The bulk at time ``t`` (s) inside the last accepted step (``t0 <=
        t <= self.t``) from the dense output (:mod:`.dense`): a plain
        :class:`~meso_ddt.transient.bulk.BulkState` (its fields and
        diagnostics; ``acc`` with the boundary impulse and work up to
        ``t``, ``steps`` the steps taken to the step's end). ``t`` at the
        step's end gives the state itself."""
        t = float(t)
        if t == self.t:
            theta = 1.0
        elif self.t0 < 0.0 or not (self.t0 <= t <= self.t):
            raise ValueError(f"t = {t!r} s is not inside the last accepted step "
                             f"[{self.t0!r}, {self.t!r}] s (dense output after one step only)")
        else:
            theta = (t - self.t0) / (self.t - self.t0)
        # copies: BulkState keeps a contiguous x_f as it is, and dense_state writes the snapshot's
        snap = BulkState(self.q[:, : self.n], self.x_f.copy(), self.s, self.model, self.piston_table)
        snap.acc = self.acc.copy()
        if theta < 1.0:
            dense_state(theta, self.t - self.t0, self.dm, (self.q0, self.xf0, self.acc0), self.rates,
                        self.stages, self.model.m, bool(self.s[S_EQUILIBRIUM] != 0.0),
                        (snap.q, snap.x_f, snap.acc))
        snap.t = t
        snap.steps = self.steps
        return snap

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
