"""The tube's ignition threshold by k-section on Dask workers (issue 10
§2, DESIGN 8): any number of workers gives the serial bisection's
threshold within tol; the file holds every run with units; a bracket that
does not bracket says so and suggests one."""
import math

import numpy as np
import pytest
import xarray as xr


from meso_ddt.bisection import ksection, rounds_needed  # noqa: E402
from meso_ddt.cli import main  # noqa: E402
from meso_ddt.params import ParameterError  # noqa: E402
from meso_ddt.studies.tube import tube_threshold  # noqa: E402
from meso_ddt.transient.config import config_from_dict  # noqa: E402
from meso_ddt.transient.threshold import threshold  # noqa: E402
from helpers import TINY_TUBE, cf_errors  # noqa: E402

TOML = TINY_TUBE
LO, HI, TOL, X_MIN = 40.0, 80.0, 2.0, 5e-4


@pytest.fixture(scope="module")
def cfg_path(tmp_path_factory):
    p = tmp_path_factory.mktemp("tube") / "tube.toml"
    p.write_text(TOML)
    return str(p)


@pytest.fixture(scope="module")
def client(loopback):
    """A client of the session's 2-worker cluster (tests/conftest.py): with
    W = 3 the round's three speeds share two workers, the k-section is the
    same (W is the k of the k-section, not the number of processes)."""
    from dask.distributed import Client
    c = Client(loopback)
    yield c
    c.close()


@pytest.fixture(scope="module")
def serial(cfg_path):
    """The serial bisection in this process, single-threaded as a worker."""
    import tomllib

    import numba
    with open(cfg_path, "rb") as f:
        base = config_from_dict(tomllib.load(f)).data
    n = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return threshold(base, LO, HI, tol=TOL, x_face=X_MIN)
    finally:
        numba.set_num_threads(n)


def test_ksection_is_bisection_for_one_speed_per_round():
    thr = 85.6371
    for k in (1, 2, 3, 5):
        r = ksection(lambda us: [u >= thr for u in us], 80.0, 95.0, 0.05, k)
        assert r.lo < thr <= r.hi and r.hi - r.lo <= 0.05
        assert r.rounds == rounds_needed(80.0, 95.0, 0.05, k)
        assert r.non_monotone == []
    one = ksection(lambda us: [u >= thr for u in us], 80.0, 95.0, 0.05, 1)
    from meso_ddt.bisection import bisect
    assert (one.lo, one.hi) == bisect(lambda u: u >= thr, 80.0, 95.0, 0.05)
    # a speed that does not ignite above one that does is reported
    r = ksection(lambda us: [(u >= 85.0) and not (88.0 < u < 90.0) for u in us], 80.0, 95.0, 1.0, 4)
    assert r.non_monotone


@pytest.mark.parametrize("workers", [2, 3])
def test_workers_give_the_serial_threshold(workers, client, cfg_path, serial, tmp_path):
    out = tmp_path / "thr.nc"
    ds = tube_threshold(cfg_path, lo=LO, hi=HI, tol=TOL, x_min=X_MIN, workers=workers, client=client,
                        output=str(out), progress=False)
    assert serial.u_p_hi - serial.u_p_lo <= TOL
    assert float(ds.u_p_hi - ds.u_p_lo) <= TOL
    assert abs(float(ds.u_p_threshold) - serial.u_p_threshold) <= TOL
    assert ds.attrs["rounds"] == rounds_needed(LO, HI, TOL, workers)
    assert ds.sizes["run"] == 2 + workers * ds.attrs["rounds"]
    f = xr.open_dataset(out)
    for v in ("u_p", "ignition_time", "ignition_distance", "ignition_x0", "u_piston_at_ignition", "wall_time"):
        assert f[v].dims == ("run",) and f[v].attrs["units"]
    hot = f.ignited.values == 1
    assert np.all(f.u_p.values[hot] >= float(f.u_p_hi) - 1e-12)     # monotone: nothing ignites below hi
    assert np.all(f.u_p.values[~hot] <= float(f.u_p_lo) + 1e-12)
    assert np.all(f.ignition_x0.values[hot] >= X_MIN)
    assert np.all(np.isnan(f.ignition_time.values[~hot]))
    assert f.attrs["drive"] == "ramp" and f.attrs["dx"] == pytest.approx(2e-5)
    assert f.ignited.dtype == np.int8 and list(f.ignited.attrs["flag_values"]) == [0, 1]
    assert "none" in f.ignition_zone.attrs["comment"]           # the defining sentence (long_name: a label)
    f.close()
    assert cf_errors(out) == []                     # compliance-checker --test=cf:1.11
    from meso_ddt.plotting import file_kind, plot_file
    assert file_kind(str(out)) == "tube_threshold"
    plot_file(str(out), str(tmp_path / "thr.png"))
    assert (tmp_path / "thr.png").stat().st_size > 10_000


def test_a_bad_bracket_says_so_and_keeps_its_runs(cfg_path, tmp_path, capsys):
    out = tmp_path / "bad.nc"
    rc = main(["tube-threshold", cfg_path, "--lo", "60", "--hi", "80", "--x-min", "5e-4",
               "--workers", "2", "-q", "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert "lo = 60 m/s ignites beyond x_min" in err and "try --lo 30" in err
    with xr.open_dataset(out) as f:
        assert f.sizes["run"] == 2 and f.attrs["message"].startswith("not bracketed")
        assert math.isnan(float(f.u_p_threshold))


def test_bad_input_is_reported_at_once(cfg_path, tmp_path):
    with pytest.raises(ParameterError) as e:
        tube_threshold(cfg_path, lo=LO, hi=HI, x_min=1.0, workers=0, output=str(tmp_path / "x.nc"))
    assert len(e.value.errors) == 2


def test_x_min_is_the_deprecated_name_of_x_face():
    """The threshold's distance is x_face, as everywhere else; x_min, its
    former name, is still taken for one release, with a warning."""
    import warnings

    from meso_ddt.transient.threshold import TubeThreshold, _x_face
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _x_face(2e-4, None) == 2e-4 and _x_face(None, None, default=1e-3) == 1e-3
    with pytest.warns(DeprecationWarning, match="x_face"):
        assert _x_face(None, 3e-4) == 3e-4
    with pytest.raises(TypeError, match="x_face"):
        _x_face(None, None)
    t = TubeThreshold(1.0, 0.5, 1.5, 1.0, 2, x_face=4e-4)
    assert t.x_min == t.x_face == 4e-4
