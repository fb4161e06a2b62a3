"""Transient spheres vs the steady solver (issue 4, DESIGN 4.5): with the
steady-history drive every cell's sphere sees the steady wave, so its peak
centre T_hat and final r_c are the steady solver's (Murnaghan EOS, same N
and parameters: 730.22 K, 2.5469 um)."""
import numpy as np
import pytest

from meso_ddt.params import Params
from helpers import simulate
from meso_ddt.transient.drives import steady_history
from meso_ddt.transient.spheres import CELL_TPEAK

P = Params(solid="murnaghan")
U_P = 85.6


@pytest.fixture(scope="module")
def steady_inert():
    from meso_ddt.steady import solve
    ds = solve(U_P, params=P, inert=True, N=100)
    return float(ds.T_hat_peak), float(ds.r_c.values[-1])


@pytest.fixture(scope="module")
def inert_runs():
    """12 mm bed, front to 9 mm (the cells 1-3 mm from the piston are then
    > 4 mm behind the front, past the wave's tail), N = 100."""
    tab = steady_history(U_P, P)
    out = {}
    for dx in (20e-6, 10e-6):
        cfg = {"piston": {"u_p": U_P, "drive": "steady-history"}, "grid": {"length": 12e-3, "dx": dx},
               "run": {"front_fraction": 0.75, "scheme": "explicit"},    # the implicit: below
               "spheres": {"N": 100, "inert": True, "substeps": 20},
               "output": {"frame_every": 1.0, "profiles": False}}
        _, s, b = simulate(cfg, keep_frames=False, drive_table=tab)
        x0 = (np.arange(b.V.size) + 0.5) * dx
        out[dx] = (s, b, x0)
    return out


@pytest.mark.slow
def test_steady_history_peak_T_hat_and_r_c(inert_runs, steady_inert):
    T_ref, rc_ref = steady_inert
    assert T_ref == pytest.approx(730.22, abs=0.01) and rc_ref == pytest.approx(2.5469e-6, rel=1e-4)
    err = {}
    for dx, (s, b, x0) in inert_runs.items():
        # every cell more than 1 mm from the piston that the wave's peak has
        # passed (1 mm behind the front)
        peaked = (x0 > 1e-3) & (b.x < s["x_front"] - 1e-3)
        assert peaked.sum() * dx > 4e-3
        pk = b.spheres.cells[peaked, CELL_TPEAK]
        err[dx] = np.max(np.abs(pk / T_ref - 1))
        # final r_c of the cells past the wave's tail (1-3 mm)
        done = (x0 > 1e-3) & (x0 < 3e-3)
        assert np.all(b.x[done] < s["x_front"] - 4e-3)
        rc = b.spheres.r_c(b)[done]
        assert np.max(np.abs(rc / rc_ref - 1)) <= 2e-4, (dx, rc.min(), rc.max())
    assert err[20e-6] <= 1e-3, err
    assert err[10e-6] <= 3e-4, err
    order = np.log2(err[20e-6] / err[10e-6])
    assert order >= 1.7, (err, order)


@pytest.mark.parametrize("dx,rate", [(20e-6, "single"), (20e-6, "multi")])
def test_implicit_scheme_peak_T_hat(steady_inert, dx, rate):
    """The implicit scheme (issue 13), one sphere step per accepted bulk
    step (``rate = "single"``) or each sphere at its own pace (``"multi"``,
    issue 22): peak centre T_hat of every cell beyond 1 mm that the wave's
    peak has passed within 0.02 % of the steady 730.22 K at dx = 20 um (the
    explicit scheme: 0.1 %); final r_c within 2e-4."""
    T_ref, rc_ref = steady_inert
    cfg = {"piston": {"u_p": U_P, "drive": "steady-history"}, "grid": {"length": 12e-3, "dx": dx},
           "run": {"front_fraction": 0.75, "scheme": "implicit"},
           "spheres": {"N": 100, "inert": True, "rate": rate},
           "output": {"frame_every": 1.0, "profiles": False}}
    _, s, b = simulate(cfg, keep_frames=False, drive_table=steady_history(U_P, P))
    x0 = (np.arange(b.V.size) + 0.5) * dx
    peaked = (x0 > 1e-3) & (b.x < s["x_front"] - 1e-3)
    assert peaked.sum() * dx > 4e-3
    pk = b.spheres.cells[peaked, CELL_TPEAK]
    assert np.max(np.abs(pk / T_ref - 1)) <= 2e-4, (pk.min(), pk.max())
    done = (x0 > 1e-3) & (x0 < 3e-3)
    rc = b.spheres.r_c(b)[done]
    assert np.max(np.abs(rc / rc_ref - 1)) <= 2e-4, (rc.min(), rc.max())
