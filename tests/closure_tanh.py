"""A closure that lives only in the tests: registered through the Python
API (:func:`meso_ddt.plugins.register_closure`), never shipped, to show
that a user's closure runs the steady threshold and a coupled transient
without any edit to the package.

Crush curve (a third functional form, neither A's power nor B's
exponential)::

    f(phi) = phi - psi_star tanh(b x)/tanh(b),   x = max(phi - phi0, 0)/(1 - phi0)

with closure A's logarithmic lock-up energy. ``K`` is fixed as for the
built-in closures by the paper's compacted end state,
``beta_eq(0.9196) = 34.52 MPa`` (incompressible solid, Eq. 6):
``K = P_s (1 - y_f)/(phi_f y_f)``, ``y_f = tanh(b x_f)/tanh(b)``.
"""
import math

from meso_ddt._numba import njit
from meso_ddt.closures import lockup
from meso_ddt.closures.lockup import CP_PSI_STAR, B, dB, crush_x, psi_max  # noqa: F401
from meso_ddt.spec import Spec

NAME = "tanh-test"
DESCRIPTION = "test-only closure: tanh crush curve, logarithmic lock-up energy"
PHI0, PHI_F, P_S_F, PSI_STAR, B_TANH = 0.655, 0.9196, 34.52e6, 0.03, 2.0
_Y_F = math.tanh(B_TANH * (PHI_F - PHI0) / (1.0 - PHI0)) / math.tanh(B_TANH)
PARAMETERS = {
    "b_tanh": Spec("1", "test closure: steepness of the tanh crush curve", 0.0, 20.0, default=B_TANH),
    "psi_star": Spec("1", "lock-up value of phi - phi_tilde", 0.0, 1.0, default=PSI_STAR),
    "K_beta": Spec("Pa", "intragranular stiffness", 0.0, default=P_S_F * (1.0 - _Y_F) / (PHI_F * _Y_F)),
}
CP_PHI0, CP_B, CP_TANH_B = range(3, 6)


def vector(p):
    """``(psi_star, K, rho_s0, phi0, b, tanh b)``."""
    return (p.psi_star, p.K_beta, p.rho_s0, p.phi0, p.b_tanh, math.tanh(p.b_tanh))


def check(p):
    errors = lockup.check(p)
    if errors:
        return errors
    if p.psi_star * p.b_tanh / (math.tanh(p.b_tanh) * (1.0 - p.phi0)) >= 1.0:
        return [f"b_tanh = {p.b_tanh!r} is out of range with psi_star = {p.psi_star!r}: f(phi) must rise"]
    return []


@njit(error_model="numpy")
def psi_eq(phi, cp):
    """(phi - f(phi), 1 - f'(phi))."""
    phi0 = cp[CP_PHI0]
    x = crush_x(phi, phi0)
    if x <= 0.0:
        return 0.0, 0.0
    b = cp[CP_B]
    t = math.tanh(b * x)
    ps = cp[CP_PSI_STAR]
    return ps * t / cp[CP_TANH_B], ps * b * (1.0 - t * t) / cp[CP_TANH_B] / (1.0 - phi0)
