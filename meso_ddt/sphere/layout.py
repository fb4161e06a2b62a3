"""Named rows and entries of the sphere kernels' arrays (as clawpack's
``*_constants.py`` name the components of ``q``).

* ``g`` (grid, shape ``(N_G, N)``): the normalized inner/outer ``(r/r_o)^3``
  of each radial cell, their difference (volume fractions), and the
  conduction coefficients (1/s) to the inner and outer neighbour;
* ``F`` (factors of ``I - c h A``, shape ``(N_F, N)``);
* ``sp`` (settings vector): material constants and solver controls;
* ``wk`` (workspace, shape ``(N_WORK, N)``) and ``bufs`` (per-step
  buffers, shape ``(N_BUF, N)``);
* ``stp`` (one step's data) and ``res`` (what the driver reports).
"""
# grid rows
G_A, G_B, G_W, G_L, G_U = range(5)
N_G = 5

# factor rows (meso_ddt.sphere.linalg.factor_conduction)
F_CF, F_IM, F_QF = range(3)
N_F = 3

# settings vector
(SP_CV,        # specific heat c_v (J kg-1 K-1)
 SP_QC,        # q / c_v (K)
 SP_Z,         # Arrhenius prefactor z (1/s); 0 for an inert sphere
 SP_TA,        # activation temperature T_a (K)
 SP_TCUT,      # ignition: T_hat above this (K) (docs/model.md)
 SP_MAXIT,     # Newton iterations per stage
 SP_TOL,       # Newton tolerance (relative to 1 + max |T|)
 SP_MAXLEVEL,  # sub-step halvings allowed (0: none, the caller controls the step)
 SP_RTOL,      # error estimate: relative tolerance
 SP_ATOL,      # error estimate: absolute tolerance (K)
 SP_T0,        # initial (bulk) temperature (K)
 SP_SKIP_E,    # transient: a cell's sphere is stepped once its dissipation exceeds this (J/kg)
 SP_MELT,      # melting: 0 off, MELT_LATENT, MELT_CAP (meso_ddt.sphere.melt)
 SP_TM,        # melting temperature in the hot spot (K)
 SP_LC,        # L_melt / c_v (K): the state row holds H = h/c_v = T + SP_LC f
 SP_MRATE,     # factor on z in molten material
 ) = range(16)
N_SP = 16
MELT_LATENT, MELT_CAP = 1, 2

# workspace rows; error_norm reuses the first rows for the rates
(WK_JAC,    # stage Newton: reaction Jacobian        | error_norm: f0 of T
 WK_CFH,    # stage Newton: fresh factors (hot rows) | error_norm: f0 of lam
 WK_FGT,    #                                         | error_norm: f at the stage, T
 WK_RES,    # stage Newton: residual / correction    | error_norm: f at the stage, lam
 WK_LO,     #                                         | error_norm: lower diagonal
 WK_DI,     #                                         | error_norm: diagonal
 WK_TS,     # stage value of T
 WK_LS,     # stage value of lam
 WK_RT,     # stage right-hand side, T               | error_norm: upper diagonal
 WK_RL,     # stage right-hand side, lam             | error_norm: f(t+h) of lam
 WK_RHS,    #                                         | error_norm: right-hand side
 WK_ERR,    #                                         | error_norm: filtered error
 WK_CF, WK_IM, WK_QF,   # factors of a sub-step's own I - c h A
 ) = range(15)
N_WORK = 15

# per-step buffers
B_DEP1, B_DEP2, B_DEPT, B_TN, B_LN = range(5)
N_BUF = 5

# one step's data (meso_ddt.sphere.driver.sphere_step)
(STP_H,     # step length (s)
 STP_T0,    # time at the start (s)
 STP_SHIFT, # uniform shift added first (K)
 STP_DE1,   # Eq. 5 dissipation over the first stage (J/kg)
 STP_DE,    # over the whole step (J/kg)
 STP_SIG0, STP_SIG1, STP_SIG2,   # (r_c/r_o)^3 at t, t + GAMMA h, t + h
 ) = range(8)
N_STP = 8

# what the driver reports
(RES_ITERS,     # Newton iterations
 RES_DONE,      # fraction of the step done (1, less where it ignited)
 RES_IGNITED,   # 1 if the sphere ignited in the step
 RES_TMAX,      # max T_hat at the end (K)
 RES_TAVG,      # volume-averaged T_hat (K)
 RES_LAVG,      # volume-averaged lam_hat
 RES_PEAK,      # running peak centre T_hat (K), in/out
 RES_PEAK_T,    # its time (s), in/out
 RES_HELD,      # melt = cap: deposit withheld from molten material in the step (K, volume average)
 RES_SPLIT,     # 1 if the step was taken in sub-steps (the stage values are then the last sub-step's)
 ) = range(10)
N_RES = 10
