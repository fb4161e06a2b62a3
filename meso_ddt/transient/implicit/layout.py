"""Named rows and entries of the implicit scheme's arrays (as
:mod:`meso_ddt.transient.state` names those of the bulk state).

``wk`` (shape ``(N_WK, N + 1)``; cell rows use ``[0, N)``) is the scratch of
a step; ``rates`` (shape ``(N_STAGES + 1, N_FS, N + 1)``) the rates of the
TR-BDF2 stages, ``rates[0] = F(y^n)`` kept from the last stage of the
previous step (FSAL, restart state), and in ``rates[DENSE_F0]`` the last
accepted step's own ``F(y^n)`` (FSAL overwrites ``rates[0]``; the dense
output, :mod:`.dense`, needs it); ``stages`` (shape ``(N_SREC,
N_STAGES, N)``) the accepted step's stage record; ``ctl`` the step
controller (restart state); ``opt`` the options (the ``[implicit]``
section of a run file); ``report`` what :func:`.trbdf2.try_step` reports
of the last step tried.
"""
from __future__ import annotations

import numpy as np

from ...tableau import N_STAGES

# controller state ``ctl``
CTL_H, CTL_H_OLD, CTL_ERR_OLD, CTL_VALID, CTL_NACC, CTL_WMAX = range(6)
N_CTL = 6
# rows of each stage's rates ``rates[k]``: face states (faces 0..N), Eq. 2, 3
# and 5 rates (cells)
FS_PF, FS_UF, FS_G, FS_H, FS_W = range(5)
N_FS = 5
# the slot of rates holding the last accepted step's F(y^n), for the dense output
DENSE_F0 = N_STAGES
# rows of the stage record ``stages[row, k, cell]``: at the end of stage k
(SREC_DE,     # Eq. 5 dissipation since the step's start (J/kg); 0 at k = 0
 SREC_SIG,    # sigma = (r_c/r_o)^3, grown by Eq. 12
 SREC_RS,     # rho_s (kg/m3)
 ) = range(3)
N_SREC = 3
# options ``opt``, in the order of OPT_NAMES (the [implicit] section's keys,
# meso_ddt.transient.config.Implicit, and the internal ``slopes``)
(OPT_RTOL_W, OPT_ATOL_PHI, OPT_H_MAX, OPT_T_GROW, OPT_GROW_MULT, OPT_CFL_MAX, OPT_TOL_U,
 OPT_TOL_PHI, OPT_MAX_IT, OPT_EPS_E, OPT_W_FLOOR, OPT_SLOPES) = range(12)
N_OPT = 12
OPT_NAMES = ("rtol_w", "atol_phi", "h_max", "t_grow", "grow_multiple", "cfl_max", "tol_u", "tol_phi",
             "max_it", "eps_E", "w_floor", "slopes")
# the report of a step tried, ``report``
(REP_ERR,       # error norm (<= 1 accepts)
 REP_ENERGY,    # energy residual R (J m-2)
 REP_DISS,      # the step's Eq. 5 dissipation (J m-2)
 REP_W_REF,     # Eq. 5 rate scale w_ref (W/kg)
 REP_CELL,      # the cell that sets the error norm (i for phi, -2 - i for the Eq. 5 integral), or
                # the worst Newton residual's; -1 if unknown
 REP_EXCH,      # energy exchanged between kinetic and stored forms (J m-2)
 REP_ITERS,     # Newton increments of stage k at REP_ITERS + k - 1
 ) = range(7)
N_REPORT = REP_ITERS + N_STAGES - 1
# outcomes of a step tried
STEP_OK, STEP_NEWTON, STEP_ERR, STEP_ENERGY = range(4)
BRANCH_TOL = 1e-13  # phi: f(phi) >= phi_t^n - BRANCH_TOL is the equilibrium branch (cells.eval_cells)

# scratch rows of ``wk``
(R_P, R_PV, R_PPHI, R_G, R_GPHI, R_GV, R_GPT, R_H, R_HPHI, R_HPT, R_W, R_PTV,   # cell rates, partials
 R_SLOPE_P, R_SLOPE_U, R_PF, R_UF, R_FA, R_FB, R_FC, R_FE, R_Z,                 # faces
 R_S, R_PC, R_M, R_Q, R_MT, R_QT, R_I00, R_I01, R_I10, R_I11, R_D0, R_D1,      # elimination, Thomas
 R_INC_V, R_INC_U, R_INC_PHI, R_INC_PT,                                         # Newton increment
 R_AV, R_AU, R_APHI, R_APT,                                                     # a of Y = a + g F(Y)
 R_V0, R_U0, R_E0, R_PHI0, R_PT0, R_XF0, R_ETH0,                                # the step's start
 R_SPM, R_SP0, R_SPP, R_SUM, R_SU0, R_SUP,                                      # slope partials
  R_UW, R_PW, R_PUW, R_ETH) = range(58)                                        # weighted face sums, e_th
R_MF = 58          # 16 rows: face Jacobian blocks M[j, kk, r, c] at R_MF + 4 kk + 2 r + c
R_LU = 74          # 14 rows: block LU of the pentadiagonal system
N_WK = 88


def scratch(n_cells):
    """Scratch array ``wk`` for n_cells cells."""
    return np.zeros((N_WK, n_cells + 1))
