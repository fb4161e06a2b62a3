"""The spheres layer, meso_ddt.transient.spheres: every cell's hot-spot
sphere (issue 4). Sphere thermal energy equals the
bulk thermal energy e - e_cold - B in every cell throughout a run, the
numerical dissipation of the hydro step is deposited uniformly and written
out as its own diagnostic, bulk T and lam are the sphere averages, and the
output carries the sphere fields."""
import numpy as np
import pytest

from meso_ddt.output import scalars
from meso_ddt.transient.config import config_from_dict
from helpers import simulate
from meso_ddt.transient.spheres import CELL_ENUM, SPHERE_IGNITED
from helpers import CLOSURES, COMPRESSIBLE_SOLIDS, sphere_energy_error


def _cfg(drive="impulsive", N=24, k=5, skip=True, inert=False, length=2e-3, dx=20e-6, t_end=None,
         params=None, scheme="explicit", **kw):
    return config_from_dict({"params": params or {}, "piston": {"u_p": 85.6, "drive": drive},
                             "grid": {"length": length, "dx": dx},
                             "run": {"scheme": scheme, **({} if t_end is None else {"t_end": t_end})},
                             "spheres": {"N": N, "substeps": k, "skip": skip, "inert": inert, **kw},
                             "output": {"frame_every": 1e-6}})


CASES = [("A", "murnaghan", 1, False, False), ("A", "murnaghan", 7, True, False),
         ("A", "murnaghan", 5, True, True)] + \
    [(c, so, 7, True, False) for c in CLOSURES for so in COMPRESSIBLE_SOLIDS if (c, so) != ("A", "murnaghan")]


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
@pytest.mark.parametrize("closure,solid,k,skip,inert", CASES)
def test_sphere_energy_equals_bulk_thermal_energy(closure, solid, k, skip, inert, scheme):
    """Checked after every sphere step of an impulsive start (the face
    cells ignite and are frozen, the wave heats the spheres behind it);
    every registered closure and compressible solid, both schemes (the
    implicit one: one sphere step per accepted bulk step, k unused)."""
    if scheme == "implicit" and k == 1:
        pytest.skip("k is the explicit scheme's: the same implicit case as k = 7")
    cfg = _cfg(k=k, skip=skip, inert=inert, params={"closure": closure, "solid": solid}, scheme=scheme)
    worst, b, s, e_th = sphere_energy_error(cfg, 4e-6)
    assert worst <= 1e-6, worst
    assert np.max(e_th) > 1000.0                    # the wave has heated the bed
    if not inert:
        assert np.any(s.state == SPHERE_IGNITED)          # the impulsive face ignites
    # the uniform deposit is the hydro step's numerical dissipation
    assert np.max(np.abs(s.cells[:, CELL_ENUM] - b.e_num)) <= 1e-6
    # e_th = Eq. 5 dissipation + numerical dissipation
    assert np.max(np.abs(e_th - b.e_diss - b.e_num)) <= 1e-6


@pytest.mark.parametrize("scheme", ["explicit", "implicit"])
def test_outputs_and_averages(scheme):
    ds, summ, b = simulate(_cfg(drive="ramp", N=16, k=10, length=3e-3, t_end=3e-6, stop="never", scheme=scheme))
    assert ds.attrs["scheme"] == scheme and 'scheme = "' + scheme + '"' in ds.attrs["config"]
    for v in ("T", "lam", "r_c", "S_hat", "T_hat_max", "T_hat_peak", "e_num", "e_uniform"):
        assert ds[v].dims == ("t_frame", "cell") and ds[v].attrs["units"]
    assert ds["T_hat"].dims == ("t_profile", "cell", "r") and ds["lam_hat"].dims == ("t_profile", "cell", "r")
    assert ds.sizes["t_profile"] == 4          # every 1 us (output.profile_every), frames every 1 us
    at = ds.sel(t_frame=ds.t_profile.values)     # the frames that carry the profiles
    w = b.spheres.grid.w
    assert np.allclose(at["T"].values, ds["T_hat"].values @ w, rtol=0, atol=1e-9)
    assert np.allclose(at["lam"].values, ds["lam_hat"].values @ w, rtol=0, atol=1e-12)
    assert np.all(at["T_hat_max"].values >= ds["T_hat"].values.max(axis=2) - 1e-9)
    assert ds["r_c"].values[0, 0] == pytest.approx(0.930e-6, rel=1e-3)
    assert np.all(np.diff(ds["r_c"].values, axis=0) >= 0)
    for key in ("ignited", "face_ignited", "first_ignition_zone", "first_ignition_time",
                "first_ignition_distance", "ignition_zone", "T_hat_peak_face"):
        assert key in summ and key in scalars(ds)
    # a 2 us ramp at 85.6 m/s ignites the face cell first, at ~0.7 us (DESIGN 3)
    assert summ["first_ignition_zone"] == "face" and summ["first_ignition_cell"] == 0
    assert 0.5e-6 < summ["first_ignition_time"] < 0.9e-6
