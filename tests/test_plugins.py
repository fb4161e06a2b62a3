"""Closures and solids are plug-ins: every registered one passes the same
checks (DESIGN 1.2-1.3), parametrized over the registry; a plug-in that
breaks a constraint is refused at registration."""
import types

import numpy as np
import pytest

from meso_ddt import plugin_checks, plugins
from meso_ddt._numba import njit
from meso_ddt.model import Model
from meso_ddt.params import ParameterError, Params

CLOSURES = plugins.names("closure")
SOLIDS = plugins.names("solid")


@pytest.mark.parametrize("name", CLOSURES)
def test_closure_meets_design_constraints(name):
    assert plugin_checks.check_closure(plugins.get("closure", name)) == []


@pytest.mark.parametrize("name", SOLIDS)
def test_solid_meets_cold_curve_constraints(name):
    assert plugin_checks.check_solid(plugins.get("solid", name)) == []


@pytest.mark.parametrize("name", CLOSURES)
def test_K_is_fixed_by_the_papers_end_state(name):
    """Every built-in closure is calibrated to beta_eq(0.9196) = 34.52 MPa."""
    assert Model(Params(closure=name)).beta_eq(0.9196) == pytest.approx(34.52e6, abs=0.01e6)


@pytest.mark.parametrize("name", CLOSURES)
@pytest.mark.parametrize("phi,phi_tilde,rho_s", [(0.7, 0.69, 1903.0), (0.9, 0.875, 1903.0),
                                                 (0.85, 0.83, 1950.0)])
def test_eq6_dB_equals_beta_over_rho_dpsi(name, phi, phi_tilde, rho_s):
    cl = Model(Params(closure=name))
    h = 1e-7
    dB = (cl.B(phi + h, phi_tilde) - cl.B(phi - h, phi_tilde)) / (2 * h)
    assert dB == pytest.approx(cl.beta(phi, phi_tilde, rho_s) / (rho_s * phi), rel=1e-6)


@pytest.mark.parametrize("name", CLOSURES)
def test_no_load_state_carries_no_stress(name):
    p = Params(closure=name)
    cl = Model(p)
    assert cl.beta(0.8, 0.8, 1903.0) == 0.0 and cl.B(0.8, 0.81) == 0.0
    assert cl.f(p.phi0) == p.phi0 and cl.beta_eq(p.phi0) == 0.0


@pytest.mark.parametrize("name", CLOSURES)
def test_fprime_is_the_derivative_of_f_and_f_rises(name):
    cl = Model(Params(closure=name))
    phi = np.linspace(0.66, 0.99, 50)
    h = 1e-7
    np.testing.assert_allclose(cl.fprime(phi), (cl.f(phi + h) - cl.f(phi - h)) / (2 * h), rtol=1e-6)
    assert np.all(cl.fprime(phi) > 0)
    assert np.all(np.diff(cl.beta_eq(phi)) > 0)


def test_murnaghan_cold_energy_is_the_cold_work():
    p = Params(solid="murnaghan")
    m = Model(p)
    rho = np.linspace(1903.0, 2100.0, 30)
    h = 1e-4
    de = (m.e_cold(rho + h) - m.e_cold(rho - h)) / (2 * h)
    np.testing.assert_allclose(de, m.P_s(rho) / rho ** 2, rtol=1e-6)
    assert m.e_cold(1903.0) == 0.0 and m.P_s(1903.0) == 0.0
    assert float(m.c_s(1903.0)) == pytest.approx(2647, abs=5)      # DESIGN: ~2650 m/s
    assert p.K0 == pytest.approx(24e9 / (3 * (1 - 0.4)), rel=1e-15)


# ----------------------------------------------------------------------
def _closure_module(name, psi_eq_fn, **extra):
    """A closure module built in memory (closure A's energy, another crush curve)."""
    from meso_ddt.closures import lockup
    mod = types.ModuleType(f"test_closure_{name}")
    mod.NAME = name
    mod.PARAMETERS = {}
    mod.vector = lambda p: (0.03, 1.835e7, p.rho_s0, p.phi0)
    mod.psi_eq = psi_eq_fn
    mod.B, mod.dB, mod.psi_max = lockup.B, lockup.dB, lockup.psi_max
    for k, v in extra.items():
        setattr(mod, k, v)
    return mod


@njit
def _psi_decreasing(phi, cp):
    x = max(phi - cp[3], 0.0) / (1.0 - cp[3])
    return 0.06 * x, 0.06 / (1.0 - cp[3])          # reaches lock-up: f' fine, psi_eq > psi_star


@njit
def _psi_not_at_rest(phi, cp):
    return 0.001 + 0.01 * (phi - cp[3]), 0.01        # f(phi0) != phi0


def test_a_closure_breaking_design_is_refused():
    with pytest.raises(ParameterError) as e:
        plugins.register_closure(_closure_module("bad1", _psi_decreasing))
    assert any("lock-up" in m for m in e.value.errors)
    with pytest.raises(ParameterError) as e:
        plugins.register_closure(_closure_module("bad2", _psi_not_at_rest))
    assert any("f(phi0)" in m for m in e.value.errors)
    assert "bad1" not in plugins.names("closure") and "bad2" not in plugins.names("closure")


def test_a_closure_whose_parameter_names_a_params_field_is_refused():
    """Its parameter would shadow a core field (the check of
    meso_ddt.plugin_checks, which the package installs in the registry)."""
    from meso_ddt.closures import a as closure_a
    from meso_ddt.spec import Spec
    mod = _closure_module("clash", closure_a.psi_eq, PARAMETERS={"phi0": Spec("1", "a clash", 0.0, default=0.5)})
    with pytest.raises(ParameterError, match=r"parameter names \['phi0'\] are Params fields already"):
        plugins.register_closure(mod)
    assert "clash" not in plugins.names("closure")


def test_a_module_missing_the_protocol_is_refused():
    mod = types.ModuleType("empty")
    mod.NAME = "empty"
    with pytest.raises(ParameterError) as e:
        plugins.register_closure(mod)
    assert sum("is missing" in m for m in e.value.errors) == 5     # 4 functions and vector()


def test_unknown_names_are_refused_with_the_registered_ones():
    with pytest.raises(ParameterError, match="'A', 'B'"):
        Params(closure="C")
    with pytest.raises(ParameterError, match="did you mean 'psi_star'"):
        Params(psi_sta=0.03)
