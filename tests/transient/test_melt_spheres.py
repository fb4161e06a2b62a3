"""Melting in the transient spheres (issue 21 section 1, docs/melting.md):
the melting twins of the sphere chunk keep ``melt = "off"`` bit for bit,
the sphere holds the bulk thermal energy ``c_v (T_avg - T0) + L_melt f_avg
- q lam_avg = e_th`` in every cell to round-off with ``latent`` and
``cap``, and the files carry the melt fields with CF attributes."""
import numpy as np
import pytest

from helpers import cf_errors, simulate, sphere_energy_error
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.spheres import (CELL_ENUM, CELL_FMELT, CELL_FMELT_PEAK, CELL_HELD, CELL_RMELT_PEAK,
                                        CELL_TPEAK, SPHERE_IGNITED)


def _cfg(params, t_end=4e-6, frame_every=1e-6):
    """A 2 mm bed of 100 cells, 2 us ramp to 85.6 m/s, spheres of 24 cells:
    the face layer heats past T_melt and ignites without melting."""
    return config_from_dict({"params": params, "piston": {"u_p": 85.6, "drive": "ramp"},
                             "grid": {"length": 2e-3, "dx": 20e-6},
                             "run": {"scheme": "explicit", "t_end": t_end},
                             "spheres": {"N": 24, "substeps": 7, "skip": True, "stop": "never"},
                             "output": {"frame_every": frame_every, "profile_every": frame_every}})


def _same(a, b, skip=()):
    """Every data variable and coordinate of ``a`` equals ``b``'s bit for
    bit (NaN where NaN); ``skip``: names only ``a`` has."""
    for name in list(a.data_vars) + list(a.coords):
        if name in skip or name in ("wall_time", "compile_time"):
            continue
        x, y = a[name].values, b[name].values
        if x.dtype.kind == "f":
            assert np.array_equal(x, y, equal_nan=True), name
        else:
            assert np.array_equal(x, y), name


@pytest.fixture(scope="module")
def off_run():
    return simulate(_cfg({}))


def test_off_and_unreached_melting_are_bit_for_bit(off_run):
    """``latent`` with ``L_melt = 0`` is the model without melting (it runs
    as off); the melting twins with a melting point the run never reaches
    take the fast step throughout, so every field is today's bit for bit
    (the melt fields apart), the ignitions included."""
    ds0, s0, _ = off_run
    assert s0["ignited"] and "f_melt" not in ds0
    ds1, _, b1 = simulate(_cfg({"melt": "latent", "L_melt": 0.0}))
    assert not b1.spheres.melt
    _same(ds0, ds1)
    ds2, _, b2 = simulate(_cfg({"melt": "latent", "T_melt": 9999.0}))
    assert b2.spheres.melt
    assert float(ds2["f_melt_peak"].max()) == 0.0 and float(ds2["r_melt"].max()) == 0.0
    _same(ds2, ds0, skip=("f_melt", "r_melt", "f_melt_peak", "r_melt_peak"))


@pytest.mark.parametrize("melt", ["latent", "cap"])
def test_sphere_energy_equals_bulk_thermal_energy_with_melting(melt):
    """Checked after every sphere step: ``c_v (H_avg - T0) - q lam_avg``
    (H = T + (L_melt/c_v) f, the sphere's energy with the latent heat) is
    the bulk ``e - e_cold - B`` to round-off in every cell, while the face
    layer melts; ``cap`` moves the Eq. 5 deposit of molten material (and
    the uniform one) to the solid, and nothing ignites."""
    worst, b, s, e_th = sphere_energy_error(_cfg({"melt": melt}), 4e-6)
    c = s.cells
    assert np.max(e_th) > 5000.0
    assert worst <= 1e-8, worst                       # J/kg: 2e-12 of e_th
    assert c[:, CELL_FMELT_PEAK].max() > 1e-4 and c[:, CELL_RMELT_PEAK].max() > 0.05
    assert np.max(np.abs(c[:, CELL_ENUM] - b.e_num)) <= 1e-6
    if melt == "latent":
        assert np.all(c[:, CELL_HELD] == 0.0) and np.any(s.state == SPHERE_IGNITED)
    else:
        assert c[:, CELL_HELD].max() > 100.0            # J/kg moved from molten to solid material
        assert not np.any(s.state == SPHERE_IGNITED)
        # the centre is held at the melting point: it melts, takes no more
        # plastic work, and conducts to the colder solid around it
        assert c[:, CELL_TPEAK].max() < 553.0 + 5.0


