"""Jump conditions of the steady wave (DESIGN 2, verification 1)."""
import numpy as np
import pytest

from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.steady import end_state
from helpers import CLOSURES, SOLIDS

SPEEDS = [5.0, 40.0, 85.6, 200.0, 400.0]


@pytest.mark.parametrize("closure", CLOSURES)
@pytest.mark.parametrize("solid", SOLIDS)
@pytest.mark.parametrize("u_p", SPEEDS)
def test_jump_conditions_exact(closure, solid, u_p):
    p = Params(closure=closure, solid=solid)
    es = end_state(u_p, p)
    rho0 = p.rho_s0 * p.phi0
    rho = es.rho_s_f * es.phi_f
    # mass: rho (D - u_p) = rho0 D
    assert rho * (es.D - u_p) == pytest.approx(rho0 * es.D, rel=1e-10)
    # momentum: P = phi P_s = rho0 D u_p
    assert es.phi_f * es.P_s_f == pytest.approx(rho0 * es.D * u_p, rel=1e-10)
    # compaction equilibrium: P_s = beta_eq(phi_f, rho_s)
    assert es.P_s_f == pytest.approx(Model(p).beta_eq(es.phi_f, es.rho_s_f), rel=1e-10)
    if Model(p).compressible:
        assert es.P_s_f == pytest.approx(float(Model(p).P_s(es.rho_s_f)), rel=1e-10)
    else:
        assert es.rho_s_f == p.rho_s0


def test_reference_end_states():
    es = end_state(85.6, Params())
    assert es.D == pytest.approx(297.50, abs=0.01)
    assert es.phi_f == pytest.approx(0.9196, abs=1e-4)
    assert es.P_s_f == pytest.approx(34.52e6, abs=0.01e6)
    m = end_state(85.6, Params(solid="murnaghan"))
    assert m.D == pytest.approx(295.955, abs=0.001)
    assert m.phi_f == pytest.approx(0.919196, abs=1e-6)
    assert m.P_s_f == pytest.approx(34.354e6, abs=0.001e6)


def test_wave_speed_rises_with_piston_speed():
    D = [end_state(u, Params()).D for u in SPEEDS]
    assert np.all(np.diff(D) > 0)


@pytest.mark.parametrize("u_p", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_speed_is_refused(u_p):
    from meso_ddt.params import ParameterError
    with pytest.raises(ParameterError, match="u_p"):
        end_state(u_p, Params())
