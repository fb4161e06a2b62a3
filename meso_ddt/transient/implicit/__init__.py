"""Implicit large-time-step bulk scheme: ``[run] scheme = "implicit"``.

The same Lagrangian finite-volume Godunov discretization in the mass
coordinate as :mod:`~meso_ddt.transient.stepper` (cell ``i`` of mass ``dm``,
kg m-2; faces ``j = 0..N``), written as a method of lines and integrated in
time by TR-BDF2 with the compaction relaxation (Eq. 2, and Eq. 3 for finite
``mu_tilde``) in the same Newton solve ("monolithic"), so that the step is
limited by the accuracy of the slow compaction wave, not by the solid sound
speed.

Semi-discrete system (Eq. 1 in the mass coordinate, ``P = phi P_s(rho_s)``,
``rho_s = 1/(phi V)``)::

    dV_i/dt   =  (u*_{i+1} - u*_i)/dm                               [m3 kg-1 s-1]
    du_i/dt   = -(P*_{i+1} - P*_i)/dm                               [m s-2]
    dE_i/dt   = -(P*u*_{i+1} - P*u*_i)/dm                           [W/kg]
    dphi_i/dt =  G = phi(1-phi)/mu_c (P_s - beta)                   (Eq. 2) [1/s]
    dpt_i/dt  =  H = max(f(phi) - phi_t, 0)/mu_tilde                   (Eq. 3) [1/s]
                 (equilibrium limit: phi_t = max(phi_t^n, f(phi)), H = f' G; phi_t is phi_tilde)
    dx_j/dt   =  u*_j

Face states ``(P*, u*)``: :mod:`.faces`, with the impedances ``Z = rho
c_s`` frozen at the start of each step.

Time integration: TR-BDF2 (:data:`meso_ddt.tableau.TR_BDF2`; L-stable,
stiffly accurate, the method and stage fraction of the sphere and of the
steady solver), one loop over its stages (:mod:`.trbdf2`)::

    Y1      = y^n + d h (F(y^n) + F(Y1))               trapezoid to t + gamma h
    y^{n+1} = y^n + h (w F(y^n) + w F(Y1) + d F(y^{n+1}))          BDF2 to t + h

``F(y^n)`` is the last stage of the previous step (FSAL, kept in ``rates[0]``).
The conservative variables (``V, u, E``, faces ``x``) are updated from the
weighted stage fluxes, so mass, momentum and energy change only by the
boundary fluxes, to round-off, whatever the Newton tolerance; ``phi`` and
``phi_t`` take the stage values (stiffly accurate).

Newton (per stage ``Y = a + g F(Y)``, ``g = d h``; :mod:`.newton`): the
unknowns are ``(V, u, phi[, phi_t])`` per cell; ``E`` and ``x`` follow. With
``Z`` held fixed over the step the face states are functions of the cell
``(P, u)`` only; the compaction rows are eliminated per cell
(:mod:`.cells`), which leaves a 2x2 block system in ``(dP_i, du_i)``,
block-pentadiagonal with the limited slopes differentiated, block-
tridiagonal at first order (:mod:`.banded`).

Eq. 5 (W/kg), ``w = V [(P_s - beta) G + beta H]`` (both terms >= 0), is
integrated with the method's own weights at its stage states:
``de_step = h (w w^n + w w_1 + d w^{n+1})`` per cell (J/kg, ``q[DE_STEP]``),
and over each stage (the stage record,
:class:`~meso_ddt.transient.bulk.StageRecord`; over ``[t, t + gamma h]``
the sphere's TR-BDF2 stage). ``e_num`` gains ``Delta e_th - de_step``,
``e_th = E - u^2/2 - e_cold - B``, so bulk and sphere energies agree to
round-off in every cell. ``sigma = (r_c/r_o)^3`` grows by Eq. 12,
``dsigma = rho_s de/P_Y``, over each stage with the stage's mean ``rho_s``
(its values at the stage ends in the stage record).

Step control (:mod:`.stepping`): the embedded TR-BDF2 error estimate
``h (e_0 F^n + e_1 F_1 + e_2 F^{n+1})`` (third-order reference) of ``phi``
(absolute, ``atol_phi``) and of the Eq. 5 integral (relative to ``h w_ref``, ``w_ref`` the largest
rate in the bed so far in the run, ``rtol_w``), with the predictive
(Gustafsson) controller the steady solver uses (:mod:`meso_ddt.stepsize`). The step starts from the explicit CFL
step and its cap grows linearly to ``grow_multiple`` CFL steps over
``t_grow``. A ramp drive's corner ``t = t_ramp`` and ``t_stop`` are landed
on. A step is rejected (and ``h`` cut) if Newton fails or leaves the valid
range (h/4), the error norm is > 1, or the step creates energy (h/2): the
total-energy residual ``R = sum dm (Delta e_th - de_step)`` (piston work -
kinetic - stored - dissipated) below ``-eps_E`` times the energy the step
dissipated and exchanged between kinetic and stored forms. A step size
below 1e-6 CFL steps is a hard failure (``acc[ACC_NEWTON_FAIL]``, the cell
in ``acc[ACC_FAIL_CELL]``); :meth:`ImplicitBulk.check` raises
:class:`~meso_ddt.transient.bulk.SolverFailure`.

Modules: :mod:`.layout` (named rows, options, report entries),
:mod:`.cells` and :mod:`.faces` (residual and Jacobian assembly),
:mod:`.banded` (the block solves), :mod:`.newton`, :mod:`.trbdf2` (the
step), :mod:`.stepping` (the controller and the run of steps),
:mod:`.scheme` (:class:`ImplicitBulk`).

All kernels are serial (no prange) and cached.
"""
from __future__ import annotations

from .scheme import ImplicitBulk, make_opt, warm

__all__ = ["ImplicitBulk", "make_opt", "warm"]
