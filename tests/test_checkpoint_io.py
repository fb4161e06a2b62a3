"""Restart files round-trip every array and scalar exactly (netCDF, no pickle)."""
import numpy as np
import pytest

from meso_ddt.transient import checkpoint as ck


class Obj:
    def __init__(self):
        self.V = np.linspace(1.0, 2.0, 7)
        self.T = np.arange(12.0).reshape(3, 4)
        self.state = np.array([0, 1, 2], dtype=np.int64)
        self.t = 1.2345678901234567e-6
        self.steps = 17
        self.flag = True
        self.grid = object()          # not state: rebuilt from the config


def test_round_trip_is_exact(tmp_path):
    a = Obj()
    rng = np.random.default_rng(0)
    a.V = rng.random(7)
    a.T = rng.random((3, 4)) * 1e3
    a.t, a.steps, a.flag = np.nextafter(1e-6, 1), 99, False
    loop = {"next_frame": 3e-6, "hist_t": [0.0, 1e-7], "k": 5,
            "ign": {"first": None, "n_ignited": 0}}
    path = ck.save(str(tmp_path / "r.nc"), {"bulk": a}, loop, "[run]\nx = 1\n")
    groups, lp, cfg = ck.load(path)
    b = Obj()
    ck.restore(b, groups["bulk"])
    np.testing.assert_array_equal(b.V, a.V)
    np.testing.assert_array_equal(b.T, a.T)
    np.testing.assert_array_equal(b.state, a.state)
    assert b.t == a.t and b.steps == 99 and b.flag is False and b.state.dtype == np.int64
    assert lp["next_frame"] == 3e-6 and lp["k"] == 5 and lp["ign"] == loop["ign"]
    np.testing.assert_array_equal(lp["hist_t"], loop["hist_t"])
    assert cfg == "[run]\nx = 1\n"


def test_shape_mismatch_is_refused(tmp_path):
    a = Obj()
    path = ck.save(str(tmp_path / "r.nc"), {"bulk": a}, {}, "")
    groups, _, _ = ck.load(path)
    b = Obj()
    b.V = np.zeros(3)
    with pytest.raises(ValueError, match="not the same config"):
        ck.restore(b, groups["bulk"])


def test_not_a_restart_file(tmp_path):
    import netCDF4
    p = tmp_path / "x.nc"
    netCDF4.Dataset(p, "w").close()
    with pytest.raises(ValueError, match="not a meso_ddt restart file"):
        ck.load(str(p))


def test_config_differences_name_every_key_old_and_new():
    old = {"piston": {"u_p": 85.6, "drive": "ramp"}, "run": {"cfl": 0.5}, "grid": {"dx": 1e-5}}
    new = {"piston": {"u_p": 90.0, "drive": "ramp"}, "run": {}, "grid": {"dx": 1e-5}, "extra": {"a": 1}}
    assert ck.config_differences(old, new) == ["extra.a: (unset) -> 1", "piston.u_p: 85.6 -> 90.0",
                                               "run.cfl: 0.5 -> (unset)"]
    assert ck.config_differences(old, old) == []


def test_nbytes_counts_the_arrays_of_a_checkpoint():
    a = Obj()
    assert ck.nbytes({"bulk": a, "spheres": None}) == a.V.nbytes + a.T.nbytes + a.state.nbytes
