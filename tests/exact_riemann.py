"""Exact Riemann solution of the frozen bulk system (fixed ``phi``) for the
Murnaghan solid: the reference of ``tests/transient/test_riemann.py``
and ``tests/transient/test_implicit.py``.

Two nonlinear waves and a contact that is at rest in the mass coordinate.
Shocks: Hugoniot of a barotropic medium (mass and momentum jumps),
``u* = u_L -/+ sqrt((P* - P_K)(V_K - V*))``; rarefactions: Riemann
invariants ``u +/- 2 c_s/(n - 1)``. It has its own copy of the Murnaghan
formulas on purpose: it checks the package's, it does not reuse them.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


class ExactRiemann:
    """Exact Riemann solution of the frozen system for the Murnaghan solid.

    States are ``(rho_s, u, phi)`` on each side; ``rho_s0``, ``K0``, ``n``
    the Murnaghan constants. Sample with :meth:`sample` at
    ``xi_m = (m - m_0)/t``, the mass coordinate (kg m-2) measured from the
    initial interface over time.
    """

    def __init__(self, left, right, rho_s0, K0, n):
        self.rs0, self.K0, self.n = float(rho_s0), float(K0), float(n)
        self.L = tuple(float(v) for v in left)
        self.R = tuple(float(v) for v in right)
        self.P_star, self.u_star = self._solve()

    # EOS pieces ------------------------------------------------------
    def P_s(self, rs):
        return self.K0 / self.n * ((rs / self.rs0) ** self.n - 1.0)

    def rho_s_of(self, P_s):
        return self.rs0 * (1.0 + self.n * P_s / self.K0) ** (1.0 / self.n)

    def c_s(self, rs):
        return math.sqrt(self.K0 / self.rs0 * (rs / self.rs0) ** (self.n - 1.0))

    def _wave(self, P, state):
        """Velocity change magnitude across one wave from state to pressure P."""
        rs, u, phi = state
        PK = phi * self.P_s(rs)
        VK = 1.0 / (phi * rs)
        rs_star = self.rho_s_of(P / phi)
        if P >= PK:   # shock
            Vs = 1.0 / (phi * rs_star)
            return math.sqrt(max((P - PK) * (VK - Vs), 0.0))
        return -2.0 / (self.n - 1.0) * (self.c_s(rs) - self.c_s(rs_star))

    def _solve(self):
        rsL, uL, phiL = self.L
        rsR, uR, phiR = self.R

        def g(P):
            return (uL - self._wave(P, self.L)) - (uR + self._wave(P, self.R))

        pmin = -0.999 * self.K0 / self.n * min(phiL, phiR)
        hi = max(phiL * self.P_s(rsL), phiR * self.P_s(rsR), 0.0) + 1e6
        while g(hi) > 0.0:
            hi = 2.0 * hi + 1e6
        P = brentq(g, pmin, hi, xtol=1e-6, rtol=1e-15, maxiter=500)
        return P, uL - self._wave(P, self.L)

    def _side(self, xi, state, sign):
        """State on one side; sign = -1 left wave, +1 right wave."""
        rs, u, phi = state
        PK = phi * self.P_s(rs)
        P = self.P_star
        rs_star = self.rho_s_of(P / phi)
        Z_K = phi * rs * self.c_s(rs)
        if P >= PK:
            VK, Vs = 1.0 / (phi * rs), 1.0 / (phi * rs_star)
            j = math.sqrt((P - PK) / (VK - Vs)) if VK > Vs else Z_K
            if sign * xi > j:
                return rs, u
            return rs_star, self.u_star
        Z_star = phi * rs_star * self.c_s(rs_star)
        a = sign * xi
        if a > Z_K:
            return rs, u
        if a < Z_star:
            return rs_star, self.u_star
        # inside the fan: Z = phi rho_s0 c0 eta^((n+1)/2)
        c0 = math.sqrt(self.K0 / self.rs0)
        eta = (a / (phi * self.rs0 * c0)) ** (2.0 / (self.n + 1.0))
        rs_f = self.rs0 * eta
        # Riemann invariant u - sign * 2 c_s/(n-1) constant through the fan
        u_f = u + sign * 2.0 / (self.n - 1.0) * (self.c_s(rs_f) - self.c_s(rs))
        return rs_f, u_f

    def sample(self, xi_m):
        """(rho_s, u, phi) at the Lagrangian similarity coordinates ``xi_m``."""
        xi_m = np.atleast_1d(np.asarray(xi_m, dtype=float))
        rs = np.empty_like(xi_m)
        uu = np.empty_like(xi_m)
        ph = np.empty_like(xi_m)
        for k, xi in enumerate(xi_m):
            if xi < 0.0:
                rs[k], uu[k] = self._side(xi, self.L, -1.0)
                ph[k] = self.L[2]
            else:
                rs[k], uu[k] = self._side(xi, self.R, 1.0)
                ph[k] = self.R[2]
        return rs, uu, ph
