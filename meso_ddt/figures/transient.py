"""The transient figure: x-t diagrams of phi and P, the hot-spot map and the
hot-spot history of a transient file (:func:`fig_transient`)."""
from __future__ import annotations

import warnings

import matplotlib as mpl
import matplotlib.lines  # noqa: F401  (mpl.lines)
import matplotlib.patches  # noqa: F401  (mpl.patches)
import numpy as np
from matplotlib.figure import Figure

from ..output import result, scalars
from ..records import IgnitionRecord
from .style import MM, MPA, UM, US, _fig, _need, _plain, _tag

IGNITED_GREY = "0.8"           # the hot-spot map where the spheres have ignited
# the x-t maps' legends go where the wave never is: far from the piston,
# early (the wave starts at the piston at t = 0 and runs to larger x)
LEGEND_LOC = "lower right"
HEADROOM = 0.05                # time axis above the last frame, so that a run's last-frame ignition star shows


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
    are), and the run's first ignition (cell, time) by a large star. The
    legends of the maps sit where the wave never is (:data:`LEGEND_LOC`),
    the time axis reaches a little past the last frame (:data:`HEADROOM`,
    so that a star there shows whole). The history panel (d) draws
    ``cells`` (columns) if given, else :func:`example_cells`, the cells of
    the run's first ignitions (their times dotted) and one cell each of the
    zones the front reached; its legend is below the figure. With
    melting on (docs/melting.md) the hot-spot map outlines the cells and
    times with a molten core (``r_melt`` > 0) and the history panel draws
    the largest molten radius (right axis), spheres not ignited."""
    _need(ds, ["x", "phi"], "the x-t diagram")
    ignited = None
    if "sphere_state" in ds and "T_hat_max" in ds:
        ignited = ds["sphere_state"].values == 2
        ds = ds.assign(T_hat_max=ds["T_hat_max"].where(~ignited))
        if "r_melt" in ds:
            ds = ds.assign(r_melt=ds["r_melt"].where(~ignited))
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
        a.set_ylim(t.min(), t.max() + (HEADROOM * (t.max() - t.min()) if marks else 0.0))
        a.set_xlabel(r"$x$ (mm)")
        a.set_ylabel(r"$t$ ($\mu$s)")

    xt(ax[0], "phi", 1.0, r"$\phi$", "viridis")
    ax[0].legend(fontsize="x-small", loc=LEGEND_LOC, framealpha=0.8)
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
            _ignited_marks(ax[2], ignited, x, t, {m[5] for m in marks}, ds)
        _melt_region(ax[2], ds, t, x)
        _history(ax[3], ds, hot, t, x, cells, ignited is not None, marks)
        _melt_history(ax[3], ds, t)
    else:
        ax[2].set_axis_off()
        ax[3].set_axis_off()
    _tag(ax[2], "c")
    _tag(ax[3], "d")
    fig.suptitle(_transient_title(ds), fontsize="medium")
    return fig


def _ignited_marks(a, ignited, x, t, marked, ds):
    """Panel (c): a small star where each ignited cell had first ignited
    (the cells the large stars of the run's first ignitions do not already
    mark), and a legend of what is visible: the stars, and the grey of the
    frozen spheres if any froze before the last frame (else the grey is no
    wider than the last frame's row)."""
    cells = ds["cell"].values if "cell" in ds else np.arange(ignited.shape[1])
    k = np.argmax(ignited, axis=0)                          # first frame in which each cell had ignited
    c = np.flatnonzero(ignited.any(axis=0) & ~np.isin(cells, list(marked)))
    handles, labels = [], []
    if c.size:
        star, = a.plot(x[k[c], c], t[k[c]], "*", color="cyan", mec="k", mew=0.3, ms=5, ls="none",
                       label="ignited (first frame)", zorder=7, clip_on=False)     # over the large stars
        handles.append(star)
        labels.append(f"ignited (first frame): {c.size} more cell" + ("s" if c.size > 1 else ""))
    if ignited[:-1].any():
        handles.append(mpl.patches.Patch(color=IGNITED_GREY))
        labels.append("ignited, frozen (not shown)")
    if handles:
        a.legend(handles, labels, fontsize="x-small", loc=LEGEND_LOC, framealpha=0.8)


def example_cells(ds, hot, x, marks):
    """The cells whose histories panel (d) draws, chosen from what
    happened: [(column, what)] sorted by initial position, at most one
    each of: the hottest face-layer cell (x0 <= x_face) that did not
    ignite, the cells of the run's first ignitions (:func:`_ignition_marks`),
    a start-up cell (beyond x_face, reached by the front before the wave
    was steady: ``t_arr < t_steady``, or any reached cell where the wave
    never was) and a steady-wave cell (reached at or after ``t_steady``),
    each of the last two half way across its zone's reached cells (half
    way to the first ignition, where that is in the zone: a hot spot the
    wave passed, not the igniting one's neighbour). Reached:
    a finite front arrival ``t_arr``; in a file without it, a rise of
    ``hot`` above its first frame by 1 % of the bed's largest rise."""
    T = ds[hot].values
    cells = ds["cell"].values if "cell" in ds else np.arange(T.shape[1])
    x0 = x[0]
    sc = scalars(ds)
    x_face = float(sc.get("x_face", 0.0) or 0.0) * MM
    t_steady = float(sc.get("t_steady", np.nan))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN columns (ignited at once)
        peak = np.nanmax(T, axis=0)
    rise = peak - T[0]
    if "t_arr" in ds and ds["t_arr"].dims == ("cell",):
        t_arr = ds["t_arr"].values
        reached = np.isfinite(t_arr)
    else:
        t_arr = np.full(T.shape[1], np.nan)
        reached = np.isfinite(rise) & (rise > 0.01 * np.nanmax(rise, initial=0.0))
    ign = {int(np.argmin(np.abs(cells - m[5]))): m for m in marks}
    out = {col: "first ignition" if m[1] == "*" else "first ignition beyond $x_{face}$"
           for col, m in ign.items()}
    free = reached & ~np.isin(np.arange(T.shape[1]), list(ign))
    face = free & (x0 <= x_face)
    if face.any():
        col = int(np.flatnonzero(face)[np.nanargmax(np.where(face, peak, -np.inf)[face])])
        out[col] = "face layer"
    beyond = free & (x0 > x_face)
    steady = beyond & (t_arr >= t_steady) if np.isfinite(t_steady) else np.zeros_like(beyond)
    for zone, what in ((beyond & ~steady, "start-up"), (steady, "steady wave")):
        if zone.any():
            cols = np.flatnonzero(zone)
            lo, hi = x0[cols].min(), x0[cols].max()
            ahead = [x0[c] for c in ign if lo < x0[c] <= hi]     # half way to an ignition in the zone
            mid = 0.5 * (lo + (min(ahead) if ahead else hi))
            out[int(cols[np.argmin(np.abs(x0[cols] - mid))])] = what
    return sorted(out.items(), key=lambda kv: x0[kv[0]])


EXAMPLE_COLOURS = {"face layer": "tab:blue", "start-up": "tab:orange", "steady wave": "tab:green",
                   "first ignition": "red", "first ignition beyond $x_{face}$": "deepskyblue"}


def _history(a, ds, hot, t, x, cells, masked, marks=()):
    """Panel (d): the bed's max of ``hot`` and a few cells' histories."""
    Tm = ds[hot].values
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN frames (all ignited)
        bed_max = np.nanmax(Tm, axis=1)
    a.plot(t, bed_max, "k-", lw=1.5, label="max over the bed" + (" (spheres not ignited)" if masked else ""))
    pick = [(int(c), "") for c in cells] if cells is not None else example_cells(ds, hot, x, marks)
    nd = _x_digits(ds)
    for c, what in pick:
        a.plot(t, Tm[:, c], lw=1.2, color=EXAMPLE_COLOURS.get(what),
               label=f"cell {int(ds['cell'].values[c])}, $x_0$ = {x[0, c]:.{nd}f} mm"
                     + (f": {what}" if what else ""))
    for _, mk, col, _, tm, _ in marks:           # when each first ignition happened
        a.axvline(tm, color=col, ls=":", lw=1.0)
    a.set_xlabel(r"$t$ ($\mu$s)")
    a.set_ylabel((r"$\hat{T}_{max}$" if hot == "T_hat_max" else r"bulk $T$") + " (K)")
    _plain(a)
    # below the figure, titled (d): inside the panel it would cover the histories it names
    a.figure.legend(*a.get_legend_handles_labels(), title="(d)", loc="outside lower center", ncols=3,
                    fontsize="x-small", title_fontsize="x-small")


def _molten(ds):
    """r_melt (um) of a run with melting on where it is non-zero, or None."""
    if "r_melt" not in ds or not np.nanmax(ds["r_melt"].values) > 0:
        return None
    return ds["r_melt"].values * UM


def _melt_region(a, ds, t, x):
    """Panel (c), melting on (docs/melting.md): the outline of the cells and
    times with a molten core (r_melt > 0)."""
    rm = _molten(ds)
    if rm is None:
        return
    tt = np.broadcast_to(t[:, None], x.shape)
    a.contour(x, tt, (rm > 0).astype(float), levels=[0.5], colors="cyan", linewidths=0.9)
    leg = a.get_legend()          # the ignition legend, if any: keep its entries
    handles = list(leg.legend_handles) if leg is not None else []
    labels = [x.get_text() for x in leg.get_texts()] if leg is not None else []
    line = mpl.lines.Line2D([], [], color="cyan", lw=0.9)
    a.legend(handles + [line], labels + [r"molten core ($r_m$ > 0)"], fontsize="x-small", loc=LEGEND_LOC,
             framealpha=0.8)


def _melt_history(a, ds, t):
    """Panel (d), melting on: the largest molten radius over the bed (um,
    right axis) where it is non-zero."""
    rm = _molten(ds)
    if rm is None:
        return
    b = a.twinx()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN frames (all ignited)
        top = np.nanmax(rm, axis=1)
    b.plot(t, np.where(top > 0, top, np.nan), "--", color="tab:cyan", lw=1.2)
    b.set_ylim(0.0, 1.15 * float(np.nanmax(top)))
    b.set_ylabel(r"largest molten radius $r_m$ ($\mu$m), dashed", color="tab:cyan")
    b.tick_params(axis="y", colors="tab:cyan")
