"""Figures drawn from real (small) files of each kind (issue 12 §2): a
steady inert and a steady reactive solution, a steady sweep (Fig. 7), a
coupled transient run, a transient sweep (run-to-ignition map) and a tube
threshold. Each is drawn through the installed ``meso-ddt plot`` command
(a subprocess on this tree) and in-process through
:func:`meso_ddt.plotting.figure_for_file`, whose Figure is inspected: every
panel has labels with units and holds finite data, no axis carries an
offset text, and each figure shows what the issue asks of it."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.colors import LogNorm, to_rgba

from meso_ddt import plotting as P
from meso_ddt.output import result, write_netcdf
from helpers import TINY_TUBE

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PNG = b"\x89PNG\r\n\x1a\n"
UM, MM = 1e6, 1e3

# the tiny tube, stopped at its first ignition beyond 0.5 mm, frames every 0.25 us
RUN = TINY_TUBE + 'x_face = 5.0e-4\nstop = "beyond-face"\n[output]\nframe_every = 2.5e-7\n'
SWEEP = """title = "tiny Fig. 7"
[solver]
N = 20
tol = 1.0
[[sweep]]
name = "a"
label = "(a) contacts per grain"
values.gamma = [6, 12]
[[sweep]]
name = "grid"
label = "grain size x growth rate"
values.R = [10e-6, 25e-6]
values.PY_over_Y = [2.0, 3.0]
"""
TSWEEP = """title = "tiny run to ignition"
base = "run.toml"
[[sweep]]
name = "pop"
values."piston.u_p" = [30.0, 80.0, 120.0]
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """One small file of each kind, written by the package's own writers."""
    from meso_ddt.steady import solve
    from meso_ddt.transient import TubeRun
    d = tmp_path_factory.mktemp("figfiles")
    out = {}
    out["steady_inert"] = str(d / "inert.nc")
    write_netcdf(solve(85.6, inert=True, N=20), out["steady_inert"])
    out["steady_reactive"] = str(d / "react.nc")
    write_netcdf(solve(85.6, inert=False, N=20, T_cut=1500.0), out["steady_reactive"])
    (d / "run.toml").write_text(RUN)
    out["transient"] = str(d / "run.nc")
    TubeRun(str(d / "run.toml"), output=out["transient"], keep_frames=False).run()
    out.update(_study_files(d))         # dask.distributed is a dependency: no skip
    return out


def _study_files(d):
    """A steady sweep, a transient sweep and a tube threshold, run on one
    in-process (threaded) Dask worker: no worker processes to start."""
    from dask.distributed import Client, LocalCluster

    from meso_ddt.studies import run_sweeps
    from meso_ddt.studies.tube import tube_threshold
    (d / "sweep.toml").write_text(SWEEP)
    (d / "tsweep.toml").write_text(TSWEEP)
    out = {"sweep": str(d / "sweep.nc"), "transient_sweep": str(d / "tsweep.nc"),
           "tube_threshold": str(d / "tube.nc")}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl, \
            Client(cl) as c:
        run_sweeps(str(d / "sweep.toml"), out["sweep"], client=c, progress=False)
        run_sweeps(str(d / "tsweep.toml"), out["transient_sweep"], client=c, progress=False)
        tube_threshold(str(d / "run.toml"), lo=40.0, hi=80.0, tol=10.0, client=c, output=out["tube_threshold"],
                       progress=False)
    return out


def _need(files, kind):
    return files[kind]


# ----------------------------------------------------------------------
def data_axes(fig):
    """The figure's panels (not its colour bars, not the hidden ones)."""
    return [a for a in fig.axes if a.axison and a.get_visible() and not hasattr(a, "_colorbar")]


def finite_data(ax):
    """The finite values the panel draws: its lines' y data and its meshes'
    (unmasked) values."""
    vals = []
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        vals.append(y[np.isfinite(y)])
    for c in ax.collections:
        if isinstance(c, QuadMesh):
            a = np.ma.masked_invalid(c.get_array())
            vals.append(np.asarray(a.compressed(), dtype=float))
    return np.concatenate(vals) if vals else np.array([])


