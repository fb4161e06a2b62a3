"""Transient solver: conservation with the piston's impulse and work, the
energy bookkeeping of the source step (Eq. 5) and of the hydro step, and
the source-step kernel against the closure and EOS functions."""
import numpy as np
import pytest

from meso_ddt.model import Model
from meso_ddt.params import Params
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.relaxation import eval_eq, relax_cell
from meso_ddt.transient.state import make_settings
from meso_ddt.transient.tuberun import initial_bulk
from helpers import CLOSURES, COMPRESSIBLE_SOLIDS, assert_conserved

REGISTRY = [(c, so) for c in CLOSURES for so in COMPRESSIBLE_SOLIDS]

P = Params(solid="murnaghan")
MODEL = Model(P)
M = MODEL.m


def _bulk(drive, order=2, equilibrium=True, length=2e-3, dx=10e-6):
    cfg = config_from_dict({"piston": {"u_p": 85.6, "drive": drive}, "grid": {"length": length, "dx": dx},
                            "run": {"order": order, "equilibrium_phi_tilde": equilibrium,
                                    "scheme": "explicit"}})     # the implicit one: test_implicit.py
    return initial_bulk(cfg)


@pytest.mark.parametrize("drive,order,equilibrium", [("impulsive", 2, True), ("ramp", 2, False),
                                                     ("ramp", 1, True)])
def test_conservation_with_piston(drive, order, equilibrium):
    """Mass exact; momentum change = piston impulse - wall impulse; total
    energy change = piston work (the wall does none) -- to 1e-12 relative.
    The elastic precursor reaches the wall, so the wall term is exercised."""
    b = _bulk(drive, order, equilibrium)
    m0 = b.V.size * b.dm
    vol0 = b.x_f[-1] - b.x_f[0]
    b.advance(4e-6)
    assert b.acc[2] > 0.0                                   # the wall was loaded
    assert b.V.size * b.dm == m0
    assert_conserved(b, vol0)
    # thermal energy = Eq. 5 dissipation + numerical dissipation, cell by cell
    e_th = b.E - 0.5 * b.u ** 2 - b.e_cold() - MODEL.B(b.phi, b.phi_tilde)
    assert np.max(np.abs(e_th - b.e_diss - b.e_num)) <= 1e-9 * np.max(b.e_diss)
    # the Eq. 5 terms are both >= 0 in every cell
    assert np.all(b.e_diss >= -1e-9)
    assert np.all((b.phi > 0) & (b.phi < 1))


def test_numerical_dissipation_small_in_second_order():
    """DESIGN 3: the hydro step's thermal energy is ~1e-5 of the physical
    dissipation with MUSCL and ~1 % with first order (ramp start, cells
    away from the piston face)."""
    res = {}
    for order in (1, 2):
        b = _bulk("ramp", order, length=3e-3)
        b.advance(8e-6)
        sel = (b.x > b.x_f[0] + 0.3e-3) & (b.e_diss > 0.5 * b.e_diss.max())
        res[order] = np.abs(b.e_num[sel]).sum() / b.e_diss[sel].sum()
    assert res[2] < 1e-4
    assert res[1] > 10 * res[2]


@pytest.mark.parametrize("closure,solid", REGISTRY)
def test_source_rate_is_eq2_and_its_derivative(closure, solid):
    """The source step's rate at fixed V is Eq. 2 with phi_tilde =
    max(phi_tilde_n, f(phi)) (Eq. 3's equilibrium limit), from the closure
    and solid as the orchestration code sees them, and its derivative
    matches a finite difference."""
    P = Params(closure=closure, solid=solid)
    MODEL = Model(P)
    M = MODEL.m
    rng = np.random.default_rng(1)
    for _ in range(200):
        phi = rng.uniform(0.66, 0.95)
        V = 1.0 / (phi * P.rho_s0 * rng.uniform(0.995, 1.01))
        ptn = float(MODEL.f(phi)) - rng.choice([0.0, 1e-3, -1e-3])
        G, dG = eval_eq(phi, V, ptn, M, P.mu_c)
        rho_s = 1 / (phi * V)
        pt = max(ptn, float(MODEL.f(phi)))
        G3 = phi * (1 - phi) / P.mu_c * (MODEL.P_s(rho_s) - MODEL.beta(phi, pt, rho_s))
        assert np.isclose(G, G3, rtol=1e-8, atol=1e-6 * abs(dG))
        if abs(ptn - float(MODEL.f(phi))) < 1e-6:
            continue          # phi_tilde = f(phi): the Eq. 3 switch, a kink in G
        h = 1e-7
        fd = (eval_eq(phi + h, V, ptn, M, P.mu_c)[0] - eval_eq(phi - h, V, ptn, M, P.mu_c)[0]) / (2 * h)
        assert np.isclose(dG, fd, rtol=1e-4)


@pytest.mark.parametrize("closure,solid", REGISTRY)
@pytest.mark.parametrize("equilibrium", [True, False])
def test_source_step_energy_and_order(closure, solid, equilibrium):
    """At fixed V and e the source step's dissipation is -(d e_cold + d B),
    equal to the quadrature of Eq. 5 along a fine path; SDIRK2 is second
    order; a cell at rest is left unchanged."""
    P = Params(closure=closure, solid=solid)
    MODEL = Model(P)
    M = MODEL.m
    phi, V = 0.75, 1.0 / (0.75 * P.rho_s0 * 1.004)
    pt = float(MODEL.f(phi))
    # cell at rest (bracket inclusive): nothing happens, no iterations
    r = relax_cell(1 / (P.phi0 * P.rho_s0), P.phi0, P.phi0, 1e-9, M,
                   make_settings(1.0, P.mu_c, P.mu_tilde, equilibrium=equilibrium))
    assert r[0] == P.phi0 and r[1] == P.phi0 and r[2] == 0.0 and r[3] == 0 and r[4]
    T = 2e-8
    mu_t = 1e-9
    s = make_settings(1.0, P.mu_c, mu_t, equilibrium=equilibrium)

    def integrate(n):
        p, q, d = phi, pt, 0.0
        its = 0
        for _ in range(n):
            p, q, dd, it, ok = relax_cell(V, p, q, T / n, M, s)
            assert ok
            its = max(its, it)
            d += dd
        return p, q, d, its

    res = [integrate(n) for n in (4, 8, 16, 32)]
    err = [abs(res[k][0] - res[-1][0]) for k in range(3)]
    assert np.log2(err[1] / err[2]) >= 1.8
    assert max(r[3] for r in res) <= 6      # <= 3 Newton iterations per stage
    p1, q1, d1, _ = res[-1]
    e0 = MODEL.e_cold(1 / (phi * V)) + MODEL.B(phi, pt)
    e1 = MODEL.e_cold(1 / (p1 * V)) + MODEL.B(p1, q1)
    assert np.isclose(d1, e0 - e1, rtol=1e-10)
    # quadrature of Eq. 5 along a fine path of the same step
    n = 2000
    p, q = phi, pt
    quad = 0.0
    for _ in range(n):
        p2, q2, _, _, _ = relax_cell(V, p, q, T / n, M, s)
        pm, qm = 0.5 * (p + p2), 0.5 * (q + q2)
        rs = 1 / (pm * V)
        Ps = MODEL.P_s(rs)
        beta = MODEL.beta(pm, qm, rs)
        quad += ((Ps - beta) * (p2 - p) + beta * (q2 - q)) * V
        p, q = p2, q2
    assert np.isclose(quad, d1, rtol=1e-4)
    assert quad > 0.0
