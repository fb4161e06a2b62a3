"""Dense output of the implicit bulk scheme (issue 22 section 2,
meso_ddt.transient.implicit.dense): the interpolant reproduces the stages
and the rates, its local error is third order (measured), a frame inside a
step balances mass, momentum and energy to round-off, and the run's steps
do not depend on the frame cadence."""
import copy

import numpy as np
import pytest

from helpers import assert_conserved
from meso_ddt.tableau import TR_BDF2
from meso_ddt.transient import TubeRun
from meso_ddt.transient import state as st
from meso_ddt.transient.bulk import ROWS
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.implicit.dense import weights
from meso_ddt.transient.tuberun import initial_bulk

G, D, W = TR_BDF2.gamma, TR_BDF2.d, TR_BDF2.w


def _b(theta):
    b = np.empty(3)
    weights(theta, b)
    return b


def test_weights_are_the_stages_and_their_rates():
    """b(0) = 0, b(gamma) = (d, d, 0) (the stage), b(1) = (w, w, d) (the
    step); the derivative db/dtheta is (1, 0, 0), (0, 1, 0), (0, 0, 1)
    there (the rates F_0, F_1, F_2: C1 at the stage)."""
    assert np.array_equal(_b(0.0), [0.0, 0.0, 0.0])
    assert np.allclose(_b(G), [D, D, 0.0], rtol=0, atol=1e-15)
    assert np.allclose(_b(1.0), [W, W, D], rtol=0, atol=1e-15)
    e = 1e-6
    for th, rate in ((0.0, [1, 0, 0]), (G, [0, 1, 0]), (1.0, [0, 0, 1])):
        lo, hi = max(th - e, 0.0), min(th + e, 1.0)
        assert np.allclose((_b(hi) - _b(lo)) / (hi - lo), rate, atol=1e-5), th


def _trbdf2_step(y, t, h, lam, g):
    """One TR-BDF2 step of y' = lam y + g(t) (scalar, exact stage solves);
    returns the rates (F_0, F_1, F_2) and y^{n+1}."""
    F0 = lam * y + g(t)
    Y1 = (y + D * h * (F0 + g(t + G * h))) / (1.0 - D * h * lam)
    F1 = lam * Y1 + g(t + G * h)
    y1 = (y + h * W * (F0 + F1) + D * h * g(t + h)) / (1.0 - D * h * lam)
    return (F0, F1, lam * y1 + g(t + h)), y1


def test_interpolant_local_error_is_third_order():
    """y' = -50 y + 50 cos(3 t) + sin(t) from the exact y(0): the largest
    error of the dense output over one step (at theta = 0.1 .. 0.9)
    against the exact solution falls as h^3 (the stages' local order; a
    linear interpolant gives h^2; 50 h <= 0.2, the asymptotic range).
    Measured order >= 2.8."""
    lam = -50.0

    def g(t):
        return 50.0 * np.cos(3.0 * t) + np.sin(t)

    # exact solution with y(0) = 0 (variation of constants, by quadrature)
    from scipy.integrate import solve_ivp
    ref = solve_ivp(lambda t, y: lam * y + g(t), (0.0, 0.1), [0.0], rtol=1e-13, atol=1e-15, dense_output=True)
    errs = []
    hs = [0.004, 0.002, 0.001, 0.0005]
    for h in hs:
        F, _ = _trbdf2_step(0.0, 0.0, h, lam, g)
        e = 0.0
        for th in np.linspace(0.1, 0.9, 9):
            b = _b(th)
            e = max(e, abs(h * np.dot(b, F) - ref.sol(th * h)[0]))
        errs.append(e)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert orders.min() >= 2.8, (errs, orders)


def _bulk(equilibrium=True):
    """The ramp bulk case (2 mm, 100 cells, 2 us ramp), equilibrium
    phi_tilde or finite mu_tilde."""
    return initial_bulk(config_from_dict(
        {"params": {"solid": "murnaghan", **({} if equilibrium else {"mu_tilde": 1e-8})},
         "piston": {"u_p": 85.6, "drive": "ramp", "t_ramp": 2e-6}, "grid": {"length": 2e-3, "dx": 20e-6},
         "run": {"scheme": "implicit", "equilibrium_phi_tilde": equilibrium}, "spheres": {"enabled": False}}))


