"""Sweeps of the steady ignition threshold on dask.distributed (issue 5)."""
from __future__ import annotations

import numpy as np
import pytest

from meso_ddt.params import ParameterError  # noqa: E402
from meso_ddt.studies import (FLOAT_VARS, compute_point, load_config, open_sweeps,  # noqa: E402
                              run_sweeps)

COARSE = "[solver]\nN = 50\ntol = 0.05\n"


def write(tmp_path, text, name="cfg.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.fixture(scope="module")
def address(loopback):
    """The session's 2-worker process cluster on 127.0.0.1 (tests/conftest.py:
    each fresh worker pays the Numba cache load once)."""
    return loopback.scheduler_address


def results(tree, name):
    return tree[name].to_dataset()


SMALL = COARSE + """
[[sweep]]
name = "g"
values.gamma = [4, 12]
[[sweep]]
name = "grid"
values.R = [10e-6, 25e-6]
values.PY_over_Y = [2.0, 4.0]
"""


def test_local_cluster_and_scheduler_address_identical(tmp_path, address):
    cfg = write(tmp_path, SMALL)
    local = run_sweeps(cfg, str(tmp_path / "local.nc"), n_workers=2, progress=False)
    remote = run_sweeps(cfg, str(tmp_path / "remote.nc"), scheduler=address, progress=False)
    assert local.attrs["n_computed"] == remote.attrs["n_computed"] == 6
    for name in ("g", "grid"):
        a, b = results(local, name), results(remote, name)
        assert a["u_p_threshold"].dims == (("gamma",) if name == "g" else ("R", "PY_over_Y"))
        for v in FLOAT_VARS:
            np.testing.assert_array_equal(a[v].values, b[v].values)
        assert list(a["error"].values.ravel()) == list(b["error"].values.ravel()) == [""] * a["error"].size
        assert np.isfinite(a["u_p_threshold"].values).all()
        # bracket brackets, to the tolerance
        assert (a["u_p_lo"] < a["u_p_threshold"]).all() and (a["u_p_threshold"] < a["u_p_hi"]).all()
        assert ((a["u_p_hi"] - a["u_p_lo"]) <= 0.05 + 1e-12).all()
    # a worker's result equals the same point computed in this process
    spec = load_config(cfg).sweeps[0]
    here = compute_point(spec.point((1,)), load_config(cfg).solver)
    assert here["u_p_threshold"] == float(results(remote, "g")["u_p_threshold"][1])
    # and the file holds what was returned
    on_disk = open_sweeps(str(tmp_path / "remote.nc"))
    np.testing.assert_array_equal(on_disk["grid"]["u_p_threshold"].values,
                                  results(remote, "grid")["u_p_threshold"].values)
    assert on_disk["/"].attrs["meso_ddt_kind"] == "sweep"


def test_fig7_trends_coarse(tmp_path, address):
    cfg = write(tmp_path, COARSE + """
[[sweep]]
name = "a"
values.gamma = [2, 6, 12]
[[sweep]]
name = "b"
values.Pc_over_Y = [0.5, 1.6, 3.0]
[[sweep]]
name = "c"
values.PY_over_Y = [2.0, 3.0, 5.0]
[[sweep]]
name = "d"
values.R = [2.5e-6, 10e-6, 25e-6, 100e-6]
""")
    tree = run_sweeps(cfg, str(tmp_path / "fig7.nc"), scheduler=address, progress=False)
    thr = {k: results(tree, k)["u_p_threshold"].values for k in "abcd"}
    for k in "abcd":
        assert np.isfinite(thr[k]).all(), results(tree, k)["error"].values
    assert (np.diff(thr["a"]) > 0).all(), thr["a"]    # rises with gamma
    assert (np.diff(thr["b"]) > 0).all(), thr["b"]    # rises with Pc/Y
    assert (np.diff(thr["c"]) < 0).all(), thr["c"]    # falls with PY/Y
    assert (np.diff(thr["d"]) < 0).all(), thr["d"]    # falls with R ...
    R = results(tree, "d")["R"].values
    slope = np.abs(np.diff(thr["d"]) / np.diff(R))
    assert (np.diff(slope) < 0).all()                 # ... steeply at small R
    assert thr["d"][0] > 3.0 * thr["d"][2]            # 2.5 um needs several times 25 um
    # the end state at the threshold is the jump-condition one: D > u_p, phi_f in (phi0, 1)
    d = results(tree, "d")
    assert (d["D"] > d["u_p_threshold"]).all() and ((d["phi_f"] > 0.655) & (d["phi_f"] < 1)).all()
    # inert hot spot at the reference speed is cooler for more contacts per grain
    assert (np.diff(results(tree, "a")["T_hat_peak"].values) < 0).all()


def test_failed_point_recorded_others_complete(tmp_path, address):
    # Pc_over_Y = 30 passes Params but puts r_c0 outside the sphere: the
    # solver raises, the point is recorded with the message, the sweep goes on
    cfg = write(tmp_path, COARSE + """
[[sweep]]
name = "b"
values.Pc_over_Y = [1.0, 30.0, 2.0]
""")
    tree = run_sweeps(cfg, str(tmp_path / "fail.nc"), scheduler=address, progress=False)
    ds = results(tree, "b")
    err = [str(e) for e in ds["error"].values]
    assert err[0] == "" and err[2] == ""
    assert "ParameterError" in err[1] and "Pc_over_Y" in err[1] and "r_c0" in err[1]
    assert np.isnan(ds["u_p_threshold"].values[1])
    assert np.isfinite(ds["u_p_threshold"].values[[0, 2]]).all()
    assert np.isfinite(ds["D"].values[[0, 2]]).all()
    assert tree.attrs["n_failed"] == 1 and tree.attrs["n_done"] == 3
    # the message survives the file
    assert "r_c0" in str(open_sweeps(str(tmp_path / "fail.nc"))["b"]["error"].values[1])
    # a re-run keeps the recorded failure (nothing to do) ...
    again = run_sweeps(cfg, str(tmp_path / "fail.nc"), scheduler=address, progress=False)
    assert again.attrs["n_computed"] == 0
    assert "r_c0" in str(results(again, "b")["error"].values[1])
    # ... unless asked to retry failures
    cfg2 = write(tmp_path, "retry_failed = true\n" + open(cfg).read(), "retry.toml")
    retry = run_sweeps(cfg2, str(tmp_path / "fail.nc"), scheduler=address, progress=False)
    assert retry.attrs["n_computed"] == 1


def test_resume_computes_only_missing_points(tmp_path, address):
    text = "checkpoint_interval = 0.0\n" + COARSE + """
[[sweep]]
name = "a"
values.gamma = [3, 6, 9, 12]
[[sweep]]
name = "c"
values.PY_over_Y = [2.0, 4.0]
"""
    cfg = write(tmp_path, text)
    out = str(tmp_path / "resume.nc")
    seen = []

    def interrupt(name, index, res):       # Ctrl-C after the third finished point
        seen.append((name, index))
        if len(seen) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweeps(cfg, out, scheduler=address, progress=False, on_result=interrupt)
    part = open_sweeps(out)
    assert part["/"].attrs["n_done"] == 3 and part["/"].attrs["n_computed"] == 3
    done_before = {(n, i) for n, i in seen}
    for name, index in done_before:
        assert np.isfinite(part[name]["u_p_threshold"].values[index])
    n_nan = sum(int(np.isnan(part[k]["u_p_threshold"].values).sum()) for k in ("a", "c"))
    assert n_nan == 3

    computed = []
    tree = run_sweeps(cfg, out, scheduler=address, progress=False,
                      on_result=lambda n, i, r: computed.append((n, i)))
    assert tree.attrs["n_computed"] == 3 and len(computed) == 3
    assert not (set(computed) & done_before)
    assert tree.attrs["n_done"] == 6
    # the resumed file equals an uninterrupted run
    fresh = run_sweeps(cfg, str(tmp_path / "fresh.nc"), scheduler=address, progress=False)
    for k in ("a", "c"):
        np.testing.assert_array_equal(results(tree, k)["u_p_threshold"].values,
                                      results(fresh, k)["u_p_threshold"].values)
    # adding values to a sweep computes only the new ones
    cfg3 = write(tmp_path, text.replace("[3, 6, 9, 12]", "[3, 6, 9, 12, 14]"), "more.toml")
    more = run_sweeps(cfg3, out, scheduler=address, progress=False)
    assert more.attrs["n_computed"] == 1
    np.testing.assert_array_equal(results(more, "a")["u_p_threshold"].values[:4],
                                  results(fresh, "a")["u_p_threshold"].values)
    # other solver settings: the old results do not apply, refuse
    cfg4 = write(tmp_path, text.replace("tol = 0.05", "tol = 0.02"), "tol.toml")
    with pytest.raises(ParameterError, match="other settings"):
        run_sweeps(cfg4, out, scheduler=address, progress=False)


@pytest.mark.parametrize("body, words", [
    ('[[sweep]]\nname = "x"\nvalues.gama = [1, 2]\n', ["gama", "did you mean 'gamma'"]),
    ('[[sweep]]\nname = "x"\nvalues.gamma = [1, 20]\n', ["gamma = 20.0", "[1, 16]"]),
    ('[[sweep]]\nname = "x"\nvalues.gamma = {linspace = [1, 14, 0]}\n', ["linspace", "num >= 1"]),
    ('[[sweep]]\nname = "x"\nvalues.R = {geomspace = [0, 1e-4, 3]}\n', ["geomspace", "> 0"]),
    ('[[sweep]]\nname = "x"\nvalues.solid = [1, 2]\n', ["solid", "not numeric"]),
    ('[params]\nphi0 = 1.5\n[[sweep]]\nname = "x"\nvalues.gamma = [2]\n', ["phi0 = 1.5"]),
    ('[solver]\ntol = -1\n[[sweep]]\nname = "x"\nvalues.gamma = [2]\n', ["tol = -1"]),
    ('[solver]\nfoo = 1\n[[sweep]]\nname = "x"\nvalues.gamma = [2]\n', ["unknown solver option 'foo'"]),
    ('title = "no sweeps"\n', ["no [[sweep]]"]),
])
def test_bad_config_one_line_messages(tmp_path, body, words):
    cfg = write(tmp_path, body)
    with pytest.raises(ParameterError) as e:
        load_config(cfg)
    text = " | ".join(e.value.errors)
    assert all("\n" not in m for m in e.value.errors)
    for w in words:
        assert w in text, text


def test_unreadable_config_and_output(tmp_path):
    with pytest.raises(ParameterError, match="file not found"):
        load_config(str(tmp_path / "missing.toml"))
    cfg = write(tmp_path, "[[sweep]]\nname = 'x'\nvalues.gamma = [2]\n")
    junk = tmp_path / "junk.nc"
    junk.write_text("not netCDF")
    with pytest.raises(ParameterError, match="not a meso_ddt sweep file"):
        run_sweeps(cfg, str(junk), progress=False)


def test_fig7_config_is_the_paper_ranges():
    cfg = load_config("runs/fig7.toml")
    axes = {s.name: s.axes for s in cfg.sweeps}
    assert list(axes["a"]) == ["gamma"] and axes["a"]["gamma"][[0, -1]].tolist() == [1, 14]
    assert np.allclose(axes["b"]["Pc_over_Y"][[0, -1]], [0.1, 3.0])
    assert np.allclose(axes["c"]["PY_over_Y"][[0, -1]], [1.6, 6.0])
    assert np.allclose(axes["d"]["R"][[0, -1]], [2.5e-6, 100e-6])
