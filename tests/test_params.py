"""Parameters: defaults are the paper's Tables 1-2; every bad field is named."""
import math

import pytest

from meso_ddt import localization as loc
from meso_ddt.params import Params, ParameterError, parse_assignment


def test_defaults_are_the_papers_tables():
    p = Params()
    assert (p.E, p.Y, p.nu, p.rho_s0, p.c_v, p.k) == (24e9, 0.37e9, 0.2, 1903.0, 1500.0, 0.502)
    assert (p.z, p.q, p.T_a) == (5e19, 5.95e6, 2.65e4)
    assert (p.closure, p.solid, p.psi_star, p.q_beta, p.K_beta) == ("A", "incompressible", 0.03, 1.5, 1.835e7)
    assert math.isclose(Params(solid="murnaghan").K0, 24e9 / (3 * (1 - 0.4)), rel_tol=1e-15)


def test_derived_geometry_matches_paper_section_4_1():
    p = Params()
    assert loc.r_o(p) == pytest.approx(13.76e-6, abs=0.005e-6)      # Sec. 4.1
    assert loc.r_c0(p) == pytest.approx(0.930e-6, abs=0.0005e-6)    # Eq. 10
    # n_c = gamma n / 2 = phi / (4/3 pi r_o^3): all solid mass is in spheres
    phi = 0.92
    assert loc.site_density(phi, p) == pytest.approx(phi / (4 / 3 * math.pi * loc.r_o(p) ** 3), rel=1e-14)
    # paper Sec. 4.1: compacted n = 1.41e7 grains/cm^3, n_c = 8.46e7 sites/cm^3
    assert loc.grain_density(0.9196, p) * 1e-6 == pytest.approx(1.41e7, rel=5e-3)
    assert loc.site_density(0.9196, p) * 1e-6 == pytest.approx(8.46e7, rel=5e-3)


def test_every_violation_reported_at_once():
    with pytest.raises(ParameterError) as e:
        Params(phi0=1.2, gamma=0.5, R=-1.0)
    msgs = e.value.errors
    assert len(msgs) == 3
    assert any(m.startswith("phi0 = 1.2") and "(0, 1)" in m for m in msgs)
    assert any(m.startswith("gamma = 0.5") and "[1, 16]" in m for m in msgs)
    assert any(m.startswith("R = -1.0") for m in msgs)
    assert all("\n" not in m for m in msgs)


def test_wrong_types_and_choices():
    with pytest.raises(ParameterError, match="solid = 'steel'"):
        Params(solid="steel")
    with pytest.raises(ParameterError, match="is not a finite number"):
        Params(R="big")
    with pytest.raises(ParameterError, match="is not a finite number"):
        Params(T0=float("nan"))


def test_replace_rejects_unknown_names_with_a_hint():
    with pytest.raises(ParameterError, match="did you mean 'gamma'"):
        Params().replace(gama=3.0)
    m = Params(solid="murnaghan")
    assert m.replace(E=12e9).K0 == pytest.approx(12e9 / 1.8)          # derived default follows E
    assert m.replace(K0=1e10).replace(E=12e9).K0 == 1e10               # a given value stays
    with pytest.raises(ParameterError, match="unknown parameter 'K0'"):
        Params(K0=1e10)                                                # not a parameter of 'incompressible'
    b = Params().replace(closure="B")
    assert b.psi_star == 0.032995 and not hasattr(b, "q_beta")         # the new closure's defaults


def test_parse_assignment():
    assert parse_assignment("R=2.5e-6") == ("R", 2.5e-6)
    assert parse_assignment("solid=murnaghan") == ("solid", "murnaghan")
    with pytest.raises(ParameterError):
        parse_assignment("R")
    with pytest.raises(ParameterError, match="not a number"):
        parse_assignment("R=abc")
