"""The steady figures: the paper's Figs. 2, 4, 5, 6 and the overview of any
steady file (:func:`fig_steady`, what ``meso-ddt plot`` draws for one).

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

import matplotlib as mpl
import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from ..output import result
from .style import GW_CM3, MM, MPA, PER_CM3, UM, _fig, _log_labels, _need, _plain, _pow10, _tag, _unit_label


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



def _line(ax, ds, var, scale, quantity, unit="", pow10=False):
    """``var`` (times ``scale``) against xi (mm); with ``pow10`` the power
    of ten of the data is taken into the label (e.g. 10^7 grains/cm^3)."""
    y = ds[var].values * scale
    k = _pow10(y) if pow10 else 0
    ax.plot(ds["xi"].values * MM, y / 10.0 ** k, "k-", lw=1.3)
    ax.set_ylabel(_unit_label(quantity, unit, k))
    _plain(ax)
    _xi_axis(ax, ds)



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


def _melt_line(ax, ds):
    """With melting on (docs/melting.md): the molten radius r_melt(xi), the
    outer edge of the melt, on a T_hat(xi, r) map where it is non-zero."""
    if "r_melt" not in ds or not np.nanmax(ds["r_melt"].values) > 0:
        return
    rm = ds["r_melt"].values * UM
    ax.plot(ds["xi"].values * MM, np.where(rm > 0, rm, np.nan), "-", color="cyan", lw=1.1,
            label=r"molten radius $r_m$")
    ax.legend(loc="upper left", fontsize="x-small", framealpha=0.6)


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


def _outcome(ds):
    """'inert', 'reactive, ignited at xi = -4.16 mm' or 'reactive, no
    ignition (peak centre T_hat 760 K)': what the steady file solved and
    what happened."""
    if int(result(ds, "inert", 0) or 0):
        return "inert"
    if int(result(ds, "ignited", 0) or 0):
        xi = float(result(ds, "xi_ignition", np.nan))
        return "reactive, ignited" + (rf" at $\xi$ = {xi * MM:.2f} mm" if np.isfinite(xi) else "")
    peak = float(result(ds, "T_hat_peak", np.nan))
    return "reactive, no ignition" + (rf" (peak centre $\hat{{T}}$ {peak:.0f} K)" if np.isfinite(peak) else "")


def _title(fig, ds, what):
    a = ds.attrs
    solid = str(a.get("solid", "") or "")
    fig.suptitle(f"{what}, {_outcome(ds)}: $u_p$ = {float(a.get('u_p', np.nan)):.4g} m/s, "
                 f"D = {float(result(ds, 'D', np.nan)):.1f} m/s" + (f", {solid} solid" if solid else ""),
                 fontsize="medium")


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
        _melt_line(ax[6], ds)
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
    _title(fig, ds, "Steady compaction wave")
    return fig
