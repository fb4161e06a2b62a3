"""A closure defined only in the tests (tests/closure_tanh.py), registered
through the Python API, runs the steady threshold and a short coupled
transient with no edit to the package (issue 11)."""
import numpy as np
import pytest

import closure_tanh
from meso_ddt import plugin_checks, plugins
from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.steady import end_state, ignites, threshold
from meso_ddt.transient.config import config_from_dict
from helpers import sphere_energy_error


@pytest.fixture(scope="module")
def name():
    plugin = plugins.register_closure(closure_tanh)
    yield plugin.name
    plugins.unregister("closure", plugin.name)


def test_it_is_registered_and_meets_design(name):
    assert name in plugins.names("closure")
    assert plugin_checks.check_closure(plugins.get("closure", name)) == []
    p = Params(closure=name)
    assert p.b_tanh == closure_tanh.B_TANH
    # calibrated like the built-ins: the paper's compacted end state
    assert Model(p).beta_eq(0.9196) == pytest.approx(34.52e6, rel=1e-12)


def test_steady_threshold(name):
    p = Params(closure=name)
    es = end_state(85.6, p)
    assert es.P_s_f == pytest.approx(Model(p).beta_eq(es.phi_f), rel=1e-10)
    assert es.phi_f * es.P_s_f == pytest.approx(p.rho_s0 * p.phi0 * es.D * 85.6, rel=1e-10)
    r = threshold(p, N=50, tol=0.1, lo=40.0, hi=200.0)
    assert r.u_p_hi - r.u_p_lo <= 0.1
    assert not ignites(r.u_p_lo, p, N=50) and ignites(r.u_p_hi, p, N=50)
    # another crush curve, another threshold than closure A's
    assert abs(r.u_p_threshold - threshold(Params(), N=50, tol=0.1, lo=40.0, hi=200.0).u_p_threshold) > 0.2


def test_short_coupled_transient(name):
    """Impulsive start of a 2 mm bed, every cell's sphere on: the spheres
    hold the bulk thermal energy after every sphere step, and the bulk's
    compaction uses this closure (phi_tilde = f(phi) of the test closure)."""
    cfg = config_from_dict({"params": {"closure": name}, "piston": {"u_p": 85.6, "drive": "impulsive"},
                            "grid": {"length": 2e-3, "dx": 20e-6},
                            "spheres": {"N": 16, "substeps": 5, "stop": "never"},
                            "output": {"frame_every": 1e-6}})
    worst, b, s, e_th = sphere_energy_error(cfg, 3e-6)
    assert b.model.params.closure == name
    assert worst <= 1e-6, worst
    assert np.max(e_th) > 1000.0
    f = Model(Params(closure=name, solid="murnaghan")).f(b.phi)
    assert np.all(b.phi_tilde >= f - 1e-12)              # Eq. 3's equilibrium limit
    assert np.any(b.phi > 0.8)
