"""Multirate spheres, meso_ddt.transient.multirate (issue 22, section 3):
a sphere stepping over several bulk steps receives their deposit exactly
(the summed Eq. 5 dissipation, sigma at the ends, the intermediate stage
from the bulk's quadratic), holds the energy identity sphere = bulk to
round-off at its own time and, after a sync, in every cell; with one bulk
step per sphere step it is the single-rate scheme bit for bit; it takes
fewer node-updates than single rate for the same ignition."""
import numpy as np
import pytest

from helpers import simulate
from meso_ddt.spec import ParameterError
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.multirate import MR_TS, _gather
from meso_ddt.transient.spheres import CELL_ENUM, N_SG, SG_DE, SG_DE1, SG_SIG0, SG_SIG1, SG_SIG2, SPHERE_IGNITED
from meso_ddt.transient.tuberun import initial_bulk, make_spheres
from meso_ddt.sphere.deposit import GAMMA


def _cfg(rate="multi", lag=64, drive="impulsive", t_end=None, **kw):
    return config_from_dict({"piston": {"u_p": 85.6, "drive": drive}, "grid": {"length": 2e-3, "dx": 20e-6},
                             "run": {"scheme": "implicit", **({} if t_end is None else {"t_end": t_end})},
                             "spheres": {"N": 24, "rate": rate, "rate_max_lag": lag, **kw},
                             "output": {"frame_every": 1e-6, "profiles": False}})


def _advance(cfg, t_end, check=None):
    b = initial_bulk(cfg)
    s = make_spheres(cfg)
    e_th = np.zeros(cfg.n_cells)
    while b.t < t_end:
        rec = b.step(t_end)
        if rec is not None:
            s.advance(rec)
            if check is not None:
                b.thermal_energy(e_th)
                check(b, s, e_th)
    return b, s


def test_gather_combines_records_exactly():
    """Three bulk records of a history whose cumulative dissipation and
    sigma are one quadratic in time: the combined record holds their sum,
    sigma at the ends and both at t0 + GAMMA H exactly (the bulk's
    quadratic on the record holding that time)."""
    E = lambda t: 3.0 * t + 5.0 * t * t            # cumulative dissipation (J/kg)
    S = lambda t: 0.01 + 0.2 * t + 0.3 * t * t      # sigma
    times = [(0.0, 0.3), (0.3, 0.5), (0.5, 1.1)]
    K = 8
    ring = np.zeros((K, N_SG, 1))
    rt = np.zeros((K, 2))
    first = 5                                       # record numbers 5, 6, 7 (wrapping the ring)
    for r, (a, b) in enumerate(times, start=first):
        j = r % K
        tg = a + GAMMA * (b - a)
        ring[j, SG_DE, 0] = E(b) - E(a)
        ring[j, SG_DE1, 0] = E(tg) - E(a)
        ring[j, SG_SIG0, 0], ring[j, SG_SIG1, 0], ring[j, SG_SIG2, 0] = S(a), S(tg), S(b)
        rt[j] = a, b
    stage = np.zeros((N_SG, 1))
    t0, H = _gather(0, first, first + 2, ring, rt, stage)
    assert (t0, H) == (0.0, 1.1)
    tg = GAMMA * 1.1
    assert stage[SG_DE, 0] == pytest.approx(E(1.1), rel=1e-14)
    assert stage[SG_DE1, 0] == pytest.approx(E(tg), rel=1e-14)
    assert (stage[SG_SIG0, 0], stage[SG_SIG2, 0]) == (S(0.0), S(1.1))
    assert stage[SG_SIG1, 0] == pytest.approx(S(tg), rel=1e-14)


def test_one_bulk_step_per_sphere_step_is_single_rate_bit_for_bit():
    """rate_max_lag = 1: every sphere steps with every bulk step, the
    single-rate scheme bit for bit (impulsive start: the face ignites)."""
    b1, s1 = _advance(_cfg("single"), 2e-6)
    b2, s2 = _advance(_cfg("multi", lag=1), 2e-6)
    assert np.any(s1.state == SPHERE_IGNITED)
    assert np.array_equal(s1.T, s2.T) and np.array_equal(s1.lam, s2.lam)
    assert np.array_equal(s1.cells, s2.cells, equal_nan=True)     # (t_ign is NaN before ignition)
    assert s1.node_updates == s2.node_updates


def test_energy_identity_with_multirate():
    """The sphere energy c_v (T_avg - T0) - q lam_avg equals the bulk
    thermal energy e - e_cold - B to round-off in every cell whose sphere
    is at the bulk's time, after every bulk step, and in every cell after a
    sync; the uniform deposit is the bulk's numerical dissipation. Some
    spheres do lag (the test would pass trivially otherwise)."""
    worst = [0.0]
    lagged = [0]

    def check(b, s, e_th):
        now = s.mr[:, MR_TS] == b.t
        lagged[0] = max(lagged[0], int(np.count_nonzero(~now)))
        worst[0] = max(worst[0], float(np.max(np.abs(s.sphere_energy() - e_th)[now])))

    b, s = _advance(_cfg(drive="ramp"), 4e-6, check)
    assert worst[0] <= 1e-6, worst[0]
    assert lagged[0] > 10, lagged[0]
    s.sync()
    e_th = b.thermal_energy()
    assert np.max(e_th) > 1000.0
    assert np.max(np.abs(s.sphere_energy() - e_th)) <= 1e-6
    assert np.max(np.abs(s.cells[:, CELL_ENUM] - b.e_num)) <= 1e-6
    assert np.all(s.mr[:, MR_TS] == b.t)


def test_fewer_node_updates_same_ignition():
    """An impulsive start (the face ignites) run on to 5 us, the wave
    leaving quiet spheres behind: multirate spheres record the same first
    ignition (cell; time to 0.1 %) with fewer node-updates."""
    out = {}
    for rate in ("single", "multi"):
        _, s, _ = simulate(_cfg(rate, t_end=5e-6, stop="never", x_face=0.0), keep_frames=False)
        out[rate] = s
    a, m = out["single"], out["multi"]
    assert a["ignited"] >= 1 and m["ignited"] >= 1
    assert m["first_ignition_cell"] == a["first_ignition_cell"]
    assert m["first_ignition_time"] == pytest.approx(a["first_ignition_time"], rel=1e-3)
    # (a small bed, mostly busy: the saving is small here, 2.2x on the reference run)
    assert m["sphere_node_updates"] < a["sphere_node_updates"], (m["sphere_node_updates"],
                                                                a["sphere_node_updates"])


@pytest.mark.parametrize("key,value,words", [("rate", "fast", "one of 'single', 'multi'"),
                                              ("rate_rtol", 0.5, "rate_rtol"),
                                              ("rate_atol", -1.0, "rate_atol"),
                                              ("rate_max_lag", 0, "rate_max_lag")])
def test_bad_rate_settings_are_refused(key, value, words):
    with pytest.raises(ParameterError) as e:
        _cfg(**{key: value}) if key != "rate" else _cfg(rate=value)
    assert words in str(e.value) and repr(value) in str(e.value)
