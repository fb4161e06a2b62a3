"""Figures: `plot_file` for each file kind, the paper's figure functions."""
from __future__ import annotations

import os

import numpy as np
import pytest
import xarray as xr

from meso_ddt import plotting as P
from meso_ddt.output import global_attrs, var_attrs, write_netcdf
from meso_ddt.params import ParameterError

PNG = b"\x89PNG\r\n\x1a\n"


def is_png(path):
    with open(path, "rb") as fh:
        return fh.read(8) == PNG


@pytest.fixture(scope="module")
def steady_files(tmp_path_factory):
    from meso_ddt.steady import solve
    d = tmp_path_factory.mktemp("steady")
    inert = solve(85.6, inert=True, N=40)
    react = solve(85.6, inert=False, N=40, T_cut=1500.0)
    write_netcdf(inert, str(d / "inert.nc"))
    write_netcdf(react, str(d / "react.nc"))
    return inert, react, str(d / "inert.nc"), str(d / "react.nc")


def synthetic_transient(path, n_t=12, n_cell=40, n_r=8, with_hot=True):
    """A tiny file in the transient schema (DESIGN 6): a compaction front
    moving at D into a bed pushed by a piston at u_p."""
    D, u_p, dx = 300.0, 85.6, 1e-4
    t = np.linspace(0.0, 20e-6, n_t)
    x0 = (np.arange(n_cell) + 0.5) * dx
    x_front = D * t
    s = 0.5 * (1 + np.tanh((x_front[:, None] - x0[None, :]) / 5e-4))   # 1 behind the front
    x = x0[None, :] + u_p * np.maximum(t[:, None] - x0[None, :] / D, 0.0)
    data = {
        "x": (("t_frame", "cell"), x),
        "phi": (("t_frame", "cell"), 0.655 + (0.92 - 0.655) * s),
        "u": (("t_frame", "cell"), u_p * s),
        "P": (("t_frame", "cell"), 31.7e6 * s),
        "T": (("t_frame", "cell"), 300.0 + 2.4 * s),
        "x_front": ("t_frame", x_front),
    }
    if with_hot:
        Tmax = 300.0 + 430.0 * s * np.exp(-((x_front[:, None] - x0[None, :]) / 1e-3) ** 2)
        data["T_hat_max"] = (("t_frame", "cell"), Tmax)
        r = (np.arange(n_r) + 0.5) * 13.76e-6 / n_r
        data["T_hat"] = (("t_frame", "cell", "r"), 300.0 + (Tmax[..., None] - 300.0) * np.exp(-r / 2e-6))
    coords = {"t_frame": t, "cell": np.arange(n_cell, dtype=np.int32)}
    if with_hot:
        coords["r"] = r
    ds = xr.Dataset(data, coords=coords)
    ds.attrs = global_attrs("synthetic transient run")
    ds.attrs.update(u_p=u_p, ignited=0)
    for name in ds.variables:
        ds[name].attrs.update(var_attrs(str(name)))
    write_netcdf(ds, str(path))
    return str(path)


def synthetic_sweep(path):
    """A sweep file written by the studies writer, with one failed point."""
    from meso_ddt.studies import write_sweeps, empty_dataset, parse_config
    cfg = parse_config({"sweep": [{"name": "a", "values": {"gamma": [2.0, 6.0, 12.0]}},
                                  {"name": "grid", "values": {"R": [10e-6, 25e-6],
                                                              "PY_over_Y": [2.0, 4.0]}}]})
    sweeps = {}
    for spec in cfg.sweeps:
        ds = empty_dataset(spec, cfg.solver)
        ds["u_p_threshold"].values[...] = np.linspace(50, 150, spec.size).reshape(spec.shape)
        sweeps[spec.name] = ds
    sweeps["a"]["u_p_threshold"].values[1] = np.nan
    sweeps["a"]["error"].values[1] = "SteadySolverError: step failure"
    write_sweeps(str(path), {**global_attrs("synthetic sweep"), "meso_ddt_kind": "sweep",
                       "sweeps": "a grid"}, sweeps)
    return str(path)


