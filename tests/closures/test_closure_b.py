"""Closure B is a real plug-in: with ``Params(closure="B")`` the steady
solver runs closure B's functions, and B reproduces the calibration targets
of the paper's Section 4 (u_p = 85.6 m/s, R = 25 um, incompressible,
N = 100) with the tolerances of closure A's tests (tests/steady/test_endstate.py,
tests/steady/test_solver.py). Parametrized over closures A and B."""
import numpy as np
import pytest
from scipy.integrate import quad

from meso_ddt.model import Model
from meso_ddt.output import result, scalars
from meso_ddt.params import Params
from meso_ddt.steady import end_state, solve, threshold

CLOSURES = ["A", "B"]


@pytest.fixture(scope="module", params=CLOSURES)
def inert(request, steady_inert_a):
    p = Params(closure=request.param)
    if p == Params():                     # closure A: the session's solve(85.6, inert=True, N=100)
        return p, steady_inert_a
    return p, solve(85.6, p, inert=True, N=100)


@pytest.mark.parametrize("closure", CLOSURES)
def test_end_state(closure):
    """Anchor 1 (K): paper D = 297.5 m/s, phi_f = 0.92, P_s = 34.5 MPa (DESIGN 5)."""
    es = end_state(85.6, Params(closure=closure))
    assert es.D == pytest.approx(297.50, abs=0.01)
    assert es.phi_f == pytest.approx(0.9196, abs=1e-4)
    assert es.P_s_f == pytest.approx(34.52e6, abs=0.01e6)


@pytest.mark.parametrize("closure", CLOSURES)
def test_recoverable_energy_of_the_compacted_state(closure):
    """Anchor 2 (psi_star): B(phi_f, f(phi_f)) = B_f = 127.9 J/kg at phi_f = 0.9196
    (closure B's calibration, meso_ddt.closures.b), Eq. 6."""
    m = Model(Params(closure=closure))
    assert m.B(0.9196, m.f(0.9196)) == pytest.approx(127.9, abs=0.05)


def test_reference_values(inert):
    """Paper Section 4 on the inert path; tolerances of closure A's test."""
    _, ds = inert
    a = scalars(ds)
    assert float(ds["T"][-1]) == pytest.approx(302.36, abs=0.02)       # bulk T behind the wave (paper 302.4)
    assert float(ds.r_c[0]) == pytest.approx(0.930e-6, abs=0.0005e-6)  # paper 0.93 um
    assert float(ds.r_c[-1]) == pytest.approx(2.550e-6, abs=0.005e-6)  # paper 2.55 um
    assert a["S_hat_peak"] / 1e15 == pytest.approx(0.52, abs=0.01)     # paper 0.52 GW/cm^3 (anchor 3)
    assert a["phi_at_S_hat_peak"] == pytest.approx(0.73, abs=0.01)     # paper 0.73
    # paper 735.5 K; every closure stays ~3.6 K below it (DESIGN 1.2: the
    # centre rise does not depend on the closure), so both are held to
    # closure A's reference (DESIGN 5) with closure A's tolerance
    assert a["T_hat_peak"] == pytest.approx(731.9, abs=2.0)


@pytest.mark.parametrize("closure", CLOSURES)
def test_reference_threshold(closure, steady_threshold_a):
    """Paper: 85.6 m/s does not ignite, 85.7 does; DESIGN 5 (N = 100): 85.59 m/s."""
    p = Params(closure=closure)
    r = steady_threshold_a if p == Params() else threshold(p)      # closure A: the session's threshold()
    assert r.u_p_threshold == pytest.approx(85.59, abs=0.05)


def test_the_kernel_runs_the_chosen_closure(inert):
    """Eq. 2 on the steady path, dphi/dt = phi (1 - phi)/mu_c (P_s - beta_eq(phi)),
    with P_s on the Rayleigh line P_s = rho_0 D^2 (phi - phi0)/phi^2
    (incompressible): the particle time between two recorded points equals
    the integral of dphi over the rate with the chosen closure's beta_eq,
    and not with the other closure's."""
    p, ds = inert
    t, phi = ds.t_particle.values, ds.phi.values
    D, rho0 = result(ds, "D"), p.rho_s0 * p.phi0
    i1, i2 = np.argmin(abs(phi - 0.70)), np.argmin(abs(phi - 0.90))

    def dt(closure):
        m = Model(Params(closure=closure))

        def inv_rate(x):
            P_s = rho0 * D ** 2 * (x - p.phi0) / x ** 2
            return p.mu_c / (x * (1.0 - x) * (P_s - m.beta_eq(x)))
        return quad(inv_rate, phi[i1], phi[i2], epsabs=0.0, epsrel=1e-10)[0]

    other = "B" if p.closure == "A" else "A"
    assert dt(p.closure) == pytest.approx(t[i2] - t[i1], rel=1e-5)
    assert abs(dt(other) / (t[i2] - t[i1]) - 1.0) > 1e-3
