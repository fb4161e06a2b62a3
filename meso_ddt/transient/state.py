"""Named rows and entries of the transient kernels' arrays (as clawpack's
``*_constants.py`` name the components of ``q``).

``q`` (shape ``(N_Q, n_cells)``) is the bulk state of the Lagrangian cells
and their running accounts; the cell faces ``x_f`` (m, ``n_cells + 1``)
are separate. ``s`` is the settings vector of a run, ``w`` the scratch of a
step, ``acc`` the boundary and Newton accounts, ``rec`` what a chunk of
steps records for the spheres, ``piston_table`` the piston drive's table.
"""
import numpy as np

from .._numba import njit
# bulk state rows
(V,          # specific volume (m3/kg)
 U,          # velocity (m/s)
 E,          # total specific energy e + u^2/2 (J/kg)
 PHI,        # solid volume fraction
 PHI_TILDE,  # no-load solid volume fraction
 SIGMA,      # (r_c/r_o)^3 of the cell's localization centre (Eq. 12)
 E_DISS,     # cumulative Eq. 5 dissipation (J/kg)
 E_NUM,      # cumulative thermal energy added by the hydro step (J/kg)
 DE_STEP,    # Eq. 5 dissipation of the last step (J/kg)
 ) = range(9)
N_Q = 9

# settings vector
(S_DM,          # cell mass per unit area (kg m-2)
 S_CFL,         # CFL number on the solid sound speed
 S_ORDER,       # 1 or 2 (MUSCL-Hancock)
 S_LIMITER,     # code of meso_ddt.transient.muscl.LIMITERS
 S_DRIVE,       # code of meso_ddt.transient.drives.DRIVES
 S_U_P,         # piston speed (m/s)
 S_T_RAMP,      # ramp time (s)
 S_U_WALL,      # speed of the far wall (m/s)
 S_MU_C,        # compaction viscosity (kg m-1 s-1), Eq. 2
 S_MU_TILDE,    # no-load relaxation time (s), Eq. 3
 S_EQUILIBRIUM, # 1: phi_tilde = max(phi_tilde, f(phi)) (Eq. 3's limit)
 S_COMPACTION,  # 0 freezes phi (pure hydro)
 S_P_Y,         # plastic flow stress (Pa), Eq. 12
 S_NEWTON_MAXIT,  # Newton iterations per source-step stage
 ) = range(14)
N_S = 14

# step scratch rows (length n_cells + 1)
W_P, W_Z, W_DP, W_DU, W_PF, W_UF, W_ITERS, W_RS = range(8)
N_W = 8

# accounts
(ACC_PISTON_IMPULSE,   # Pa s
 ACC_PISTON_WORK,      # J m-2
 ACC_WALL_IMPULSE,
 ACC_WALL_WORK,
 ACC_NEWTON_MAX,       # most Newton iterations in a cell's source step
 ACC_NEWTON_FAIL,      # source-step cell updates whose Newton failed
 ACC_NEWTON_SUM,
 ACC_FAIL_CELL,        # first cell whose Newton failed (-1: none)
 ACC_FAIL_TIME,        # time (s) of the step where it failed
 ) = range(9)
N_ACC = 9
# the implicit scheme's accounts (meso_ddt.transient.implicit), after the
# shared ones; there ACC_NEWTON_MAX/ACC_NEWTON_SUM count Newton increments
# per stage and ACC_NEWTON_FAIL hard failures (the step size collapsed)
(ACC_STEPS,            # accepted steps
 ACC_REJECT_ERR,       # steps rejected by the error estimate
 ACC_REJECT_ENERGY,    # ... by the energy-residual check
 ACC_REJECT_NEWTON,    # ... because Newton did not converge (or left the valid range)
 ACC_ENERGY_RES,       # sum of the per-step energy residuals R (J m-2)
 ACC_DISS,             # sum of the per-step Eq. 5 dissipation (J m-2)
 ACC_ENERGY_RES_MIN,   # most negative R/(dissipated + exchanged) of a step (0 if none)
 ACC_H_MIN,            # smallest accepted step (s)
 ACC_H_MAX,            # largest accepted step (s)
 ACC_STAGES,           # stages tried
 ) = range(N_ACC, N_ACC + 10)
N_ACC_IMPLICIT = N_ACC + 10

# records of a chunk (shape (N_REC, k + 1, n_cells)); REC_T uses column 0
REC_T, REC_E, REC_S = range(3)
N_REC = 3


@njit(cache=True)
def row_length(n):
    """Row length of the 2-D arrays above for ``n`` entries: padded to an
    odd number of 64-byte cache lines. With rows a multiple of 4 KiB apart
    (or close to it: 2000 cells of 8 bytes), a loop that reads one row and
    writes another stalls on false store-to-load dependencies between
    addresses equal modulo 4 KiB; the cell loops then run 2-3x slower.
    Kernels use the first ``n`` entries of each row."""
    lines = (n + 7) // 8
    if lines % 2 == 0:
        lines += 1
    return 8 * lines


def make_settings(dm, mu_c, mu_tilde, cfl=0.8, order=2, limiter=1, drive=0, u_p=0.0, t_ramp=2e-6,
                  u_wall=0.0, equilibrium=True, compaction=True, P_Y=1.11e9, newton_maxit=50) -> np.ndarray:
    """The settings vector ``s`` (the ``S_*`` entries above), SI units."""
    s = np.zeros(N_S)
    s[S_DM], s[S_CFL], s[S_ORDER], s[S_LIMITER] = dm, cfl, order, limiter
    s[S_DRIVE], s[S_U_P], s[S_T_RAMP], s[S_U_WALL] = drive, u_p, t_ramp, u_wall
    s[S_MU_C], s[S_MU_TILDE] = mu_c, mu_tilde
    s[S_EQUILIBRIUM], s[S_COMPACTION] = float(bool(equilibrium)), float(bool(compaction))
    s[S_P_Y], s[S_NEWTON_MAXIT] = P_Y, newton_maxit
    return s
