"""Piston drives that separate speed from acceleration (issue 10 §4): the
ramp set by its acceleration (``accel``, t_ramp = u_p/accel) and a
measured history from a CSV (``drive = "table"``, linear interpolation)."""
import os

import numpy as np
import pytest

from meso_ddt.params import ParameterError
from meso_ddt.transient import load_config
from meso_ddt.transient.boundaries import piston_velocity
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.drives import DRIVES, full_speed_time, read_table
from meso_ddt.transient import state as st
from meso_ddt.transient.state import N_S, S_DRIVE, S_T_RAMP, S_U_P
from meso_ddt.transient.tuberun import TubeRun

U_P, T_RAMP = 85.6, 2e-6
EPS = np.finfo(float).eps


def small(piston):
    """A bulk-only 2 mm bed, dx = 20 um, 3 us (past the 2 us ramp)."""
    return {"piston": piston, "grid": {"length": 2e-3, "dx": 2e-5},
            "run": {"t_end": 3e-6, "front_fraction": 1.0, "scheme": "explicit"}, "spheres": {"enabled": False},
            "output": {"frame_every": 1e-6}}


def run_bulk(cfg):
    r = TubeRun(cfg, keep_frames=False)
    r.run()
    return r


def ramp_csv(path, n=41):
    """The ramp's own samples: n rows over [0, t_ramp], then one at full speed."""
    t = np.append(np.linspace(0.0, T_RAMP, n), 2 * T_RAMP)
    u = np.append(U_P * t[:-1] / T_RAMP, U_P)
    path.write_text("time_s, speed_m_per_s   # piston\n" + "".join(f"{float(a)!r}, {float(b)!r}\n" for a, b in zip(t, u)))
    return t, u


def settings(drive, u_p=U_P, t_ramp=T_RAMP):
    s = np.zeros(N_S)
    s[S_DRIVE], s[S_U_P], s[S_T_RAMP] = DRIVES[drive], u_p, t_ramp
    return s


def test_table_drive_reproduces_the_ramp(tmp_path):
    csv = tmp_path / "ramp.csv"
    t, u = ramp_csv(csv)
    # the kernel: a linear ramp interpolated linearly between its own nodes is the
    # ramp, up to the round-off of the two formulas (a few ulp of u_p)
    tab = np.vstack(read_table(csv))
    assert np.array_equal(tab, np.vstack([t, u]))
    for tt in np.linspace(-1e-7, 3 * T_RAMP, 2001):
        a, b = piston_velocity(tt, settings("table"), tab), piston_velocity(tt, settings("ramp"), tab)
        assert abs(a - b) <= 4 * EPS * U_P, (tt, a, b)
    # the run: same bulk state to round-off (the step sizes follow the state, so an ulp in
    # the piston speed stays an ulp-sized difference)
    ramp = run_bulk(config_from_dict(small({"u_p": U_P, "drive": "ramp", "t_ramp": T_RAMP})))
    cfg = config_from_dict(small({"drive": "table", "table": str(csv)}))
    assert cfg.u_p == U_P and cfg.table == str(csv)           # u_p: the table's last speed
    table = run_bulk(cfg)
    assert table.bulk.steps == ramp.bulk.steps and table.bulk.t == pytest.approx(ramp.bulk.t, rel=1e-12)
    n = ramp.cfg.n_cells
    q_t, q_r = table.bulk.q[:, :n], ramp.bulk.q[:, :n]
    for row in (st.V, st.U, st.E, st.PHI, st.PHI_TILDE, st.SIGMA, st.E_DISS):
        np.testing.assert_allclose(q_t[row], q_r[row], rtol=1e-12, atol=1e-12 * np.abs(q_r[row]).max(),
                                   err_msg=str(row))
    # the hydro step's thermal-energy account and the last step's dissipation are small
    # differences of energies of the size of E (cancellation): round-off of E there
    e_scale = np.abs(q_r[st.E]).max()
    for row in (st.E_NUM, st.DE_STEP):
        np.testing.assert_allclose(q_t[row], q_r[row], rtol=0, atol=1e-12 * e_scale, err_msg=str(row))
    np.testing.assert_allclose(table.bulk.x_f, ramp.bulk.x_f, rtol=0, atol=1e-12 * ramp.cfg.length)
    assert np.abs(ramp.bulk.q[1, :n]).max() > 0.5 * U_P                # the wave is in the bed
    # full speed from the end of the ramp in both
    assert full_speed_time("table", 0.0, table.bulk.piston_table) == T_RAMP == full_speed_time("ramp", T_RAMP)
    assert table.summary["wave_formed"] == ramp.summary["wave_formed"]


def test_accel_sets_the_ramp_time():
    cfg = config_from_dict(small({"u_p": U_P, "drive": "ramp", "accel": U_P / T_RAMP}))
    assert cfg.t_ramp == U_P / (U_P / T_RAMP)                      # t_ramp = u_p/accel
    assert abs(cfg.t_ramp - T_RAMP) <= EPS * T_RAMP
    assert "t_ramp" not in cfg.data["piston"] and cfg.data["piston"]["accel"] == U_P / T_RAMP
    ref = config_from_dict(small({"u_p": U_P, "drive": "ramp", "t_ramp": cfg.t_ramp}))
    a, b = run_bulk(cfg), run_bulk(ref)
    assert np.array_equal(a.bulk.q, b.bulk.q) and np.array_equal(a.bulk.x_f, b.bulk.x_f)
    # the acceleration stays fixed when the speed changes
    fast = config_from_dict(cfg.data, ["piston.u_p=120.0"])
    assert fast.t_ramp == 120.0 / (U_P / T_RAMP)
    assert piston_velocity(0.5e-6, settings("ramp", 120.0, fast.t_ramp), np.zeros((2, 2))) == \
        pytest.approx(U_P / T_RAMP * 0.5e-6, rel=1e-14)