def test_melt_fields_in_the_file(tmp_path):
    """The frames carry f_melt, r_melt (m), their running peaks and, for
    cap, e_withheld, with CF attributes (the checker finds no error);
    the temperatures are T(H): T is the volume average of the profile
    T_hat, T_hat_centre its centre, and T_hat never sits inside the
    melting band above T_melt."""
    out = tmp_path / "cap.nc"
    ds, _, b = simulate(_cfg({"melt": "cap"}, t_end=3e-6), output=str(out))
    for v in ("f_melt", "r_melt", "f_melt_peak", "r_melt_peak", "e_withheld"):
        assert ds[v].dims == ("t_frame", "cell") and ds[v].attrs["units"] and ds[v].attrs["long_name"]
    f, r, r_o = ds["f_melt"].values, ds["r_melt"].values, b.spheres.grid.r_o
    assert np.all((f >= 0) & (f <= 1)) and np.all((r >= 0) & (r <= r_o)) and r.max() > 0.0
    assert np.all(ds["f_melt_peak"].values >= f) and np.all(ds["r_melt_peak"].values >= r)
    assert np.all(np.diff(ds["r_melt_peak"].values, axis=0) >= 0)
    at = ds.sel(t_frame=ds.t_profile.values)
    w = b.spheres.grid.w
    assert np.allclose(at["T"].values, ds["T_hat"].values @ w, rtol=0, atol=1e-8)
    assert np.allclose(at["T_hat_centre"].values, ds["T_hat"].values[..., 0], rtol=1e-6)
    assert ds["T_hat"].values.max() <= 553.0 + 5.0
    assert cf_errors(out) == []
    # the figure outlines the molten cores and draws the largest molten radius
    from meso_ddt.figures.transient import fig_transient
    fig = fig_transient(ds)
    hot, hist = fig.axes[2], fig.axes[3]          # panels (c), (d)
    assert any("molten core" in t.get_text() for t in hot.get_legend().get_texts())
    twin = [a for a in fig.axes if a is not hist and a.bbox.bounds == hist.bbox.bounds]
    assert twin and "molten radius" in twin[0].get_ylabel()


def test_steady_history_peak_with_melting():
    """``latent``, inert, with the steady-history drive (6 mm bed, front to
    4.5 mm, implicit scheme, dx = 20 um, N = 100): every cell beyond 1 mm
    that the wave's peak has passed has the steady solver's peak centre
    T_hat (Murnaghan, 667.44 K) within 2e-4 (measured 1.3e-4), and its
    peak molten radius (1.376 um, where the melt stops: on a cell face)."""
    from meso_ddt.params import Params
    from meso_ddt.steady import solve
    from meso_ddt.transient.drives import steady_history
    ref = solve(85.6, params=Params(solid="murnaghan", melt="latent"), inert=True, N=100)
    T_ref, r_ref = float(ref["T_hat_peak"]), float(ref["r_melt_peak"])
    assert T_ref == pytest.approx(667.44, abs=0.01) and r_ref == pytest.approx(1.3758e-6, rel=1e-4)
    dx = 20e-6
    cfg = {"params": {"solid": "murnaghan", "melt": "latent"}, "piston": {"u_p": 85.6, "drive": "steady-history"},
           "grid": {"length": 6e-3, "dx": dx}, "run": {"front_fraction": 0.75, "scheme": "implicit"},
           "spheres": {"N": 100, "inert": True}, "output": {"frame_every": 1.0, "profiles": False}}
    _, s, b = simulate(cfg, keep_frames=False, drive_table=steady_history(85.6, Params(solid="murnaghan")))
    x0 = (np.arange(b.V.size) + 0.5) * dx
    peaked = (x0 > 1e-3) & (b.x < s["x_front"] - 1e-3)
    assert peaked.sum() * dx > 1.5e-3
    c = b.spheres.cells[peaked]
    assert np.max(np.abs(c[:, CELL_TPEAK] / T_ref - 1)) <= 2e-4
    assert np.allclose(c[:, CELL_RMELT_PEAK] * b.spheres.grid.r_o, r_ref, rtol=1e-9, atol=0)