def check_figure(fig, n_panels=None):
    """Every panel has an x and a y label, a panel tag and finite data; no
    axis has an offset text (a power of ten belongs in the label)."""
    fig.canvas.draw()
    axes = data_axes(fig)
    if n_panels is not None:
        assert len(axes) == n_panels
    for a in axes:
        assert a.get_xlabel() and a.get_ylabel(), f"unlabelled panel {a.get_title(loc='left')!r}"
        assert a.get_title(loc="left").startswith("("), "panel without a tag"
        assert finite_data(a).size > 0, f"empty panel {a.get_title(loc='left')}"
        for axis in (a.xaxis, a.yaxis):
            assert axis.get_offset_text().get_text() == "", f"offset text on {a.get_ylabel()!r}"
    for cb in (a for a in fig.axes if hasattr(a, "_colorbar")):
        assert cb._colorbar.ax.get_ylabel(), "unlabelled colour bar"
    return axes


def panel(fig, tag):
    return next(a for a in data_axes(fig) if a.get_title(loc="left").startswith(f"({tag})"))


def legend_texts(ax):
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


def _y_range(patch):
    """(min, max) of a patch's y in data units (an axhspan: the band)."""
    y = patch.get_path().transformed(patch.get_patch_transform()).vertices[:, 1]
    return [y.min(), y.max()]


def mesh(ax):
    return next(c for c in ax.collections if isinstance(c, QuadMesh))


# ----------------------------------------------------------------------
KINDS = ["steady_inert", "steady_reactive", "sweep", "transient", "transient_sweep", "tube_threshold"]