@pytest.mark.parametrize("equilibrium", [True, False])
def test_frame_inside_a_step_conserves(equilibrium):
    """A state from the dense output inside a large step (ramp drive, 1.5
    us): the cells' volume is the faces' span, momentum = piston impulse -
    wall impulse and energy = piston work up to its time (the interpolated
    boundary fluxes) to 1e-12; e_th = e_diss + e_num per cell; and it is
    close to a run whose step lands on that time (the interpolation error
    against a step's change)."""
    b = _bulk(equilibrium)
    vol0 = b.x_f[-1] - b.x_f[0]
    while b.t < 1.5e-6:
        b.advance(1.0, 1)
    t0, t1 = b.t0, b.t
    assert t1 - t0 > 5e-9
    q1, xf1 = b.q.copy(), b.x_f.copy()
    for th in (0.3, G, 0.8):
        tm = t0 + th * (t1 - t0)
        s = b.at(tm)
        assert np.array_equal(b.q, q1) and np.array_equal(b.x_f, xf1)      # the bulk itself untouched
        assert s.t == tm
        assert_conserved(s, vol0)
        e_th = s.thermal_energy()
        assert np.max(np.abs(e_th - s.e_diss - s.e_num)) <= 1e-9 * np.max(s.e_diss)
        assert np.all(s.e_diss >= b.q0[st.E_DISS, : b.n])      # dissipation is never undone
        # a run that lands on tm
        c = _bulk(equilibrium)
        while c.t < t0:
            c.advance(t0, 1)
        assert c.t == t0
        c.advance(tm, 1)
        for k in ("u", "phi", "phi_tilde", "e_diss", "sigma"):
            step = np.max(np.abs(getattr(b, k) - b.q0[ROWS[k], : b.n]))
            assert np.max(np.abs(getattr(s, k) - getattr(c, k))) <= 0.05 * step, k
    assert b.at(t1).t == t1 and np.array_equal(b.at(t1).u, b.u)


CASE = {"params": {"phi0": 0.655}, "piston": {"u_p": 85.6, "drive": "impulsive"},
        "grid": {"length": 1.0e-3, "dx": 2.0e-5}, "run": {"t_end": 1.5e-6, "scheme": "implicit"},
        "spheres": {"enabled": True, "N": 20, "substeps": 5, "stop": "never"},
        "output": {"frame_every": 0.5e-6}}


def test_steps_do_not_depend_on_the_frame_cadence():
    """The reactive coupled case with frames every 0.5 us, every 0.05 us
    and one frame at the end: the same steps, the same end state bit for
    bit; the 0.5 us frames of the fine cadence are those of the coarse one
    exactly (one interpolant); frames lie on the cadence's times."""
    runs = {}
    for fe in (0.5e-6, 0.05e-6, 1.0):
        d = copy.deepcopy(CASE)
        d["output"]["frame_every"] = fe
        r = TubeRun(d)
        runs[fe] = (r, r.run())
    steps = {fe: r.summary["steps"] for fe, (r, _) in runs.items()}
    assert len(set(steps.values())) == 1, steps
    coarse, fine, none = (runs[fe][1] for fe in (0.5e-6, 0.05e-6, 1.0))
    assert coarse.sizes["t_frame"] == 4 and fine.sizes["t_frame"] == 31 and none.sizes["t_frame"] == 2
    assert np.allclose(fine["t_frame"][1:-1], 0.05e-6 * np.arange(1, 30), rtol=1e-12, atol=0)
    for v in ("u", "phi", "T", "e_diss", "T_hat_max", "r_c"):
        assert np.array_equal(coarse[v].values[-1], none[v].values[-1]), v
        sel = fine[v].sel(t_frame=coarse["t_frame"].values, method="nearest")
        assert np.array_equal(sel.values, coarse[v].values), v


def test_sphere_fields_inside_a_step():
    """Linear in time between the step's ends, except a sphere that
    ignited in the step (its start's state before t_ign, its end's from
    t_ign on); sphere_state is the start's until then, r_c and S_hat the
    end's; the profiles are weighed per cell."""
    from meso_ddt.transient.fields import blend_sphere_fields, sphere_weights
    from meso_ddt.transient.spheres import SPHERE_ACTIVE, SPHERE_IGNITED
    f0 = {"T": np.array([300.0, 310.0, 320.0]), "sphere_state": np.full(3, float(SPHERE_ACTIVE)),
          "r_c": np.zeros(3), "S_hat": np.zeros(3), "T_hat": np.full((3, 2), 400.0)}
    f1 = {"T": np.array([302.0, 330.0, 340.0]), "r_c": np.ones(3), "S_hat": np.ones(3),
          "sphere_state": np.array([SPHERE_ACTIVE, SPHERE_IGNITED, SPHERE_IGNITED], dtype=float),
          "T_hat": np.full((3, 2), 1600.0)}
    t_ign = np.array([np.nan, 1.2e-6, 1.8e-6])
    w = sphere_weights(1.5e-6, 1.0e-6, 2.0e-6, f0, f1, t_ign)
    assert np.allclose(w, [0.5, 1.0, 0.0], rtol=1e-12, atol=0)
    f = blend_sphere_fields(f0, f1, w)
    assert np.allclose(f["T"], [301.0, 330.0, 320.0], rtol=1e-14, atol=0)
    assert np.array_equal(f["sphere_state"], [SPHERE_ACTIVE, SPHERE_IGNITED, SPHERE_ACTIVE])
    assert np.array_equal(f["r_c"], np.ones(3)) and np.array_equal(f["S_hat"], np.ones(3))
    assert np.allclose(f["T_hat"][:, 0], [1000.0, 1600.0, 400.0], rtol=1e-14, atol=0)
