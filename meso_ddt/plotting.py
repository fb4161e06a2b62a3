"""The paper's figures from meso_ddt output (matplotlib, Agg canvas, PNG).

* :func:`fig2` - bulk wave: phi, u, P_s, T (paper Fig. 2, inert steady file)
* :func:`fig4` - localized heating, inert: n, n_c, r_c, S_hat, T_hat(xi, r),
  hot-spot mass fraction (Fig. 4)
* :func:`fig5` - reactive: T_hat(xi, r), lam_hat(xi, r), mass fraction (Fig. 5)
* :func:`fig6` - reactive: bulk T and lam (Fig. 6)
* :func:`fig7` - thresholds of a sweep file, one panel per sweep (Fig. 7)
* :func:`fig7_closures` - Fig. 7 of several sweep files (e.g. closures A
  and B) overlaid, one curve per file in each panel
* :func:`fig_steady` - overview of any steady file (what ``plot_file`` draws)
* :func:`fig_transient` - x-t diagrams and hot-spot history of a transient file
* :func:`figure_for_file` - the Figure ``meso-ddt plot`` draws for a steady,
  transient, sweep or tube-threshold file; :func:`plot_file` saves it

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas,
so importing this module never changes the pyplot backend.

Hot-spot mass fraction (Figs. 4f, 5c): at each xi, the mass fraction of the
localization sphere whose ``T_hat`` lies in each 10 K interval (intervals
centred on T0, the sphere is uniform in density, so mass fraction = volume
fraction of the radial cells), drawn as a map over (xi, T_hat) on a log
colour scale. The T_hat(xi, r) and lam_hat(xi, r) maps are resampled on a
fine grid (linear between the solver's records) over the heated core
(:func:`core_radius`, a few um of r_o).

Scalar results are read with :func:`meso_ddt.output.result` (a 0-d
variable, or a global attribute in older files); settings (drive, dx, ...)
are global attributes.
"""
from __future__ import annotations

import os
import warnings

import matplotlib as mpl
import matplotlib.patches  # noqa: F401  (mpl.patches)
import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib import ticker
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from .output import result, scalars
from .params import ParameterError
from .records import IgnitionRecord

FORMATS = (".png", ".pdf", ".svg")
MM, UM, US, MPA = 1e3, 1e6, 1e6, 1e-6
PER_CM3 = 1e-6          # m-3 -> cm-3
GW_CM3 = 1e-15          # W m-3 -> GW cm-3
PARAM_LABELS = {
    "gamma": (r"contacts/grain, $\gamma$", 1.0),
    "Pc_over_Y": (r"$P_c/Y$", 1.0),
    "PY_over_Y": (r"$P_Y/Y$", 1.0),
    "R": (r"grain radius, $R$ ($\mu$m)", UM),
    "phi0": (r"initial solid volume fraction, $\phi_0$", 1.0),
    "mu_c": (r"compaction viscosity, $\mu_c$ (kg/(m s))", 1.0),
    "k": (r"thermal conductivity, $k$ (W/(m K))", 1.0),
    "T0": (r"initial temperature, $T_0$ (K)", 1.0),
}