def test_plot_file_each_kind_writes_png(tmp_path, steady_files):
    _, _, inert_nc, react_nc = steady_files
    files = {
        "steady": inert_nc,
        "transient": synthetic_transient(tmp_path / "run.nc"),
        "sweep": synthetic_sweep(tmp_path / "sweep.nc"),
    }
    for kind, path in files.items():
        assert P.file_kind(path) == kind
        out = str(tmp_path / f"{kind}.png")
        assert P.plot_file(path, out) == out
        assert is_png(out)
    # reactive steady file, and a transient file without hot-spot fields
    assert is_png(P.plot_file(react_nc, str(tmp_path / "react.png")))
    bare = synthetic_transient(tmp_path / "bare.nc", with_hot=False)
    assert is_png(P.plot_file(bare, str(tmp_path / "bare.png")))


def test_plot_file_bad_input_one_line(tmp_path, steady_files):
    _, _, inert_nc, _ = steady_files
    thr = xr.Dataset(attrs={"u_p_threshold": 85.59, "u_p_lo": 85.58, "u_p_hi": 85.6})
    write_netcdf(thr, str(tmp_path / "thr.nc"))
    junk = tmp_path / "junk.nc"
    junk.write_text("not a netCDF file")
    other = xr.Dataset({"a": ("q", np.arange(3.0))})
    write_netcdf(other, str(tmp_path / "other.nc"))
    cases = [(str(tmp_path / "thr.nc"), "x.png", "threshold file"),
             (str(junk), "x.png", "not a readable netCDF"),
             (str(tmp_path / "other.nc"), "x.png", "not a meso_ddt"),
             (str(tmp_path / "missing.nc"), "x.png", "no such file"),
             (inert_nc, "fig.jpgx", "must end in")]
    for path, out, words in cases:
        with pytest.raises(ParameterError) as e:
            P.plot_file(path, str(tmp_path / out))
        assert len(e.value.errors) == 1 and "\n" not in e.value.errors[0]
        assert words in e.value.errors[0]


def _labels(fig):
    return [a.get_xlabel() + " | " + a.get_ylabel() for a in fig.axes]


def test_paper_figures_panels_and_units(tmp_path, steady_files):
    inert, react, _, _ = steady_files
    f2 = P.fig2(inert)
    lab = " ".join(_labels(f2))
    assert len(f2.axes) == 4
    for unit in (r"$\xi$ (mm)", "(m/s)", "(MPa)", "(K)"):
        assert unit in lab
    f4 = P.fig4(inert)
    lab = " ".join(_labels(f4))
    for unit in ("grains/cm$^3$", "sites/cm$^3$", r"($\mu$m)", "GW/cm$^3$", r"$\hat{T}$ (K)"):
        assert unit in lab
    # the r_c panel shows r_c rising from r_c0 and the constant r_o above it
    ax_rc = f4.axes[2]
    rc_line, ro_line = ax_rc.lines[0], ax_rc.lines[1]
    assert np.nanmax(rc_line.get_ydata()) < ro_line.get_ydata()[0]
    f5, f6 = P.fig5(react), P.fig6(react)
    assert r"reaction progress, $\lambda$" in " ".join(_labels(f6))
    for i, f in enumerate((f2, f4, f5, f6)):
        out = P.save(f, str(tmp_path / f"f{i}.png"))
        assert is_png(out)
    # a file without the sphere fields cannot make Fig. 4: a one-line error
    with pytest.raises(ParameterError, match="T_hat"):
        P.fig4(inert.drop_vars(["T_hat", "lam_hat"]))