def test_table_interpolates_linearly_and_holds_its_ends(tmp_path):
    csv = tmp_path / "h.csv"
    csv.write_text("# measured\n\n1e-6, 10\n2e-6, 30\n4e-6, 30  # steady\n6e-6, 30\n")
    tab = np.vstack(read_table(csv))
    s = settings("table", 30.0)
    assert piston_velocity(0.0, s, tab) == 10.0                       # first speed before the first time
    assert piston_velocity(1.5e-6, s, tab) == 20.0
    assert piston_velocity(1.25e-6, s, tab) == pytest.approx(15.0, rel=4 * EPS)
    assert piston_velocity(9e-6, s, tab) == 30.0
    assert full_speed_time("table", 0.0, tab) == 2e-6                # from 2 us on every row is 30 m/s


@pytest.mark.parametrize("text, line, words", [
    ("t, u\n0, 0\n2e-6, 5\n1e-6, 6\n", 4, "time 1e-06 is not after the previous, 2e-06"),
    ("0, 0\n1e-6, -3\n", 2, "speed -3.0 is out of range"),
    ("0, 0\n1e-6, 5\n# ok\nabc, 5\n", 4, "'abc, 5' is not a pair of numbers"),
    ("0, 0\n1e-6, 5, 7\n", 2, "not a pair of numbers"),
    ("-1e-6, 0\n1e-6, 5\n", 1, "the first time must be >= 0"),
    ("0, 0\n1e-6, nan\n", 2, "speed nan is out of range"),
])
def test_bad_csv_one_message_with_file_and_line(tmp_path, text, line, words):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    with pytest.raises(ParameterError) as ei:
        read_table(csv)
    assert len(ei.value.errors) == 1, ei.value.errors
    msg = ei.value.errors[0]
    assert msg.startswith(f"table = {str(csv)!r} line {line}: ") and words in msg, msg


def test_bad_csv_errors_all_at_once_and_missing_file(tmp_path):
    csv = tmp_path / "bad.csv"
    csv.write_text("0, 0\n2e-6, -1\n1e-6, 4\nx\n")
    with pytest.raises(ParameterError) as ei:
        config_from_dict(small({"drive": "table", "table": str(csv)}))
    assert [m.split(":")[0] for m in ei.value.errors] == [f"table = {str(csv)!r} line {k}" for k in (2, 3, 4)]
    with pytest.raises(ParameterError) as ei:
        config_from_dict(small({"drive": "table", "table": str(tmp_path / "none.csv")}))
    assert ei.value.errors == [f"table = {str(tmp_path / 'none.csv')!r}: file not found"]


def test_table_path_is_relative_to_the_run_file(tmp_path, monkeypatch):
    (tmp_path / "d").mkdir()
    ramp_csv(tmp_path / "d" / "ramp.csv")
    (tmp_path / "d" / "run.toml").write_text('[piston]\ndrive = "table"\ntable = "ramp.csv"\nu_p = 85.6\n')
    monkeypatch.chdir(tmp_path)
    cfg = load_config(os.path.join("d", "run.toml"))
    assert cfg.table == str(tmp_path / "d" / "ramp.csv") and cfg.u_p == U_P
    again = config_from_dict(cfg.data)                                 # the resolved config re-validates
    assert again.table == cfg.table and again.u_p == cfg.u_p


@pytest.mark.parametrize("piston, key, words", [
    ({"u_p": 80.0, "drive": "ramp", "accel": 4e7, "t_ramp": 2e-6}, "piston.accel", "drop t_ramp"),
    ({"u_p": 80.0, "drive": "impulsive", "accel": 4e7}, "piston.accel", "drive = 'impulsive'"),
    ({"u_p": 80.0, "drive": "ramp", "accel": -1.0}, "piston.accel", "out of range"),
    ({"u_p": 80.0, "drive": "ramp", "table": "x.csv"}, "piston.table", "drive = 'ramp'"),
    ({"drive": "table"}, "piston.table is missing", "drive = 'table' needs"),
    ({"drive": "ramp"}, "piston.u_p is missing", "must be > 0"),
])
def test_piston_config_errors(piston, key, words):
    with pytest.raises(ParameterError) as ei:
        config_from_dict(small(piston))
    assert len(ei.value.errors) == 1 and ei.value.errors[0].startswith(key) and words in ei.value.errors[0], \
        ei.value.errors


def test_table_u_p_must_be_its_last_speed(tmp_path):
    csv = tmp_path / "ramp.csv"
    ramp_csv(csv)
    with pytest.raises(ParameterError) as ei:
        config_from_dict(small({"drive": "table", "table": str(csv), "u_p": 80.0}))
    assert len(ei.value.errors) == 1 and "must equal the table's last speed, 85.6" in ei.value.errors[0]
    csv.write_text("0, 0\n1e-6, 5\n2e-6, 0\n")
    with pytest.raises(ParameterError) as ei:
        config_from_dict(small({"drive": "table", "table": str(csv)}))
    assert len(ei.value.errors) == 1 and "last speed, 0.0 m/s" in ei.value.errors[0]
