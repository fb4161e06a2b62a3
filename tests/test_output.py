"""The output schema, meso_ddt.output: files a CF checker passes (issue
12 §1), every file kind through compliance-checker's CF-1.11 test,
cf_xarray's axes, xarray's plotting and selection on the coordinates, the
encoding of flags and results.

The steady, threshold, sweep and transient kinds are the reference files
of ``tests/data`` (written by ``tests/reference_cases.py`` with this code;
``test_reference_outputs`` holds the code to them bit for bit); the tube
threshold and the transient sweep are checked where their tests write
them (``tests/studies/test_tube.py``, ``tests/studies/test_transient_sweep.py``);
what the frame writer streams is ``tests/transient/test_writer.py``'s."""
from __future__ import annotations

import os

import cf_xarray  # noqa: F401  (registers ds.cf)
import netCDF4
import numpy as np
import pytest
import xarray as xr

import reference_cases as rc
from helpers import cf_errors, group_as_file
from meso_ddt.output import RESULTS

STEADY = ("steady_inert", "steady_murnaghan_reactive", "threshold")
TRANSIENT = tuple(rc.TRANSIENT) + ("restart",)


def _ref(name):
    return os.path.join(rc.DATA, f"ref_{name}.nc")


@pytest.mark.parametrize("name", STEADY)
def test_steady_and_threshold_files_have_no_cf_errors(name):
    assert cf_errors(_ref(name)) == []


@pytest.mark.parametrize("name", TRANSIENT)
def test_transient_files_have_no_cf_errors(name):
    """Transient files, the restart file among them: ``t_frame`` is plain seconds
    since impact, no CF time coordinate (which would need a reference
    date), so the checker has nothing to report."""
    assert cf_errors(_ref(name)) == []


def test_each_sweep_group_has_no_cf_errors(tmp_path):
    with netCDF4.Dataset(_ref("sweep")) as nc:
        groups = list(nc.groups)
    assert groups
    for g in groups:
        assert cf_errors(group_as_file(_ref("sweep"), g, tmp_path / f"{g}.nc")) == [], g


def test_the_cf_check_of_a_file_of_a_known_structure_is_the_full_check(tmp_path):
    """cf_errors (tests/helpers.py) takes the structure-only checks' findings
    from the first file of a structure: a second file of that structure
    with other data gets them (a bad unit) and its own data's findings (a
    coordinate out of order), as the checker's full run on it does; a file
    of another structure (the unit fixed) is checked afresh."""
    from helpers import _cf_run, cf_structure

    def write(name, x, units):
        with netCDF4.Dataset(tmp_path / name, "w") as nc:
            nc.Conventions = "CF-1.11"
            nc.createDimension("x", len(x))
            v = nc.createVariable("x", "f8", ("x",))
            v.units, v.long_name, v[:] = "m", "position", x
            w = nc.createVariable("p", "f8", ("x",))
            w.units, w.long_name, w[:] = units, "pressure", 1.0
        return tmp_path / name

    bad_unit = 'units for p, "wibbles" are not recognized by UDUNITS'
    unordered = 'Coordinate variable "x" must be strictly monotonic'
    a, b = write("a.nc", [0.0, 1.0, 2.0], "wibbles"), write("b.nc", [0.0, 2.0, 1.0], "wibbles")
    c = write("c.nc", [0.0, 2.0, 1.0], "Pa")
    assert cf_structure(a) == cf_structure(b) != cf_structure(c)
    assert cf_errors(a) == [bad_unit]
    assert sorted(cf_errors(b)) == sorted(_cf_run(b, skip_checks=[])) == sorted([bad_unit, unordered])
    assert cf_errors(c) == [unordered]


def test_sweep_groups_embed_their_settings_as_toml():
    """One encoding of embedded settings, TOML: the root's ``config`` and
    each group's ``settings`` (parameters, baseline changes, solver) and
    ``baseline``."""
    import tomllib
    with netCDF4.Dataset(_ref("sweep")) as nc:
        root = tomllib.loads(nc.getncattr("config"))
        assert root["title"] == nc.getncattr("title")
        for g in nc.groups.values():
            doc = tomllib.loads(g.getncattr("settings"))
            assert doc["parameters"] == g.getncattr("parameters").split()
            assert tomllib.loads(g.getncattr("baseline")) == doc["params"]
            assert doc["solver"]["N"] == g.getncattr("N")


def test_sweep_counts_are_integers_with_a_fill_value():
    with netCDF4.Dataset(_ref("sweep")) as nc:
        for g in nc.groups.values():
            v = g["n_solves"]
            assert v.dtype == np.int32 and v.getncattr("_FillValue") == -1
        first = list(nc.groups)[0]
    with xr.open_dataset(_ref("sweep"), group=first) as ds:
        assert np.all(ds.n_solves.values >= 1)      # every point done: no fill


@pytest.mark.parametrize("name", ["steady_inert", "steady_murnaghan_reactive"])
def test_steady_xi_is_strictly_monotonic_and_selectable(name):
    with xr.open_dataset(_ref(name)) as ds:
        assert ds.cf.axes == {"X": ["xi"]}
        xi = ds.xi.values
        assert np.all(np.diff(xi) < 0)                  # accepted steps only: no repeated rows
        assert np.all(np.diff(ds.t_particle.values) > 0)
        mid = 0.5 * (xi[10] + xi[11])
        assert float(ds.sel(xi=mid - 1e-15, method="nearest").xi) in (xi[10], xi[11])
        assert ds.sel(xi=xi[7], method="nearest").phi.item() == ds.phi.values[7]
        names = [v.lower() for v in ds.variables]
        assert len(names) == len(set(names))            # no names differing only in case (t, T)