def test_meso_ddt_plot_draws_each_kind(files, tmp_path):
    """``meso-ddt plot FILE -o FIG.png`` (the installed command, on this
    tree) for a file of each kind: exit 0, a PNG of a figure's size. The
    commands run at once."""
    exe = shutil.which("meso-ddt")
    cmd = [exe] if exe else [sys.executable, "-m", "meso_ddt.cli"]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]),
           "MPLBACKEND": "Agg"}
    procs = {}
    for kind in KINDS:
        if kind in files:
            out = str(tmp_path / f"{kind}.png")
            procs[kind] = (out, subprocess.Popen(cmd + ["plot", files[kind], "-o", out], env=env,
                                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for kind, (out, p) in procs.items():
        so, se = p.communicate(timeout=300)
        assert p.returncode == 0, f"{kind}: {se}"
        assert f"written {out}" in so
        with open(out, "rb") as fh:
            assert fh.read(8) == PNG
        assert os.path.getsize(out) > 20_000, f"{kind}: a near-empty figure"


def test_steady_inert_overview_and_fig4(files):
    import xarray as xr
    path = files["steady_inert"]
    fig = P.figure_for_file(path)
    axes = check_figure(fig, 9)
    assert all(a.get_xlabel() == r"$\xi$ (mm)" for a in axes)
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    r_o = float(ds.attrs["r_o"]) * UM
    # (g) T_hat(xi, r): smooth (a fine grid, many more columns than the
    # solver's records in the xi window shown, many more rows than radial
    # cells in the core shown) over the heated core, not out to r_o
    g = panel(fig, "g")
    assert g.get_ylim()[1] < 0.6 * r_o
    lo, hi = sorted(g.get_xlim())
    n_rec = int(np.count_nonzero((ds["xi"].values * MM >= lo) & (ds["xi"].values * MM <= hi)))
    n_cells = int(np.count_nonzero(ds["r"].values * UM <= g.get_ylim()[1]))
    assert n_rec >= 10 and n_cells >= 2
    rows, cols = mesh(g).get_array().shape
    assert cols >= 4 * n_rec and rows >= 4 * n_cells
    # (h) the hot-spot mass fraction over (xi, T_hat), with its own colour bar
    h = panel(fig, "h")
    assert h.get_ylabel() == r"$\hat{T}$ (K)"
    assert mesh(h).colorbar.ax.get_ylabel().startswith("mass fraction $X$")
    f4 = P.fig4(ds)
    check_figure(f4, 6)
    a, b, c = panel(f4, "a"), panel(f4, "b"), panel(f4, "c")
    assert "$10^{7}$ grains/cm$^3$" in a.get_ylabel()
    assert "$10^{7}$ sites/cm$^3$" in b.get_ylabel()
    n = a.get_lines()[0].get_ydata()
    assert 0.9 < n.min() < n.max() < 10.0                 # in units of 10^7 cm^-3
    assert c.get_yscale() == "log"
    rc = c.get_lines()[0].get_ydata()
    lo, hi = c.get_ylim()
    assert np.log(rc.max() / rc.min()) / np.log(hi / lo) > 0.25     # r_c's growth fills the panel


def test_mass_fraction_bins_are_centred_on_T0(files):
    import xarray as xr
    with xr.open_dataset(files["steady_inert"]) as ds:
        ds = ds.load()
    T0 = float(ds["T"].values[np.argmax(ds["xi"].values)])
    _, edges, X = P.hot_spot_mass_fraction(ds)
    centres = 0.5 * (edges[1:] + edges[:-1])
    i = int(np.argmin(np.abs(centres - T0)))
    assert centres[i] == pytest.approx(T0, abs=1e-9)
    # ahead of the wave all the material is at T0: one bin holds it all,
    # however T0 sits on the float grid (no jumping between two bins)
    assert X[-1, i] == pytest.approx(1.0, abs=1e-12)
    wiggle = 1e-9 * (-1.0) ** np.arange(ds.sizes["r"])          # T0 -+ rounding, cell by cell
    _, _, X2 = P.hot_spot_mass_fraction(ds.assign(T_hat=ds["T_hat"] + wiggle))
    assert X2[-1].max() == pytest.approx(1.0, abs=1e-12)


def test_steady_reactive_fig5_and_fig6(files):
    import xarray as xr
    with xr.open_dataset(files["steady_reactive"]) as ds:
        ds = ds.load()
    check_figure(P.figure_for_file(files["steady_reactive"]), 9)
    f5 = P.fig5(ds)
    check_figure(f5, 3)
    b = panel(f5, "b")
    m = mesh(b)
    assert isinstance(m.norm, LogNorm)
    cmap = m.get_cmap()
    white = to_rgba("white")
    # unreacted (masked or below the scale) is the background, not a clipped black rim
    assert cmap.get_bad() == pytest.approx(white) and cmap.get_under() == pytest.approx(white)
    top = cmap(1.0)
    assert 0.2126 * top[0] + 0.7152 * top[1] + 0.0722 * top[2] < 0.4     # the burnt core is dark
    assert b.get_ylim()[1] < float(ds.attrs["r_o"]) * UM
    f6 = P.fig6(ds)
    check_figure(f6, 2)
    lab = panel(f6, "b").get_ylabel()
    assert lab.startswith(r"reaction progress, $\lambda$")
    k = P._pow10(ds["lam"].values)
    assert (f"$10^{{{k}}}$" in lab) if k else lab == r"reaction progress, $\lambda$"


def test_sweep_fig7(files):
    from meso_ddt.studies import open_sweeps
    path = _need(files, "sweep")
    fig = P.figure_for_file(path)
    axes = check_figure(fig, 2)
    assert fig.get_suptitle() == "tiny Fig. 7 (N = 20 sphere cells, tol = 1 m/s)"     # the file's title, N stated
    a, grid = axes
    for ax in axes:
        texts = legend_texts(ax)
        assert any(t.startswith("experiment, 80-90 m/s") for t in texts)
        band = [p for p in ax.patches if np.allclose(_y_range(p), [80.0, 90.0])]
        assert band, "no 80-90 m/s band"
        stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert len(stars) == 1 and any(t.startswith("baseline") for t in texts)
        assert not any("_over_" in t for t in texts)                    # symbols, not variable names
    assert any(r"$\gamma$ = 12" in t for t in legend_texts(a))
    assert r"$P_Y/Y$ = 3" in " ".join(legend_texts(grid))
    assert grid.get_xscale() == "log"                                   # R
    # the baseline star sits on the threshold curve at gamma = 12
    sw = open_sweeps(path)
    star = next(ln for ln in a.get_lines() if ln.get_marker() == "*")
    assert star.get_xdata()[0] == 12.0
    assert star.get_ydata()[0] == pytest.approx(float(sw["a"]["u_p_threshold"].sel(gamma=12.0)))


def test_transient_run_figure(files):
    import xarray as xr
    path = files["transient"]
    fig = P.figure_for_file(path)
    axes = check_figure(fig, 4)
    with xr.open_dataset(path) as ds:
        ds = ds.drop_vars(["T_hat", "lam_hat"], errors="ignore").load()
    title = fig.get_suptitle()
    assert "ramp drive" in title and r"dx = 20 $\mu$m" in title and "bed 3 mm" in title
    a, c, d = panel(fig, "a"), panel(fig, "c"), panel(fig, "d")
    texts = legend_texts(a)
    assert "compaction front" in texts
    first = [t for t in texts if t.startswith("first ignition: cell")]
    assert first and f"cell {int(result(ds, 'first_ignition_cell'))}," in first[0]
    # the maps are interpolated between the frames: more rows than frames
    assert mesh(a).get_array().shape[0] > 2 * ds.sizes["t_frame"]
    # the hot-spot colours are those of the spheres not ignited
    ign = ds["sphere_state"].values == 2
    soon = np.vstack([ign[1:], np.zeros_like(ign[:1])])               # ignites by the next frame
    hot = np.where(ign | soon, np.nan, ds["T_hat_max"].values)
    assert mesh(c).norm.vmax == pytest.approx(np.nanmax(hot))
    assert all(a.get_ylabel() for a in axes)
    # (d) draws cells chosen from what happened: the first ignition's cell
    # (x0 to the cell size, dx = 20 um: three decimals of a mm), the first
    # beyond x_face, each curve a cell the front reached, no two alike
    d_texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    first, beyond = int(result(ds, "first_ignition_cell")), int(result(ds, "ignition_cell"))
    assert f"cell {first}, $x_0$ = {ds['x'].values[0, first] * MM:.3f} mm: first ignition" in d_texts
    assert any(t.startswith(f"cell {beyond},") and "beyond" in t for t in d_texts)
    cells = [int(t.split(",")[0].split()[1]) for t in d_texts if t.startswith("cell ")]
    assert 3 <= len(cells) <= 5 and np.isfinite(ds["t_arr"].values[cells]).all()
    curves = [ln.get_ydata() for ln in d.get_lines() if ln.get_label().startswith("cell ")]
    for i in range(len(curves)):
        for j in range(i):
            assert np.nanmax(np.abs(curves[i] - curves[j])) > 10.0      # no overlapping flat lines
    assert all(np.nanmax(y) - y[0] > 50.0 for y in curves)              # each was heated by the wave


def test_transient_sweep_pop_plot(files):
    path = _need(files, "transient_sweep")
    fig = P.figure_for_file(path)
    axes = check_figure(fig, 2)
    assert fig.get_suptitle().startswith("tiny run to ignition")
    x, t = axes
    assert x.get_xlabel() == r"piston speed, $u_p$ (m/s)"
    assert "(mm)" in x.get_ylabel() and r"($\mu$s)" in t.get_ylabel()
    assert x.get_xscale() == x.get_yscale() == "log"


def test_tube_threshold_figure(files):
    import xarray as xr
    path = _need(files, "tube_threshold")
    fig = P.figure_for_file(path)
    axes = check_figure(fig, 3)                 # the runs, the last rounds zoomed, x0
    with xr.open_dataset(path) as ds:
        thr = float(ds["u_p_threshold"])
    assert all(a.get_xlabel() == r"piston speed, $u_p$ (m/s)" for a in axes)
    assert any(t.get_text().startswith(f"threshold {thr:.3f}") for t in fig.legends[0].get_texts())
    assert r"dx = 20 $\mu$m" in fig.get_suptitle()


# ----------------------------------------------------------------------
STEADY_RESULTS = ("D", "phi_f", "P_s_f", "r_o", "inert", "ignited", "T_hat_peak", "t_front", "xi_peak")
RUN_RESULTS = ("ignited", "first_ignition_cell", "first_ignition_time", "first_ignition_x0", "ignition_cell",
               "ignition_time", "ignition_x0", "phi_f", "D_measured")


def as_old_schema(ds):
    """``ds`` in the file layout before issue 12 \u00a71: every scalar result a
    global attribute (not a 0-d variable) and the steady particle time
    ``t`` (not ``t_particle``). Readers still take such files through
    :func:`meso_ddt.output.result`."""
    ds = ds.copy()
    for name in [k for k in ds.data_vars if ds[k].ndim == 0]:
        ds.attrs[name] = ds[name].item()
        ds = ds.drop_vars(name)
    if "t_particle" in ds:
        ds = ds.rename({"t_particle": "t"})
    return ds


def test_figures_read_results_as_variables_or_attributes(files, tmp_path):
    """The merge contract with the schema change: results are read through
    output.result, so a file in the old layout, its results as global
    attributes, draws the same figure (the same labels, titles and
    legends) as the file as written, its results 0-d variables."""
    import xarray as xr
    for kind, results in (("steady_inert", STEADY_RESULTS), ("steady_reactive", STEADY_RESULTS),
                          ("transient", RUN_RESULTS)):
        with xr.open_dataset(files[kind]) as ds:
            ds = ds.load()
        results = [k for k in results if k != "r_o" and k != "inert"]     # settings: attributes in both
        assert all(k in ds.variables and ds[k].ndim == 0 and k not in ds.attrs for k in results), kind
        old = str(tmp_path / f"{kind}_old.nc")
        write_netcdf(as_old_schema(ds), old)
        with xr.open_dataset(old) as check:
            assert not any(k in check.variables for k in results) and all(k in check.attrs for k in results)
            assert "t_particle" not in check.variables
        new_fig, old_fig = P.figure_for_file(files[kind]), P.figure_for_file(old)
        check_figure(old_fig)
        assert old_fig.get_suptitle() == new_fig.get_suptitle()
        for a, b in zip(data_axes(new_fig), data_axes(old_fig), strict=True):
            assert (a.get_xlabel(), a.get_ylabel(), a.get_title(loc="right")) == \
                (b.get_xlabel(), b.get_ylabel(), b.get_title(loc="right"))
            assert legend_texts(a) == legend_texts(b)


def test_bimodal_figure(tmp_path):
    """A sweep file over fine_fraction alone draws fig_bimodal: one panel,
    a curve per partition rule in percent, the experiment band, failures
    marked (docs/size_classes.md)."""
    import xarray as xr
    from meso_ddt.figures.sweeps import fig_bimodal, is_bimodal
    f = np.array([0.0, 0.5, 1.0])
    sweeps = {"/": xr.Dataset(attrs={"title": "bimodal"})}
    for name, thr, err in (("mass", [48.9, 48.9, 247.1], ["", "", ""]),
                           ("surface", [48.9, np.nan, 247.1], ["", "SteadySolverError: x", ""])):
        sweeps[name] = xr.Dataset({"u_p_threshold": ("fine_fraction", np.array(thr)),
                                   "error": ("fine_fraction", np.array(err, dtype=object))},
                                  coords={"fine_fraction": f}, attrs={"label": f"partition = {name}"})
    assert is_bimodal(sweeps)
    fig = fig_bimodal(sweeps)
    (a,) = check_figure(fig, 1)
    texts = legend_texts(a)
    assert "partition = mass" in texts and "partition = surface: failed" in texts
    assert any(t.startswith("experiment, 80-90 m/s") for t in texts)
    assert np.array_equal(a.get_lines()[0].get_xdata(), [0.0, 50.0, 100.0])        # percent
    P.save(fig, str(tmp_path / "bimodal.png"))


# ----------------------------------------------------------------------
# what a reader sees (issue 20 section 4): legends that name only what
# shows and cover no data, marks inside the frame, labelled log axes
def _bbox_data(ax, artist):
    """An artist's extent in the data coordinates of ``ax``."""
    ax.figure.canvas.draw()
    return artist.get_window_extent().transformed(ax.transData.inverted())


def _shows(ax, handle, label):
    """Whether the artist behind a legend entry shows in ``ax``: a line or
    marker with a finite point in view; the grey of frozen spheres: masked
    cells of the map below its last row (wider than the last frame)."""
    if label.startswith("ignited, frozen"):
        z = np.ma.masked_invalid(mesh(ax).get_array())
        return bool(np.ma.getmaskarray(z)[:-2].any())
    lines = [ln for ln in ax.get_lines() if ln.get_label() == label] or \
        [ln for ln in ax.get_lines() if ln.get_label().startswith(label.split(":")[0])]
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    for ln in lines:
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if ln.get_transform() != ax.transData:        # on an axis (crosses): x in data units
            return bool(np.isfinite(x).any())
        if np.any(np.isfinite(x) & np.isfinite(y) & (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)):
            return True
    return False


def test_transient_legends_and_marks_show_what_they_name(files):
    fig = P.figure_for_file(files["transient"])
    fig.canvas.draw()
    a, c = panel(fig, "a"), panel(fig, "c")
    import xarray as xr
    with xr.open_dataset(files["transient"]) as ds:
        t_end, x_front, t = float(ds.t_frame[-1]) * 1e6, ds.x_front.values * MM, ds.t_frame.values * 1e6
    for ax in (a, c):
        leg = ax.get_legend()
        for h, txt in zip(leg.legend_handles, leg.get_texts()):
            assert _shows(ax, h, txt.get_text()), txt.get_text()
        # the legend sits where the wave never was: right of the front over its time span
        box = _bbox_data(ax, leg)
        assert np.all(x_front[t <= box.y1] < box.x0)
    # the ignition stars (at the last frame: the run stops there) inside the frame, whole
    for ln in (ln for ln in a.get_lines() if ln.get_marker() in ("*", "P")):
        box = _bbox_data(a, ln)
        assert a.get_ylim()[1] >= box.y1 and ln.get_ydata()[0] <= t_end
    assert a.get_ylim()[1] > t_end


def test_frame_times_are_the_cadence(files):
    """Frames are written at multiples of frame_every to round-off, and
    their times are those multiples as written (2.5e-07, 7.5e-07, not
    7.499999999999999e-07); the last frame, at the run's stop, is as it is."""
    import xarray as xr
    with xr.open_dataset(files["transient"]) as ds:
        t = ds.t_frame.values
    every = 2.5e-7
    on = t[:-1]
    assert np.array_equal(on, [float(f"{k * every:.12g}") for k in range(on.size)])
    assert all(len(repr(float(v))) <= 8 for v in on)
    from meso_ddt.transient.tuberun import on_cadence
    assert on_cadence(10 * 1e-6, 1e-6) == 1e-05 and on_cadence(2.07e-6, 2.5e-7) == 2.07e-6


def test_log_axes_are_labelled_and_no_point_on_a_corner(files):
    fig = P.figure_for_file(files["transient_sweep"])
    fig.canvas.draw()
    for ax in data_axes(fig):
        labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()
                  and ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
        assert len(labels) >= 3, labels                      # 30 to 120 m/s: 30, 50, 70, 100
        lo, hi = ax.get_xlim()
        for ln in ax.get_lines():
            x = np.asarray(ln.get_xdata(), float)
            if ln.get_linestyle() == "None" and x.size:
                assert np.all((x > lo * 1.01) & (x < hi / 1.01))


def test_tube_threshold_rounds_and_final_bracket_show(files):
    import xarray as xr
    fig = P.figure_for_file(files["tube_threshold"])
    fig.canvas.draw()
    a, b = panel(fig, "a"), panel(fig, "b")
    with xr.open_dataset(files["tube_threshold"]) as ds:
        rounds, lo, hi = ds["round"].values, float(ds.u_p_lo), float(ds.u_p_hi)
    # the rounds are an axis (no number labels to overlap)
    assert a.get_ylabel() == "k-section round" and not a.texts
    assert {int(v) for v in a.get_yticks()} == set(rounds.tolist())
    # the final bracket is in the legend, and its band is wide enough to see where drawn
    texts = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert any(t.startswith("final bracket") for t in texts)
    band = next(p for p in b.patches if np.allclose(sorted(_bbox_data(b, p).intervalx), [lo, hi]))
    assert band.get_window_extent().width >= 0.02 * b.get_window_extent().width


def test_steady_titles_say_reactive_and_the_outcome(files):
    import xarray as xr
    for kind in ("steady_inert", "steady_reactive"):
        title = P.figure_for_file(files[kind]).get_suptitle()
        with xr.open_dataset(files[kind]) as ds:
            ignited = int(ds.ignited)
        if kind == "steady_inert":
            assert ", inert:" in title
        else:
            assert ("reactive, ignited at" if ignited else "reactive, no ignition") in title


def test_every_file_kind_has_short_long_names_and_no_cf_errors(files, tmp_path):
    """xarray's own plots show long_name: a short label (docs/output.md),
    the sentence in the comment; and the CF checker still finds no error,
    on a file of each kind written with these attributes."""
    import netCDF4

    from helpers import cf_errors, group_as_file
    from meso_ddt.output import LONG_NAME_MAX
    paths = []
    for kind, path in files.items():
        with netCDF4.Dataset(path) as nc:
            groups = list(nc.groups)
        paths += [group_as_file(path, g, tmp_path / f"{kind}_{g}.nc") for g in groups] or [path]
    for path in paths:
        with netCDF4.Dataset(path) as nc:
            for name, v in nc.variables.items():
                assert 0 < len(v.long_name) <= LONG_NAME_MAX, (path, name, v.long_name)
                if "comment" in v.ncattrs():
                    assert len(v.comment) > len(v.long_name), (path, name)
        assert cf_errors(path) == [], path


def test_tube_threshold_sweep_figure(tmp_path):
    """A transient threshold sweep (runs/melting_tube.toml) draws each
    option's tube threshold with its final bracket, a point that did not
    ignite up to the bracket's top as an open triangle there, the
    experiment band; not the run-to-ignition map (whose points would all
    read 'no ignition')."""
    import xarray as xr
    from meso_ddt.figures.studies import is_tube_threshold_sweep, tube_thresholds
    sweeps = {"/": xr.Dataset(attrs={"title": "melting"})}
    for name, thr, lo, hi, err in (("off", 85.55, 85.54, 85.57, ""), ("latent", 94.19, 94.18, 94.21, ""),
                                   ("cap", np.nan, np.nan, np.nan, "ParameterError: hi = 110 m/s does not ignite")):
        sweeps[name] = xr.Dataset({k: ("R", np.array([v])) for k, v in
                                   (("u_p_threshold", thr), ("u_p_lo", lo), ("u_p_hi", hi))} |
                                  {"error": ("R", np.array([err], dtype=object))}, coords={"R": [25e-6]},
                                  attrs={"study": "transient", "threshold": 1, "label": f"rule {name}",
                                         "settings": "[solver]\nhi = 110.0\n"})
    assert is_tube_threshold_sweep(sweeps)
    (a,) = check_figure(tube_thresholds(sweeps), 1)
    texts = legend_texts(a)
    assert "tube threshold (final bracket)" in texts and "no ignition up to the bracket's top" in texts
    assert [t.get_text() for t in a.get_xticklabels()] == ["rule off", "rule latent", "rule cap"]
    tri = next(ln for ln in a.get_lines() if ln.get_marker() == "^")
    assert list(tri.get_xdata()) == [2.0] and list(tri.get_ydata()) == [110.0]
    assert a.get_ylim()[1] > 110.0
    sweeps["off"].attrs["threshold"] = 0
    assert not is_tube_threshold_sweep(sweeps)
