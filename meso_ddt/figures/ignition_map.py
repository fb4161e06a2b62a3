"""The tube's ignition map (README, "Transient studies"; docs/ignition_map.md):
a transient sweep over two run settings (e.g. ``runs/ignition_map.toml``:
piston speed by ramp acceleration) drawn as filled contours of the run
distance to ignition ``x0`` and the time to ignition, with the runs that
did not ignite hatched grey and the runs that ignited before the piston
reached full speed (ramp-limited) dotted behind a dashed boundary.

``x0`` is the igniting cell's initial position (the run distance of the
Pop plot, the material the wave crossed), not its distance from the
piston at ignition. SI in the file, mm/us on the axes.
"""
from __future__ import annotations

import numpy as np
from matplotlib import ticker
from matplotlib.colors import LogNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..spec import ParameterError
from ..tomlio import embedded
from .style import _fig, _log_labels, _tag, run_axis as pop_axis

NO_IGNITION = {"colors": ["0.82"], "hatches": ["//"]}
RAMP = {"colors": ["none"], "hatches": ["\\\\"]}
# the acceleration in 10^6 m s-2, so that its log axis reads 2, 5, 10, 20
AXES = {"accel": (r"piston acceleration, $a$ ($10^6$ m/s$^2$)", 1e-6)}
# below full speed at ignition: u_piston_at_ignition < (1 - RAMP_TOL) u_p
RAMP_TOL = 1e-6


def is_map(ds) -> bool:
    """A transient sweep over two settings, each with two values or more."""
    return ds.attrs.get("study") == "transient" and "wall_time" in ds and \
        ds["wall_time"].ndim == 2 and min(ds["wall_time"].shape) >= 2


def _full_speed(ds, dims):
    """The piston's full speed u_p (m/s) at every point, (n_x, n_y): the
    swept u_p or the base run's."""
    shape = ds["wall_time"].shape
    if "u_p" in dims:
        u = ds["u_p"].values
        return np.broadcast_to(u[:, None] if dims[0] == "u_p" else u[None, :], shape)
    base = embedded(ds.attrs.get("settings", "")).get("base", {})
    return np.full(shape, float(base.get("piston", {}).get("u_p", np.nan)))


def map_fields(ds) -> dict:
    """The gridded results of a 2-D transient sweep, each (n_y, n_x) with
    x the first swept setting and y the second: ``x``, ``y`` (1-D, SI),
    ``x0`` (m) and ``t`` (s) of the first ignition beyond x_face (NaN
    where none), ``no_ignition`` (ran and did not ignite), ``ramp``
    (ignited below full speed, during the ramp), ``failed`` (no result)."""
    dims = ds["wall_time"].dims
    ig = ds["ignited"].values
    u_pist = ds["u_piston_at_ignition"].values
    ramp = (ig == 1) & (u_pist < (1.0 - RAMP_TOL) * _full_speed(ds, dims))
    err = np.array([bool(str(e)) for e in ds["error"].values.ravel()]).reshape(ig.shape)
    out = {"x": ds[dims[0]].values, "y": ds[dims[1]].values, "dims": dims,
           "x0": np.where(ig == 1, ds["ignition_x0"].values, np.nan),
           "t": np.where(ig == 1, ds["ignition_time"].values, np.nan),
           "no_ignition": (ig == 0) & ~err, "ramp": ramp, "failed": err | ~np.isfinite(ig)}
    for k in ("x0", "t", "no_ignition", "ramp", "failed"):
        out[k] = out[k].T
    return out


def _levels(z, n=10):
    """Log-spaced contour levels over the finite values of ``z`` (> 0),
    rounded to two significant digits."""
    z = z[np.isfinite(z) & (z > 0)]
    lo, hi = (z.min(), z.max()) if z.size else (1.0, 10.0)
    if hi < 1.05 * lo:
        lo, hi = lo / 1.05, hi * 1.05
    lv = np.unique([float(f"{v:.2g}") for v in np.geomspace(lo, hi, n)])
    return np.unique(np.concatenate(([min(lv[0], lo)], lv, [max(lv[-1], hi)])))


def _is_log(v):
    """A log axis for positive values spanning a factor of 4 or more."""
    return bool(np.all(v > 0) and v.max() >= 4.0 * v.min())