# the results of the bulk alone: every transient file has them; a coupled
# run (spheres) has every one of RESULTS["transient"]
BULK_RESULTS = ("D_steady", "phi_f_steady", "P_s_f_steady", "ignited", "wave_formed", "D_measured",
                "D_rel_error", "phi_f", "P_s_f", "t_end", "piston_impulse", "piston_work")


@pytest.mark.parametrize("name,kind,expected", [
    ("steady_inert", "steady", RESULTS["steady"]),
    ("coupled_reactive", "transient", RESULTS["transient"]),
    ("coupled_inert", "transient", RESULTS["transient"]),
    ("implicit_coupled_reactive", "transient", RESULTS["transient"]),
    ("bulk_ramp", "transient", BULK_RESULTS),
    ("implicit_bulk_ramp", "transient", BULK_RESULTS)])
def test_scalar_results_are_0d_variables_with_units(name, kind, expected):
    """Each result the file must hold is a 0-d variable with units (or
    flags) and a long name, and no result is a global attribute."""
    assert set(expected) <= set(RESULTS[kind])
    with xr.open_dataset(_ref(name)) as ds:
        for k in expected:
            assert k in ds.variables, f"{k} missing"
            assert ds[k].dims == () and "long_name" in ds[k].attrs, k
            assert "units" in ds[k].attrs or "flag_values" in ds[k].attrs, k
        assert not [k for k in RESULTS[kind] if k in ds.attrs]
        assert "[params]" in ds.attrs["config"]         # settings: the TOML, and attributes
        assert ds.attrs["u_p"] == 85.6 and "u_p" not in ds.variables


def test_threshold_file_holds_the_threshold_bracket_and_end_state():
    with xr.open_dataset(_ref("threshold")) as ds:
        for k in ("u_p_threshold", "u_p_lo", "u_p_hi", "D", "phi_f", "P_s_f"):
            assert ds[k].dims == () and ds[k].attrs["units"] and ds[k].attrs["long_name"], k
        assert float(ds.u_p_lo) < float(ds.u_p_threshold) < float(ds.u_p_hi)
        from meso_ddt import Params
        from meso_ddt.steady import end_state
        es = end_state(float(ds.u_p_threshold), Params(solid="murnaghan"))
        assert (float(ds.D), float(ds.phi_f), float(ds.P_s_f)) == (es.D, es.phi_f, es.P_s_f)


def test_transient_axes_coordinates_and_flags():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    with xr.open_dataset(_ref("coupled_reactive")) as ds:          # no decode_times=False needed
        assert ds.t_frame.dtype == np.float64 and ds.t_frame.attrs["units"] == "s"     # not datetimes
        assert ds.cf.axes == {"X": ["cell"]}
        assert "x" in ds.coords and ds.x.dims == ("t_frame", "cell")
        assert ds.T_hat_max.encoding["coordinates"] == "x"
        ds.T_hat_max.plot(x="x", y="t_frame")
        plt.close("all")
        s = ds.sphere_state
        assert s.dtype == np.int8 and list(s.attrs["flag_values"]) == [0, 1, 2]
        assert s.attrs["flag_meanings"] == "skipped active ignited"
        assert set(np.unique(s.values)) <= {0, 1, 2}
        assert ds.T_hat.dims == ("t_profile", "cell", "r") and ds.t_profile.attrs["units"] == "s"
        assert int(ds.ignited) in (0, 1) and ds.ignited.dtype == np.int8


def test_output_defaults():
    from meso_ddt.transient.config import Output
    assert Output().frame_every == 2e-7 and Output().profile_every == 1e-6


def test_long_names_are_short_labels_and_the_sentence_is_the_comment():
    """CF's ``long_name`` is a short label (xarray's plots put it on an axis
    or a colour bar, ``long_name [units]``): at most LONG_NAME_MAX
    characters for every variable of every file kind (each takes its
    attributes from VAR_ATTRS, a swept setting's coordinate from its Spec
    through ``setting_attrs``); where the label cannot say it all, the
    defining sentence is the ``comment``, longer than the label."""
    from meso_ddt.output import LONG_NAME_MAX, VAR_ATTRS, setting_attrs, var_attrs
    from meso_ddt.params import CORE_SPECS
    from meso_ddt.transient.config import SCHEMA
    for key, entry in VAR_ATTRS.items():
        name, kind = (key[1], key[0]) if isinstance(key, tuple) else (key, None)
        a = var_attrs(name, kind)
        assert 0 < len(a["long_name"]) <= LONG_NAME_MAX, (key, a["long_name"])
        if "comment" in a:
            assert len(a["comment"]) > len(a["long_name"]), key
    settings = [(n, sp) for n, sp in CORE_SPECS.items()]
    settings += [(f"{s}.{n}", sp) for s, d in SCHEMA.items() for n, sp in d.items() if sp.kind in ("float", "int")]
    shortened = 0
    for name, sp in settings:
        a = setting_attrs(sp.units, sp.long_name, name)
        assert 0 < len(a["long_name"]) <= LONG_NAME_MAX, (name, a["long_name"])
        assert a.get("comment", sp.long_name or name) == (sp.long_name or name), name   # nothing lost
        shortened += "comment" in a
    assert shortened                         # the rule is exercised: some Spec texts are sentences
    # the sentence the reference files held as T_hat_peak's long_name is now its comment
    with xr.open_dataset(_ref("coupled_reactive")) as ds:
        old = ds["T_hat_peak"].attrs["long_name"]
    assert var_attrs("T_hat_peak", "transient") == {"units": "K", "long_name": "peak centre hot-spot temperature",
                                                    "comment": old}
