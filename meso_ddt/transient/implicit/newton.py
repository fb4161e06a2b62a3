"""Newton's method for one implicit stage ``Y = a + g F(Y)`` of the bulk
(:mod:`meso_ddt.transient.implicit`): the unknowns are ``(V, u, phi[,
phi_tilde])`` per cell (``E`` and the faces follow from the weighted stage
fluxes, :mod:`.trbdf2`); each increment is one banded solve
(:mod:`.banded`), damped so that the state stays valid. About 2 increments
per stage: Newton converges quadratically.

``y = (V, u, phi, phi_t)`` are the state's rows (``phi_t``: phi_tilde), updated
in place; ``cst`` the step's constants, :data:`CONSTANTS`.
"""
from __future__ import annotations

import math

from ..._numba import njit
from ...material import psi_max
from .banded import newton_increment
from .cells import eliminate_cells, eval_cells
from .faces import eval_faces
from .layout import R_INC_PHI, R_INC_PT, R_INC_U, R_INC_V, R_PTV

# the entries of ``cst``, a step's constants: cell mass (kg m-2), the model,
# mu_c (kg m-1 s-1), mu_tilde (s), the equilibrium and compaction flags, the
# limiter code, 1.0/0.0 slopes on/off, the wall speed (m/s), Newton's
# increments per stage and its tolerances (m/s; phi)
CONSTANTS = ("dm", "m", "mu_c", "mu_t", "equilibrium", "compaction", "limiter", "slopes", "u_wall",
             "max_it", "tol_u", "tol_phi")


@njit(cache=True)
def _apply(V, u, phi, phi_t, wk, m, equilibrium):
    """Add the Newton increment, halving it (up to 30 times) until V > 0,
    0 < phi < 1 and (finite mu_tilde) 0 < phi_t, phi - phi_t < psi_max.
    Returns (ok, max |du| (m/s), max |dphi|, max |dpt|)."""
    N = V.shape[0]
    pmax = psi_max(m)
    s = 1.0
    good = False
    for _ in range(31):
        good = True
        for i in range(N):
            Vn = V[i] + s * wk[R_INC_V, i]
            pn = phi[i] + s * wk[R_INC_PHI, i]
            if not (Vn > 0.0 and pn > 0.0 and pn < 1.0):
                good = False
                break
            if not equilibrium:
                qn = phi_t[i] + s * wk[R_INC_PT, i]
                if not (qn > 0.0 and pn - qn < pmax):
                    good = False
                    break
        if good:
            break
        s *= 0.5
    if not good:
        return False, 0.0, 0.0, 0.0
    mu = 0.0
    mp = 0.0
    mq = 0.0
    for i in range(N):
        a = s * wk[R_INC_V, i]
        V[i] += a
        b = s * wk[R_INC_U, i]
        u[i] += b
        c = s * wk[R_INC_PHI, i]
        phi[i] += c
        mu = max(mu, abs(b))
        mp = max(mp, abs(c))
        if not equilibrium:
            d = s * wk[R_INC_PT, i]
            phi_t[i] += d
            mq = max(mq, abs(d))
    if s < 1.0:
        mu = math.inf      # a damped step is never the last one
    return True, mu, mp, mq


@njit(cache=True)
def solve_stage(y, g, u_pist, wk, cst):
    """Newton solve of the stage ``Y = a + g F(Y)`` (``a`` in R_AV.., g in s),
    from the guess in ``y``, which receives the solution; the piston moves
    at ``u_pist`` (m/s) at the stage's time. Converged when the residual at
    an iterate has max |r_u|, max Z |r_V| <= tol_u (m/s) and max |r_phi|,
    |r_pt| <= tol_phi (about the size of the increment that would follow:
    the Newton matrix ``I - g J`` of this dissipative system does not
    amplify); the face and cell values of ``wk`` (R_PF, R_UF, R_G, R_H,
    R_W, R_PTV) are then those of the solution (its F). Returns (increments
    taken, or -1: no convergence in max_it increments or an invalid state;
    the cell with the largest residual, -1 if unknown)."""
    V, u, phi, phi_t = y
    dm, m, mu_c, mu_t, equilibrium, compaction, limiter, slopes, u_wall, max_it, tol_u, tol_phi = cst
    N = V.shape[0]
    g_dm = g / dm
    worst = -1
    for it in range(max_it + 1):
        if not eval_cells(V, phi, phi_t, wk, m, mu_c, mu_t, equilibrium, compaction):
            return -1, worst
        eval_faces(u, wk, u_pist, u_wall, limiter, slopes)
        nu, nphi, npt, worst = eliminate_cells(V, u, phi, phi_t, g, dm, wk, equilibrium, compaction, tol_u,
                                               tol_phi)
        if nu <= tol_u and nphi <= tol_phi and npt <= tol_phi:
            if equilibrium:
                for i in range(N):
                    phi_t[i] = wk[R_PTV, i]
            return it, -1
        if it == max_it:
            return -1, worst
        if not newton_increment(N, g_dm, wk, slopes != 0.0):
            return -1, worst
        ok, _, _, _ = _apply(V, u, phi, phi_t, wk, m, equilibrium)
        if not ok:
            return -1, worst
    return -1, worst