def _panel(fig, a, f, X, Y, key, scale, label, xlabel, ylabel):
    """One filled-contour panel: ``f[key]`` times ``scale``, the hatched
    regions, the runs as markers."""
    z = f[key] * scale
    lv = _levels(z)
    cs = a.contourf(X, Y, np.ma.masked_invalid(z), levels=lv, norm=LogNorm(lv[0], lv[-1]), cmap="viridis")
    cb = fig.colorbar(cs, ax=a, label=label)
    cb.ax.yaxis.set_major_locator(ticker.FixedLocator(lv[1:-1:2]))
    cb.ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%.3g"))
    cb.ax.yaxis.set_minor_locator(ticker.NullLocator())
    if f["no_ignition"].any():      # under the data: shows where no igniting runs bound it
        a.contourf(X, Y, np.ones_like(X), levels=[0.5, 1.5], zorder=0.5, **NO_IGNITION)
    if f["ramp"].any():             # between igniting runs only
        r = np.ma.masked_where(f["no_ignition"] | f["failed"], f["ramp"].astype(float))
        a.contourf(X, Y, r, levels=[0.5, 2.0], **RAMP).set_hatch_linewidth(0.6)
        a.contour(X, Y, r, levels=[0.5], colors="k", linestyles="--", linewidths=1.5)
    ig = ~f["no_ignition"] & ~f["failed"]
    a.plot(X[ig], Y[ig], "o", ms=2.5, mfc="w", mec="k", mew=0.5, clip_on=False)
    a.plot(X[f["no_ignition"]], Y[f["no_ignition"]], "kx", ms=4, clip_on=False)
    if f["failed"].any():
        a.plot(X[f["failed"]], Y[f["failed"]], "rs", ms=4, mfc="none", clip_on=False)
    for v, axis, setter in ((f["x"], a.xaxis, a.set_xscale), (f["y"], a.yaxis, a.set_yscale)):
        if _is_log(v):
            setter("log")
            _log_labels(axis)
    a.set_xlabel(xlabel)
    a.set_ylabel(ylabel)


def _legend_handles(any_failed):
    h = [Patch(facecolor=NO_IGNITION["colors"][0], hatch="//", edgecolor="k", lw=0,
               label=r"no ignition beyond $x_{face}$"),
         Patch(facecolor="w", hatch=RAMP["hatches"][0], edgecolor="k", lw=0,
               label=r"ignites during the ramp ($t < u_p/a$)"),
         Line2D([], [], color="k", ls="--", lw=1.5, label=r"ramp limit, $t = u_p/a$"),
         Line2D([], [], color="k", marker="o", ms=2.5, mfc="w", mew=0.5, ls="none", label="run: ignites"),
         Line2D([], [], color="k", marker="x", ls="none", ms=4, label="run: does not ignite")]
    if any_failed:
        h.append(Line2D([], [], color="r", marker="s", mfc="none", ls="none", label="run failed"))
    return h


def ignition_map(sweeps: dict):
    """Filled contours of the run distance ``x0`` (mm) and time (us) to the
    first ignition beyond x_face over the two swept settings, one row per
    2-D transient sweep (:func:`is_map`); the legend below the panels."""

    def _axis(ds, d):
        return AXES[d] if d in AXES else pop_axis(ds, d)
    names = [k for k, ds in sweeps.items() if k != "/" and is_map(ds)]
    if not names:
        raise ParameterError(["the sweep file holds no transient sweep over two settings"])
    fig, ax = _fig(len(names), 2, w=4.8, h=3.9)
    failed = False
    for row, name in enumerate(names):
        ds = sweeps[name]
        f = map_fields(ds)
        (xl, xs), (yl, ys) = (_axis(ds, d) for d in f["dims"])
        X, Y = np.meshgrid(f["x"] * xs, f["y"] * ys)
        a_x, a_t = ax[2 * row], ax[2 * row + 1]
        _panel(fig, a_x, f, X, Y, "x0", 1e3, r"run distance to ignition, $x_0$ (mm)", xl, yl)
        _panel(fig, a_t, f, X, Y, "t", 1e6, r"time to ignition, $t$ ($\mu$s)", xl, yl)
        _tag(a_x, "abcdefghijklmnopqrstuvwxyz"[2 * row % 26])
        _tag(a_t, "abcdefghijklmnopqrstuvwxyz"[(2 * row + 1) % 26])
        a_x.set_title(ds.attrs.get("label") or name, loc="right", fontsize="small")
        failed |= bool(f["failed"].any())
    fig.legend(handles=_legend_handles(failed), loc="outside lower center", ncols=3, fontsize="small")
    root = sweeps.get("/")
    title = (root.attrs.get("title") if root is not None else "") or "Ignition map of the tube"
    fig.suptitle(title, fontsize="medium")
    return fig