# ----------------------------------------------------------------------
def _fig(nrows, ncols, w=4.2, h=3.2):
    fig = Figure(figsize=(w * ncols, h * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    return fig, axes


def _tag(ax, letter):
    ax.set_title(f"({letter})", loc="left", fontsize="medium")


def _xi_window(ds):
    """xi range (mm) that shows the compaction zone and the cooling behind it."""
    xi = ds["xi"].values
    phi = ds["phi"].values
    phi0, phif = phi[np.argmax(xi)], float(result(ds, "phi_f", phi.max()))
    rise = (phi - phi0) / max(phif - phi0, 1e-30)
    done = xi[rise > 0.999]
    right = float(xi.max())
    left = float(done.max()) if done.size else float(xi.min())
    left = max(float(xi.min()), right + 1.5 * (left - right))
    return left * MM, right * MM


def _xi_axis(ax, ds):
    ax.set_xlim(*_xi_window(ds))
    ax.set_xlabel(r"$\xi$ (mm)")


def _pow10(values):
    """The power of ten of the largest |value| (0 for none or all zero)."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    return int(np.floor(np.log10(v.max()))) if v.size else 0


def _unit_label(quantity, unit="", k=0):
    """'quantity (10^k unit)': a power of ten goes into the label, never an
    offset text over the axis."""
    inner = " ".join(s for s in ((f"$10^{{{k}}}$" if k else ""), unit) if s)
    return f"{quantity} ({inner})" if inner else quantity


def _plain(ax, axis="y"):
    """No offset or scientific-notation text on a linear axis."""
    ax.ticklabel_format(axis=axis, style="plain", useOffset=False)


class _LogLabels(ticker.Formatter):
    """Tick labels of a log axis as plain numbers (5, 10, 20, not 10^1):
    the decades and, over less than two decades, the 2 and 5 (over less
    than one, every minor tick)."""

    def __init__(self, minor=False):
        self.minor = minor

    def __call__(self, v, pos=None):
        if not v > 0:
            return ""
        k = np.floor(np.log10(v) + 1e-9)
        m = v / 10.0 ** k
        if not self.minor:
            return f"{v:g}" if np.isclose(m, 1.0) else ""
        lo, hi = sorted(self.axis.get_view_interval()) if self.axis is not None else (1.0, 1e9)
        span = np.log10(hi / lo) if lo > 0 else 9.0
        if span < 1.0 or (span < 2.0 and any(np.isclose(m, s) for s in (2.0, 5.0))):
            return f"{v:.3g}"
        return ""


def _log_labels(axis):
    """Plain-number labels (:class:`_LogLabels`) on the log ``axis``
    (an ``Axes.xaxis`` or ``yaxis``)."""
    axis.set_major_formatter(_LogLabels())
    axis.set_minor_formatter(_LogLabels(minor=True))
    xy = axis.axis_name
    rc = mpl.rcParams
    axis.set_tick_params(which="minor", pad=rc[f"{xy}tick.major.size"] + rc[f"{xy}tick.major.pad"]
                         - rc[f"{xy}tick.minor.size"])      # minor labels level with the major ones


def _line(ax, ds, var, scale, quantity, unit="", pow10=False):
    """``var`` (times ``scale``) against xi (mm); with ``pow10`` the power
    of ten of the data is taken into the label (e.g. 10^7 grains/cm^3)."""
    y = ds[var].values * scale
    k = _pow10(y) if pow10 else 0
    ax.plot(ds["xi"].values * MM, y / 10.0 ** k, "k-", lw=1.3)
    ax.set_ylabel(_unit_label(quantity, unit, k))
    _plain(ax)
    _xi_axis(ax, ds)


def _need(ds, names, what):
    missing = [n for n in names if n not in ds.variables]
    if missing:
        raise ParameterError([f"{what} needs variable(s) {', '.join(missing)}, which the file lacks"])


def _r_o(ds):
    r = ds["r"].values
    return float(result(ds, "r_o", r[-1] + 0.5 * (r[-1] - r[-2])))


def _faces(ds):
    return np.linspace(0.0, _r_o(ds), ds["r"].size + 1)


def _T0(ds):
    """The initial temperature (K): the bulk T ahead of the wave."""
    if "T" in ds:
        return float(ds["T"].values[np.argmax(ds["xi"].values)])
    return float(np.nanmin(ds["T_hat"].values))


def _on_xi(ds, values, grid):
    """``values`` (first axis along the file's xi) linearly interpolated onto
    the xi ``grid`` (m)."""
    xi = ds["xi"].values
    order = np.argsort(xi, kind="stable")
    xi, v = xi[order], np.asarray(values)[order]
    j = np.clip(np.searchsorted(xi, grid) - 1, 0, xi.size - 2)
    dx = xi[j + 1] - xi[j]
    s = np.clip((grid - xi[j]) / np.where(dx > 0, dx, 1.0), 0.0, 1.0)
    s = s.reshape(s.shape + (1,) * (v.ndim - 1))
    return v[j] * (1.0 - s) + v[j + 1] * s


def _on_r(ds, values, r):
    """Radial profiles ``values`` (..., n_r) linearly interpolated between
    the cell centres onto the radii ``r`` (m; constant inside the first
    and last centres)."""
    rc = ds["r"].values
    k = np.clip(np.searchsorted(rc, r) - 1, 0, rc.size - 2)
    a = np.clip((r - rc[k]) / (rc[k + 1] - rc[k]), 0.0, 1.0)
    return values[..., k] * (1.0 - a) + values[..., k + 1] * a


def core_radius(ds, frac=0.05):
    """The radius (m) of the heated core that the T_hat(xi, r) maps show:
    1.2 times the largest r whose temperature rise above T0 reaches
    ``frac`` of the peak rise anywhere on the path, at least 1.5 r_c (its
    largest), rounded up to a whole micrometre (to 1, 2 or 5 x 10^k um
    below 1 um), at most r_o."""
    rise = np.nanmax(ds["T_hat"].values, axis=0) - _T0(ds)
    r = ds["r"].values
    hot = r[rise >= frac * max(float(np.nanmax(rise)), 1e-30)]
    want = 1.2 * (float(hot.max()) if hot.size else r[-1])
    if "r_c" in ds:
        want = max(want, 1.5 * float(np.nanmax(ds["r_c"].values)))
    want *= UM
    if want >= 1.0:
        nice = np.ceil(want - 1e-9)
    else:
        k = np.floor(np.log10(want))
        nice = min(m * 10.0 ** k for m in (1.0, 2.0, 5.0, 10.0) if m * 10.0 ** k >= want * (1 - 1e-9))
    return min(nice / UM, _r_o(ds))


def _map(ax, fig, ds, var, scale, label, cmap="inferno", log=False, n_xi=600, n_r=200):
    """``var``(xi, r) on a fine regular grid (linear between the solver's
    records and the radial cell centres, so no stripes of the raw points)
    over the xi window and the heated core (:func:`core_radius`); r_c(xi)
    as a dashed line. A log colour scale (``log``) spans six decades below
    the maximum; values below it (unreacted) take the background colour."""
    lo, hi = _xi_window(ds)
    grid = np.linspace(lo / MM, hi / MM, n_xi)
    r_max = core_radius(ds)
    rf = np.linspace(0.0, r_max, n_r)
    z = _on_r(ds, _on_xi(ds, ds[var].values * scale, grid), rf).T
    if log:
        cm = mpl.colormaps[cmap].with_extremes(under="white", bad="white")
        vmax = float(np.nanmax(z))
        z = np.ma.masked_less_equal(z, 0.0)
        kw = {"norm": LogNorm(vmin=vmax * 1e-6, vmax=vmax), "cmap": cm}
    else:
        kw = {"cmap": cmap}
    m = ax.pcolormesh(grid * MM, rf * UM, z, shading="nearest", rasterized=True, **kw)
    fig.colorbar(m, ax=ax, label=label, extend="min" if log else "neither")
    if "r_c" in ds:
        ax.plot(ds["xi"].values * MM, ds["r_c"].values * UM, "--", color="0.6" if log else "w",
                lw=0.9, label=r"$r_c$")
        ax.legend(loc="upper left", fontsize="x-small", framealpha=0.6)
    ax.set_ylim(0.0, r_max * UM)
    ax.set_ylabel(r"$r$ ($\mu$m)")
    ax.set_title(rf"$r_o$ = {_r_o(ds) * UM:.2f} $\mu$m", loc="right", fontsize="small")
    _xi_axis(ax, ds)
    return m


def _lam_map(ax, fig, ds):
    """lam_hat(xi, r) on a log scale: light (barely reacted) to dark (burnt),
    so the reacted core stands out from the white unreacted background."""
    if not np.nanmax(ds["lam_hat"].values) > 0:
        return _map(ax, fig, ds, "lam_hat", 1.0, r"$\hat{\lambda}$", cmap="YlGnBu")
    return _map(ax, fig, ds, "lam_hat", 1.0, r"$\hat{\lambda}$", cmap="YlGnBu", log=True)


def hot_spot_mass_fraction(ds, dT=10.0, n_xi=600, window=None, T0=None):
    """Mass fraction X of sphere material with T_hat in each ``dT`` interval,
    on ``n_xi`` evenly spaced xi (the T_hat profiles are interpolated
    linearly in xi between the solver's records, over ``window`` (m), by
    default the whole path). The intervals are centred on ``T0`` (default
    the bulk T ahead of the wave), so the unheated material lies in one
    interval, [T0 - dT/2, T0 + dT/2). Returns (xi (m), bin edges (K), X of
    shape (n_xi, n_bins))."""
    xi = ds["xi"].values
    lo_x, hi_x = window if window is not None else (xi.min(), xi.max())
    grid = np.linspace(lo_x, hi_x, n_xi)
    Tg = _on_xi(ds, ds["T_hat"].values, grid)
    # T_hat piecewise linear in r between the cell centres, on fine shells,
    # so that the distribution is not a comb of single radial cells
    f = _faces(ds)
    ff = np.linspace(0.0, f[-1], 20 * ds["r"].size + 1)
    w = np.diff(ff ** 3) / ff[-1] ** 3
    Tf = _on_r(ds, Tg, 0.5 * (ff[1:] + ff[:-1]))
    T0 = _T0(ds) if T0 is None else float(T0)
    base = T0 - 0.5 * dT
    lo = base + np.floor((np.nanmin(Tf) - base) / dT) * dT
    hi = base + (np.floor((np.nanmax(Tf) - base) / dT) + 1) * dT
    n = int(min(max(round((hi - lo) / dT), 1), 400))
    edges = lo + dT * np.arange(n + 1)
    idx = np.clip(np.floor((Tf - lo) / dT).astype(int), 0, n - 1) + n * np.arange(n_xi)[:, None]
    X = np.bincount(idx.ravel(), weights=np.broadcast_to(w, Tf.shape).ravel(),
                    minlength=n * n_xi).reshape(n_xi, n)
    return grid, edges, X


def _mass_fraction(ax, fig, ds, dT=10.0):
    lo, hi = _xi_window(ds)
    grid, edges, X = hot_spot_mass_fraction(ds, dT=dT, window=(lo / MM, hi / MM))
    dx = grid[1] - grid[0]
    xe = np.append(grid - 0.5 * dx, grid[-1] + 0.5 * dx) * MM
    m = ax.pcolormesh(xe, edges, np.ma.masked_less_equal(X.T, 0.0), shading="flat",
                      norm=LogNorm(vmin=1e-6, vmax=1.0), cmap="viridis", rasterized=True)
    fig.colorbar(m, ax=ax, label=rf"mass fraction $X$ (per {dT:g} K)", extend="min")
    ax.set_ylabel(r"$\hat{T}$ (K)")
    ax.set_title(rf"bins centred on $T_0$ = {_T0(ds):.0f} K", loc="right", fontsize="small")
    _xi_axis(ax, ds)


def _title(fig, ds, what):
    a = ds.attrs
    fig.suptitle(f"{what}: $u_p$ = {float(a.get('u_p', np.nan)):.4g} m/s, "
                 f"D = {float(result(ds, 'D', np.nan)):.1f} m/s, {a.get('solid', '')}"
                 + (", ignited" if int(result(ds, "ignited", 0)) else ""), fontsize="medium")


def _rc_panel(ax, ds):
    """r_c (and r_o) on a log axis, so that the growth of r_c is not
    squashed under r_o."""
    x = ds["xi"].values * MM
    rc = ds["r_c"].values * UM
    ax.semilogy(x, rc, "k-", lw=1.3, label=r"$r_c$")
    top = float(np.nanmax(rc))
    if "r_o" in ds.attrs or "r_o" in ds.variables:
        r_o = float(result(ds, "r_o")) * UM
        ax.axhline(r_o, color="0.4", ls="--", label=r"$r_o$")
        top = max(top, r_o)
    ax.set_ylim(0.7 * float(np.nanmin(rc)), 1.4 * top)
    _log_labels(ax.yaxis)
    ax.set_ylabel(r"radius ($\mu$m)")
    ax.legend(loc="center left", fontsize="small")
    _xi_axis(ax, ds)


# ----------------------------------------------------------------------
# steady figures
def fig2(ds) -> Figure:
    """Paper Fig. 2: bulk (a) phi, (b) u, (c) P_s, (d) T through the wave."""
    _need(ds, ["phi", "u", "P_s", "T"], "Fig. 2")
    fig, ax = _fig(2, 2)
    _line(ax[0], ds, "phi", 1.0, r"solid volume fraction, $\phi$")
    _line(ax[1], ds, "u", 1.0, r"velocity, $u$", "m/s")
    _line(ax[2], ds, "P_s", MPA, r"pressure, $P_s$", "MPa")
    _line(ax[3], ds, "T", 1.0, r"temperature, $T$", "K")
    for a, t in zip(ax, "abcd"):
        _tag(a, t)
    _title(fig, ds, "Bulk compaction wave")
    return fig


def fig4(ds) -> Figure:
    """Paper Fig. 4: (a) n, (b) n_c, (c) r_c (and r_o), (d) S_hat,
    (e) T_hat(xi, r), (f) hot-spot mass fraction."""
    _need(ds, ["n", "n_c", "r_c", "S_hat", "T_hat"], "Fig. 4")
    fig, ax = _fig(3, 2)
    _line(ax[0], ds, "n", PER_CM3, r"grain density, $n$", "grains/cm$^3$", pow10=True)
    _line(ax[1], ds, "n_c", PER_CM3, r"site density, $n_c$", "sites/cm$^3$", pow10=True)
    _rc_panel(ax[2], ds)
    _line(ax[3], ds, "S_hat", GW_CM3, r"heating rate, $\hat{S}$", "GW/cm$^3$")
    _map(ax[4], fig, ds, "T_hat", 1.0, r"$\hat{T}$ (K)")
    _mass_fraction(ax[5], fig, ds)
    for a, t in zip(ax, "abcdef"):
        _tag(a, t)
    _title(fig, ds, "Localized heating")
    return fig


def fig5(ds) -> Figure:
    """Paper Fig. 5: (a) T_hat(xi, r), (b) lam_hat(xi, r), (c) mass fraction."""
    _need(ds, ["T_hat", "lam_hat"], "Fig. 5")
    fig, ax = _fig(1, 3, w=4.6)
    _map(ax[0], fig, ds, "T_hat", 1.0, r"$\hat{T}$ (K)")
    _lam_map(ax[1], fig, ds)
    _mass_fraction(ax[2], fig, ds)
    for a, t in zip(ax, "abc"):
        _tag(a, t)
    _title(fig, ds, "Heating and reaction")
    return fig


def fig6(ds) -> Figure:
    """Paper Fig. 6: bulk (a) temperature, (b) reaction progress."""
    _need(ds, ["T", "lam"], "Fig. 6")
    fig, ax = _fig(1, 2)
    _line(ax[0], ds, "T", 1.0, r"temperature, $T$", "K")
    _line(ax[1], ds, "lam", 1.0, r"reaction progress, $\lambda$", pow10=True)
    for a, t in zip(ax, "ab"):
        _tag(a, t)
    _title(fig, ds, "Bulk temperature and reaction")
    return fig


def fig_steady(ds) -> Figure:
    """Overview of a steady file: bulk wave, localization, hot spot."""
    inert = int(result(ds, "inert", 1))
    fig, ax = _fig(3, 3, w=4.0, h=3.0)
    _line(ax[0], ds, "phi", 1.0, r"$\phi$")
    _line(ax[1], ds, "P_s", MPA, r"$P_s$", "MPa")
    _line(ax[2], ds, "T", 1.0, r"$T$", "K")
    _line(ax[3], ds, "r_c", UM, r"$r_c$", r"$\mu$m")
    _line(ax[4], ds, "S_hat", GW_CM3, r"$\hat{S}$", "GW/cm$^3$")
    _line(ax[5], ds, "T_hat_centre", 1.0, r"centre $\hat{T}$", "K")
    if "T_hat" in ds:
        _map(ax[6], fig, ds, "T_hat", 1.0, r"$\hat{T}$ (K)")
        if inert or "lam_hat" not in ds:
            _mass_fraction(ax[7], fig, ds)
        else:
            _lam_map(ax[7], fig, ds)
    else:
        for a in ax[6:8]:
            a.set_axis_off()
    if inert:
        _line(ax[8], ds, "u", 1.0, r"$u$", "m/s")
    else:
        _line(ax[8], ds, "lam", 1.0, r"$\lambda$", pow10=True)
    for a, t in zip(ax, "abcdefghi"):
        _tag(a, t)
    _title(fig, ds, "Steady compaction wave" + (" (inert)" if inert else ""))
    return fig


# ----------------------------------------------------------------------
# sweeps
EXPERIMENT = (80.0, 90.0)      # m/s: piston speeds that first trigger explosion in DDT tubes [16, 22]
SYMBOLS = {                    # name: (symbol, unit) of a legend entry, in the PARAM_LABELS scale
    "gamma": (r"$\gamma$", ""), "Pc_over_Y": (r"$P_c/Y$", ""), "PY_over_Y": (r"$P_Y/Y$", ""),
    "R": (r"$R$", r"$\mu$m"), "phi0": (r"$\phi_0$", ""), "mu_c": (r"$\mu_c$", "kg/(m s)"),
    "k": (r"$k$", "W/(m K)"), "T0": (r"$T_0$", "K"),
}


def _param_label(name):
    return PARAM_LABELS.get(name, (name, 1.0))


def _param_value(name, value):
    """'P_Y/Y = 2', 'R = 25 um': a parameter value as a legend shows it."""
    sym, unit = SYMBOLS.get(name, (name, ""))
    v = float(value) * _param_label(name)[1]
    return f"{sym} = {v:g}" + (f" {unit}" if unit else "")


def sweep_baseline(ds):
    """The baseline value (SI) of each of a sweep's parameters: the sweep's
    ``baseline`` Params changes over the defaults ({} where unknown)."""
    from .params import DEFAULT
    from .tomlio import embedded
    try:
        base = DEFAULT.replace(**embedded(ds.attrs.get("baseline", "")))
    except Exception:  # noqa: BLE001 - a figure does not fail on it
        return {}
    return {d: float(getattr(base, d)) for d in ds["u_p_threshold"].dims if hasattr(base, d)}


def fig7(sweeps: dict) -> Figure:
    """Paper Fig. 7: ignition threshold over each sweep (one panel per
    sweep; a 2-D grid is drawn as one line per value of its second
    parameter), the baseline point marked, the experimental 80-90 m/s
    band shaded, R on a log axis; the title is the file's. Failed points
    are marked with red crosses on the axis."""
    root = sweeps.get("/")
    title = (root.attrs.get("title") if root is not None else "") or "Sensitivity of the ignition threshold"
    return _fig7({"": sweeps}, title)


def fig7_closures(sweeps_by_label: dict) -> Figure:
    """Fig. 7 of several sweep files overlaid: ``sweeps_by_label`` maps a
    curve label (e.g. ``"closure A"``) to the sweeps of one file
    (:func:`meso_ddt.studies.open_sweeps`). One panel per sweep name found
    in any file (in first-seen order), one threshold curve u_p(x) (m/s) per
    file in each panel (a grid sweep: one curve per file and value of its
    second parameter); failed points are crosses on the axis in the curve's
    colour. The swept parameter must be the same in every file."""
    if not sweeps_by_label:
        raise ParameterError(["fig7_closures needs at least one sweep file"])
    return _fig7(sweeps_by_label, "Sensitivity of the ignition threshold: "
                 + " vs ".join(map(str, sweeps_by_label)))


_COLOURS = ["k", "tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple"]
_STYLES = ["o-", "s--", "^-.", "v:"]


def _fig7(sweeps_by_label: dict, title: str) -> Figure:
    """The Fig. 7 panels of one or more sweep files (see :func:`fig7_closures`)."""
    names = []
    for sweeps in sweeps_by_label.values():
        names += [k for k in sweeps if k != "/" and k not in names]
    if not names:
        raise ParameterError(["the sweep file holds no sweeps"])
    ncols = 2 if len(names) > 1 else 1
    nrows = int(np.ceil(len(names) / ncols))
    fig, ax = _fig(nrows, ncols)
    for a in ax[len(names):]:
        a.set_axis_off()
    for a, name, letter in zip(ax, names, "abcdefghijklmnopqrstuvwxyz"):
        dim0 = label = None
        a.axhspan(*EXPERIMENT, color="tab:green", alpha=0.15, lw=0,
                  label=f"experiment, {EXPERIMENT[0]:g}-{EXPERIMENT[1]:g} m/s")
        for i, (curve, sweeps) in enumerate(sweeps_by_label.items()):
            if name not in sweeps:
                continue
            ds = sweeps[name]
            dims = list(ds["u_p_threshold"].dims)
            if dim0 is None:
                dim0, label = dims[0], ds.attrs.get("label", "") or name
            elif dims[0] != dim0:
                raise ParameterError([f"sweep {name!r} of {curve!r} varies {dims[0]!r}, "
                                      f"the other files vary {dim0!r}"])
            _threshold_curves(a, ds, curve, _COLOURS[i % len(_COLOURS)], _STYLES[i % len(_STYLES)],
                              many=len(sweeps_by_label) > 1)
            _baseline_point(a, ds, _COLOURS[i % len(_COLOURS)], first=i == 0)
        a.set_xlabel(_param_label(dim0)[0])
        a.set_ylabel(r"threshold piston speed, $u_p$ (m/s)")
        if dim0 == "R":
            a.set_xscale("log")
            _log_labels(a.xaxis)
        else:
            _plain(a, "x")
        a.set_ylim(0, None)
        _plain(a)
        a.legend(fontsize="x-small")
        a.set_title(label if label.startswith("(") else f"({letter}) {label}", loc="left",
                    fontsize="medium")
    fig.suptitle(title, fontsize="medium")
    return fig


def _baseline_point(a, ds, colour, first):
    """The sweep's threshold at the baseline value of its parameter (on the
    line of a grid whose other parameter is at its baseline, if any), as an
    open star; interpolated where the baseline is not a point of the sweep."""
    thr = ds["u_p_threshold"]
    dims = list(thr.dims)
    base = sweep_baseline(ds)
    if dims[0] not in base:
        return
    line = thr
    for d in dims[1:]:
        hit = np.flatnonzero(np.isclose(ds[d].values, base.get(d, np.nan), rtol=1e-9, atol=0.0))
        if not hit.size:
            return
        line = line.isel({d: int(hit[0])})
    x, u = ds[dims[0]].values, line.values
    ok = np.isfinite(u)
    x0 = base[dims[0]]
    if ok.sum() < 1 or not (x[ok].min() <= x0 <= x[ok].max()):
        return
    order = np.argsort(x[ok])
    u0 = float(np.interp(x0, x[ok][order], u[ok][order]))
    exact = np.isclose(x[ok], x0, rtol=1e-9, atol=0.0).any()
    a.plot([x0 * _param_label(dims[0])[1]], [u0], "*", ms=12, mfc="none", mec=colour, mew=1.3, zorder=5,
           label=(f"baseline, {_param_value(dims[0], x0)}" + ("" if exact else " (interpolated)"))
           if first else None)


def _threshold_curves(a, ds, curve, colour, style, many):
    """One sweep's threshold curve(s) u_p(x) (m/s) on axes ``a``, and its
    failed points as crosses on the axis (red for a single file)."""
    thr = ds["u_p_threshold"]
    dims = list(thr.dims)
    x = ds[dims[0]].values * _param_label(dims[0])[1]
    if len(dims) == 1:
        a.plot(x, thr.values, style, color=colour, ms=3.5, lw=1.2, label=str(curve) or None)
    else:
        rest = thr.stack(_other=dims[1:]) if len(dims) > 2 else thr
        other = dims[1] if len(dims) == 2 else "_other"
        n = rest.sizes[other]
        for j in range(n):
            v = rest[other].values[j]
            v = (_param_value(dims[1], v) if len(dims) == 2 else
                 ", ".join(_param_value(d, e) for d, e in zip(dims[1:], v)))
            kw = dict(color=colour, alpha=1.0 - 0.6 * j / max(n, 1)) if many else {}
            a.plot(x, rest.isel({other: j}).values, style, ms=3.5, lw=1.2,
                   label=f"{curve}, {v}" if curve else str(v), **kw)
    err = np.array([bool(str(e)) for e in ds["error"].values.ravel()]).reshape(ds["error"].shape)
    if err.any():
        bad = err.any(axis=tuple(range(1, err.ndim))) if err.ndim > 1 else err
        a.plot(x[bad], np.zeros(bad.sum()), "x", color=colour if many else "r", ms=7, clip_on=False,
               label=f"{curve}: failed" if curve else "failed")


# ----------------------------------------------------------------------
# transient
IGNITED_GREY = "0.8"           # the hot-spot map where the spheres have ignited


def _refine_time(t, fields, rows=400):
    """The frames linearly interpolated in time onto about ``rows`` times
    (at most 16 per frame interval), so that an x-t map is not a staircase
    of the frame spacing: (fine times, fields on them). NaN stays NaN."""
    k = int(np.clip(np.ceil(rows / max(t.size - 1, 1)), 1, 16))
    if t.size < 2 or k == 1:
        return t, fields
    s = np.linspace(0.0, 1.0, k + 1)[:-1]
    tf = np.append((t[:-1, None] + s[None, :] * np.diff(t)[:, None]).ravel(), t[-1])
    j = np.minimum(np.repeat(np.arange(t.size - 1), k), t.size - 2)
    j = np.append(j, t.size - 2)
    w = np.append(np.tile(s, t.size - 1), 1.0)[:, None]
    return tf, [f[j] * (1.0 - w) + f[j + 1] * w for f in fields]


def _x_digits(ds):
    """Decimals of a position in mm that resolve the cell size."""
    dx = float(ds.attrs.get("dx", 0.0) or 0.0) * MM
    return max(2, int(np.ceil(-np.log10(dx))) + 1) if dx > 0 else 3


def _ignition_marks(ds, x, t):
    """[(label, marker, colour, x (mm), t (us), cell)] of the first ignition
    (any cell) and, where another, the first ignition beyond x_face (the
    file's :class:`~meso_ddt.records.IgnitionRecord`)."""
    rec = IgnitionRecord.decode(scalars(ds))
    if rec is None:
        return []
    marks = []
    nd = _x_digits(ds)
    cells = ds["cell"].values if "cell" in ds else np.arange(x.shape[1])
    for g, what, marker, colour in ((rec.anywhere, "first ignition", "*", "red"),
                                    (rec.beyond_face, r"first beyond $x_{face}$", "P", "deepskyblue")):
        if g is None or not np.isfinite(g.time) or (marks and g.cell == marks[0][5]):
            continue
        col = int(np.argmin(np.abs(cells - g.cell)))
        xi = float(np.interp(g.time * US, t, x[:, col]))
        label = (f"{what}: cell {g.cell}, t = {g.time * US:.3g} $\\mu$s"
                 + (f", $x_0$ = {g.x0 * MM:.{nd}f} mm" if np.isfinite(g.x0) else ""))
        marks.append((label, marker, colour, xi, g.time * US, g.cell))
    return marks


def _transient_title(ds):
    a = ds.attrs
    drive = str(a.get("drive", "") or "")
    if drive == "ramp" and a.get("t_ramp") is not None:
        drive += rf" drive ($t_{{ramp}}$ = {float(a['t_ramp']) * US:g} $\mu$s)"
    elif drive:
        drive += " drive"
    bits = [f"$u_p$ = {float(a.get('u_p', np.nan)):.4g} m/s", drive]
    if a.get("dx"):
        bits.append(rf"dx = {float(a['dx']) * UM:g} $\mu$m")
    if a.get("length"):
        bits.append(f"bed {float(a['length']) * MM:g} mm")
    if a.get("N"):
        bits.append(f"N = {int(a['N'])}")
    if int(result(ds, "ignited", 0)):
        bits.append("ignited")
    return "Transient run: " + ", ".join(b for b in bits if b)


def _hot_spot_scale(T, ignited):
    """vmin/vmax of the hot-spot map: the temperatures of the spheres that
    are not ignited and do not ignite by the next frame (a sphere's last
    frame before it ignites is its thermal runaway, no hot spot of the
    wave's). {} when there are none."""
    keep = np.isfinite(T)
    if ignited is not None:
        soon = np.zeros_like(ignited)
        soon[:-1] = ignited[1:]
        keep &= ~ignited & ~soon
    if not keep.any():
        keep = np.isfinite(T)
    if not keep.any():
        return {}
    lo, hi = float(np.min(T[keep])), float(np.max(T[keep]))
    return {"vmin": lo, "vmax": max(hi, lo + 1e-9)}


def fig_transient(ds, cells=None) -> Figure:
    """x-t diagrams of phi and P, the hot-spot map T_hat_max(x, t) and the
    hot-spot history (max T_hat over the bed, and at a few cells) of a
    transient file (dims t_frame, cell; x(t_frame, cell)). The maps are
    interpolated linearly in time between the frames; the compaction
    front (x_front) is dashed, the piston face solid. Ignited spheres
    (``sphere_state`` 2) are left out of the hot-spot map and history,
    whose colour scale is that of the spheres not ignited
    (:func:`_hot_spot_scale`, their runaway saturates it): they are frozen
    at the burnt state of the step that crossed T_cut (4000-4800 K), no
    peak of the wave's; their ignitions are marked instead (small stars:
    the first frame in which each had ignited; the map is blank where they
    are), and the run's first ignition (cell, time) by a large star."""
    _need(ds, ["x", "phi"], "the x-t diagram")
    ignited = None
    if "sphere_state" in ds and "T_hat_max" in ds:
        ignited = ds["sphere_state"].values == 2
        ds = ds.assign(T_hat_max=ds["T_hat_max"].where(~ignited))
    t = ds["t_frame"].values * US
    x = ds["x"].values * MM
    fig, ax = _fig(2, 2, w=4.8, h=3.4)
    marks = _ignition_marks(ds, x, t)
    front = ds["x_front"].values * MM if "x_front" in ds.variables and ds["x_front"].ndim == 1 else None
    piston = ds["x_piston"].values * MM if "x_piston" in ds.variables and ds["x_piston"].ndim == 1 else None

    def xt(a, var, scale, label, cmap, robust=False):
        raw = ds[var].values * scale
        tf, (xf, z) = _refine_time(t, [x, raw])
        tt = np.broadcast_to(tf[:, None], xf.shape)
        kw, extend = {}, "neither"
        if robust:
            kw = _hot_spot_scale(raw, ignited)
            extend = "max" if kw and np.nanmax(raw) > kw["vmax"] else "neither"
        cm = mpl.colormaps[cmap].with_extremes(bad=IGNITED_GREY)
        m = a.pcolormesh(xf, tt, np.ma.masked_invalid(z), shading="auto", cmap=cm, rasterized=True, **kw)
        fig.colorbar(m, ax=a, label=label, extend=extend)
        if front is not None:
            a.plot(front, t, "--", color="tab:red", lw=1.0, label="compaction front")
        if piston is not None:
            a.plot(piston, t, "k-", lw=1.0, label="piston face")
        for lab, mk, col, xm, tm, _ in marks:
            a.plot([xm], [tm], mk, ms=13, mfc=col, mec="k", mew=0.8, ls="none", label=lab, zorder=6,
                   clip_on=False)
        a.set_xlim(np.nanmin(x), np.nanmax(x))
        a.set_ylim(t.min(), t.max())
        a.set_xlabel(r"$x$ (mm)")
        a.set_ylabel(r"$t$ ($\mu$s)")

    xt(ax[0], "phi", 1.0, r"$\phi$", "viridis")
    ax[0].legend(fontsize="x-small", loc="upper left", framealpha=0.7)
    _tag(ax[0], "a")
    if "P" in ds:
        xt(ax[1], "P", MPA, r"$P$ (MPa)", "cividis")
    else:
        ax[1].set_axis_off()
    _tag(ax[1], "b")
    hot = "T_hat_max" if "T_hat_max" in ds else ("T" if "T" in ds else None)
    if hot:
        xt(ax[2], hot, 1.0, (r"$\hat{T}_{max}$, not ignited" if hot == "T_hat_max" else r"$T$") + " (K)",
           "inferno", robust=True)
        if ignited is not None and ignited.any():
            k = np.argmax(ignited, axis=0)                  # first frame in which each cell had ignited
            c = np.flatnonzero(ignited.any(axis=0))
            star, = ax[2].plot(x[k[c], c], t[k[c]], "*", color="cyan", mec="k", mew=0.3, ms=5, ls="none",
                               label="ignited")
            grey = mpl.patches.Patch(color=IGNITED_GREY)
            ax[2].legend([star, grey], ["ignited (first frame)", "ignited, frozen (not shown)"],
                         fontsize="x-small", loc="upper left", framealpha=0.7)
        _history(ax[3], ds, hot, t, x, cells, ignited is not None)
    else:
        ax[2].set_axis_off()
        ax[3].set_axis_off()
    _tag(ax[2], "c")
    _tag(ax[3], "d")
    fig.suptitle(_transient_title(ds), fontsize="medium")
    return fig


def _history(a, ds, hot, t, x, cells, masked):
    """Panel (d): the bed's max of ``hot`` and a few cells' histories."""
    Tm = ds[hot].values
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN frames (all ignited)
        bed_max = np.nanmax(Tm, axis=1)
    a.plot(t, bed_max, "k-", lw=1.5, label="max over the bed" + (" (spheres not ignited)" if masked else ""))
    n = Tm.shape[1]
    pick = cells if cells is not None else np.unique(np.linspace(0, n - 1, 5).astype(int))
    nd = _x_digits(ds)
    for c in pick:
        a.plot(t, Tm[:, c], lw=1.0, label=f"cell {int(ds['cell'].values[c])} "
                                          f"($x_0$ = {x[0, c]:.{nd}f} mm)")
    a.set_xlabel(r"$t$ ($\mu$s)")
    a.set_ylabel((r"$\hat{T}_{max}$" if hot == "T_hat_max" else r"bulk $T$") + " (K)")
    _plain(a)
    a.legend(fontsize="x-small")


# ----------------------------------------------------------------------
def _check_output(output) -> str:
    output = os.fspath(output)
    ext = os.path.splitext(output)[1].lower()
    if ext not in FORMATS:
        raise ParameterError([f"output = {output!r}: the figure file must end in "
                              f"{', '.join(FORMATS)}"])
    from .output import check_writable
    msg = check_writable(output, ext)
    if msg:
        raise ParameterError([msg])
    return output


def save(fig: Figure, output: str) -> str:
    """Write ``fig`` to ``output`` (.png, .pdf or .svg, 150 dpi); returns it."""
    output = _check_output(output)
    fig.savefig(output, dpi=150)
    return output


def file_kind(path: str) -> str:
    """'sweep', 'tube_threshold', 'steady', 'transient' or 'threshold' (raises ParameterError
    for anything else)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise ParameterError([f"file = {path!r}: no such file"])
    try:
        ds = xr.open_dataset(path, engine="netcdf4")
    except Exception as e:  # noqa: BLE001
        raise ParameterError([f"file = {path!r} is not a readable netCDF file: "
                              f"{' '.join(str(e).split())}"]) from None
    with ds:
        if ds.attrs.get("meso_ddt_kind") in ("sweep", "tube_threshold"):
            return ds.attrs["meso_ddt_kind"]
        if "xi" in ds.dims:
            return "steady"
        if "t_frame" in ds.dims and "cell" in ds.dims:
            return "transient"
        if "u_p_threshold" in ds.attrs:
            return "threshold"
    raise ParameterError([f"file = {path!r} is not a meso_ddt steady, transient or sweep file "
                          f"(no xi or t_frame/cell dimensions, no sweep groups)"])


def figure_for_file(path: str) -> Figure:
    """The figure ``meso-ddt plot`` draws for a file: a steady file's
    overview, a transient file's x-t diagrams and hot-spot history, a
    sweep file's Fig. 7 (steady sweeps), run-to-ignition map (transient
    sweeps) or ignition map (transient sweeps over two settings each), a tube-threshold file's runs. Raises ParameterError for
    anything else."""
    kind = file_kind(path)
    if kind == "tube_threshold":
        from .studyplots import fig_tube_threshold
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return fig_tube_threshold(ds.load())
    if kind == "threshold":
        raise ParameterError([f"file = {path!r} is a threshold file: it holds only numbers "
                              f"(u_p_threshold = {_attr(path, 'u_p_threshold')} m/s), nothing to plot"])
    if kind == "sweep":
        from .studies import open_sweeps
        sweeps = open_sweeps(path)
        if any(ds.attrs.get("study") == "transient" for k, ds in sweeps.items() if k != "/"):
            from .mapplot import ignition_map, is_map
            if all(is_map(ds) for k, ds in sweeps.items() if k != "/"):    # every sweep over two settings
                return ignition_map(sweeps)
            from .studyplots import pop_plot
            return pop_plot(sweeps)
        return fig7(sweeps)
    with xr.open_dataset(path, engine="netcdf4") as ds:
        if kind == "steady":
            return fig_steady(ds.load())
        # the per-sphere profiles are not needed (and may be large)
        return fig_transient(ds.drop_vars(["T_hat", "lam_hat"], errors="ignore").load())


def plot_file(path: str, output: str) -> str:
    """Draw :func:`figure_for_file` of ``path`` into ``output`` (.png, .pdf
    or .svg); returns it. The output is checked before the figure is
    drawn."""
    _check_output(output)
    return save(figure_for_file(path), output)


def _attr(path, name):
    with xr.open_dataset(path, engine="netcdf4") as ds:
        return ds.attrs.get(name)


__all__ = ["fig2", "fig4", "fig5", "fig6", "fig7", "fig7_closures", "fig_steady", "fig_transient",
           "hot_spot_mass_fraction", "core_radius", "sweep_baseline", "figure_for_file", "plot_file",
           "file_kind", "save"]
