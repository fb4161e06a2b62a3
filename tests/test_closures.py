"""Closure A and the solid EOS: thermodynamic consistency (DESIGN 1.2-1.3)."""
import numpy as np
import pytest

from meso_ddt.closures import ClosureA
from meso_ddt.eos import Murnaghan
from meso_ddt.params import Params

P = Params()
CL = ClosureA(P)


def test_K_is_fixed_by_the_papers_end_state():
    assert CL.beta_eq(0.9196) == pytest.approx(34.52e6, abs=0.01e6)


@pytest.mark.parametrize("phi,phi_tilde,rho_s", [(0.7, 0.69, 1903.0), (0.9, 0.875, 1903.0),
                                                 (0.85, 0.83, 1950.0)])
def test_eq6_dB_equals_beta_over_rho_dpsi(phi, phi_tilde, rho_s):
    h = 1e-7
    dB = (CL.B(phi + h, phi_tilde) - CL.B(phi - h, phi_tilde)) / (2 * h)
    assert dB == pytest.approx(CL.beta(phi, phi_tilde, rho_s) / (rho_s * phi), rel=1e-6)


def test_no_load_state_carries_no_stress():
    assert CL.beta(0.8, 0.8, 1903.0) == 0.0 and CL.B(0.8, 0.81) == 0.0
    assert CL.f(P.phi0) == P.phi0 and CL.beta_eq(P.phi0) == 0.0


def test_fprime_is_the_derivative_of_f_and_f_rises():
    phi = np.linspace(0.66, 0.99, 50)
    h = 1e-7
    np.testing.assert_allclose(CL.fprime(phi), (CL.f(phi + h) - CL.f(phi - h)) / (2 * h), rtol=1e-6)
    assert np.all(CL.fprime(phi) > 0)
    assert np.all(np.diff(CL.beta_eq(phi)) > 0)


def test_murnaghan_cold_energy_is_the_cold_work():
    m = Murnaghan(P)
    rho = np.linspace(1903.0, 2100.0, 30)
    h = 1e-4
    de = (m.e_cold(rho + h) - m.e_cold(rho - h)) / (2 * h)
    np.testing.assert_allclose(de, m.P_s(rho) / rho ** 2, rtol=1e-6)
    assert m.e_cold(1903.0) == 0.0 and m.P_s(1903.0) == 0.0
    assert float(m.c_s(1903.0)) == pytest.approx(2647, abs=5)      # DESIGN: ~2650 m/s
    np.testing.assert_allclose(m.rho_s(m.P_s(rho)), rho, rtol=1e-13)