def test_hot_spot_mass_fraction_conserves_mass(steady_files):
    inert, _, _, _ = steady_files
    xi, edges, X = P.hot_spot_mass_fraction(inert)
    np.testing.assert_allclose(X.sum(axis=1), 1.0, rtol=1e-12)
    assert (X >= 0).all()
    # the hottest occupied bin contains the peak sphere temperature
    hot = edges[np.nonzero(X.sum(axis=0))[0].max() + 1]
    assert hot >= float(inert["T_hat"].max()) >= hot - 10.0
    # ahead of the wave the whole sphere is at T0
    cold = X[np.argmax(xi)]
    near_T0 = (edges[1:] > 299.0) & (edges[:-1] < 301.0)
    assert cold[near_T0].sum() == pytest.approx(1.0, abs=1e-12)


def test_fig7_panels_follow_the_sweeps(tmp_path):
    from meso_ddt.studies import open_sweeps
    sweeps = open_sweeps(synthetic_sweep(tmp_path / "s.nc"))
    fig = P.fig7(sweeps)
    visible = [a for a in fig.axes if a.get_visible() and a.axison]
    assert len(visible) == 2
    assert "contacts/grain" in visible[0].get_xlabel()
    assert r"($\mu$m)" in visible[1].get_xlabel()          # R drawn in micrometres
    curves = [l for l in visible[1].get_lines() if l.get_linestyle() != "None"]
    assert len(curves) == 2                                   # one line per PY_over_Y
    assert any(l.get_marker() == "x" for l in visible[0].get_lines())   # the failed point
    # the grid has no line at the baseline P_Y/Y = 3: its baseline star is
    # the file's threshold at the full baseline (sweep a, gamma = 12), at R = 25 um
    star, = [l for l in visible[1].get_lines() if l.get_marker() == "*"]
    a = sweeps["a"]
    assert star.get_xdata()[0] == pytest.approx(25.0)
    assert star.get_ydata()[0] == float(a["u_p_threshold"].sel(gamma=12.0))
    assert "R$ = 25" in star.get_label() and "$P_Y/Y$ = 3" in star.get_label()
    # the log R axis is labelled at the swept values, 10 and 25 um
    fig.canvas.draw()
    labels = {t.get_text() for t in visible[1].get_xticklabels() if t.get_text()}
    assert {"10", "25"} <= labels


def test_fig7_closures_draws_one_curve_per_file(tmp_path):
    from meso_ddt.studies import open_sweeps
    A = open_sweeps(synthetic_sweep(tmp_path / "A.nc"))
    B = open_sweeps(synthetic_sweep(tmp_path / "B.nc"))
    for name in ("a", "grid"):
        B[name]["u_p_threshold"] = 1.1 * B[name]["u_p_threshold"]
    fig = P.fig7_closures({"closure A": A, "closure B": B})
    visible = [a for a in fig.axes if a.get_visible() and a.axison]
    assert len(visible) == 2
    curves = [l for l in visible[0].get_lines() if l.get_linestyle() != "None"]
    assert len(curves) == 2                                   # one per file
    for line, sweeps in zip(curves, (A, B)):
        np.testing.assert_array_equal(line.get_ydata(), sweeps["a"]["u_p_threshold"].values)
    assert [l.get_label() for l in curves] == ["closure A", "closure B"]
    assert curves[0].get_color() != curves[1].get_color()
    assert sum(l.get_marker() == "x" for l in visible[0].get_lines()) == 2   # each file's failed point
    assert len([l for l in visible[1].get_lines() if l.get_linestyle() != "None"]) == 4   # 2 files x 2 PY_over_Y
    assert r"($\mu$m)" in visible[1].get_xlabel()
    assert is_png(P.save(fig, str(tmp_path / "f7c.png")))


def test_an_unwritable_figure_path_names_the_figure_ending(tmp_path, capsys):
    from meso_ddt.cli import main
    d = tmp_path / "fig.png"
    d.mkdir()
    ref = os.path.join(os.path.dirname(__file__), "data", "ref_steady_inert.nc")
    assert main(["plot", ref, "-o", str(d)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("is a directory: must be a file path ending in .png"), err
