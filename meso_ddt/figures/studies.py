"""Figures of the transient studies (README, Transient studies): the tube's
run-to-ignition map ("Pop plot") of a transient sweep and the runs of a
tube-threshold search. SI in the files, mm/us/m s-1 on the axes."""
from __future__ import annotations

import textwrap

import numpy as np
from matplotlib import ticker

from ..output import result
from ..spec import ParameterError
from ..tomlio import embedded
from .style import RUN_AXES as AXES, run_axis as _axis  # noqa: F401 (AXES)
from .style import _fig, _log_labels, _log_margins, _plain, _tag

ZONE_STYLE = {"face": ("tab:red", "s"), "start-up": ("tab:orange", "^"), "steady-wave": ("tab:blue", "o")}


def _steady_threshold(base: dict):
    """The steady threshold (m/s) of a base run configuration's parameters."""
    from ..params import Params
    from ..steady import threshold
    p = Params(**{k: v for k, v in base.get("params", {}).items()})
    return threshold(p, N=int(base.get("spheres", {}).get("N", 100)), tol=0.01, lo=1.0, hi=1000.0).u_p_threshold


def pop_plot(sweeps: dict):
    """Distance (initial position x0, mm) and time (us) to the first
    ignition beyond x_face against the swept setting, log-log, one row per
    transient sweep; points coloured by zone, runs that did not ignite as
    crosses on the axis, the steady threshold of the base parameters as a
    dashed line (a u_p sweep). The title is the file's."""
    names = [k for k, ds in sweeps.items() if k != "/" and ds.attrs.get("study") == "transient"]
    if not names:
        raise ParameterError(["the sweep file holds no transient sweeps"])
    fig, ax = _fig(len(names), 2, w=4.6, h=3.6)
    for row, name in enumerate(names):
        ds = sweeps[name]
        dim = ds["wall_time"].dims[0]
        xlabel, xscale = _axis(ds, dim)
        u = ds[dim].values * xscale
        rest = {d: 0 for d in ds["wall_time"].dims[1:]}        # a grid: its first line
        sel = ds.isel(rest) if rest else ds
        ig = sel["ignited"].values == 1
        zones = np.asarray(sel["ignition_zone"].values, dtype=object)
        a_x, a_t = ax[2 * row], ax[2 * row + 1]
        steady = None
        if dim == "u_p":
            try:
                steady = _steady_threshold(embedded(ds.attrs["settings"]).get("base", {}))
            except Exception:  # noqa: BLE001 - the figure does not need it
                steady = None
        for z, (c, m) in ZONE_STYLE.items():
            k = ig & (zones == z)
            if k.any():
                a_x.loglog(u[k], sel["ignition_x0"].values[k] * 1e3, m, color=c, label=z)
                a_t.loglog(u[k], sel["ignition_time"].values[k] * 1e6, m, color=c, label=z)
        for a in (a_x, a_t):
            a.set_xscale("log")
            a.set_yscale("log")
            if (~ig).any():         # on the bottom axis, whatever the scale
                a.plot(u[~ig], np.zeros((~ig).sum()), "kx", ms=7, clip_on=False,
                       transform=a.get_xaxis_transform(), label="no ignition")
            if steady is not None:
                a.axvline(steady, color="k", ls="--", lw=0.8, label=f"steady threshold, {steady:.1f} m/s")
            a.set_xlabel(xlabel)
            a.grid(True, which="both", alpha=0.3)
            _log_labels(a.xaxis)
            _log_labels(a.yaxis)
            _log_margins(a, "x", u)             # no point on a corner
        _log_margins(a_x, "y", np.where(ig, sel["ignition_x0"].values, np.nan) * 1e3)
        _log_margins(a_t, "y", np.where(ig, sel["ignition_time"].values, np.nan) * 1e6)
        a_x.set_ylabel(r"run distance to ignition, $x_0$ (mm)")
        a_t.set_ylabel(r"time to ignition, $t$ ($\mu$s)")
        what = ds.attrs.get("label") or name
        if rest:
            what += " (" + ", ".join(f"{d} = {ds[d].values[0]:g}" for d in rest) + ")"
        _tag(a_x, "abcdefghijklmnopqrstuvwxyz"[2 * row % 26])
        _tag(a_t, "abcdefghijklmnopqrstuvwxyz"[(2 * row + 1) % 26])
        a_x.set_title(what, loc="right", fontsize="small")
        a_x.legend(fontsize="x-small")
    root = sweeps.get("/")
    title = (root.attrs.get("title") if root is not None else "") or "Run to ignition in the tube"
    fig.suptitle(title + r" (first ignition beyond $x_{face}$)", fontsize="medium")
    return fig


def brackets(u, ignited, rounds):
    """The bracket [lo, hi] (m/s) after each k-section round: the fastest
    run so far that did not ignite and the slowest that did (NaN where
    none yet); (round numbers, lo, hi)."""
    rs = np.unique(rounds)
    lo = np.array([np.max(u[(rounds <= r) & ~ignited], initial=-np.inf) for r in rs])
    hi = np.array([np.min(u[(rounds <= r) & ignited], initial=np.inf) for r in rs])
    return rs, np.where(np.isfinite(lo), lo, np.nan), np.where(np.isfinite(hi), hi, np.nan)


ZOOM = 0.1          # the zoom panel starts at the first round whose bracket is this narrow (of the first)


def _zoom_window(rs, lo, hi):
    """(x range, first round shown) of the zoom on the last rounds: the
    bracket of the first round whose bracket is ZOOM of the first's or
    narrower (the last round's if none), widened by a quarter each side."""
    w = hi - lo
    ok = np.flatnonzero(np.isfinite(w) & (w <= ZOOM * w[np.isfinite(w)][0])) if np.isfinite(w).any() else []
    i = int(ok[0]) if len(ok) else len(rs) - 1
    pad = 0.25 * (hi[i] - lo[i])
    return (lo[i] - pad, hi[i] + pad), int(rs[i])


def _runs_panel(a, u, ig, rounds, rs, lo, hi):
    """The runs of a search against their round (round 0 at the top), the
    bracket after each round as a grey bar."""
    for r, l, h in zip(rs, lo, hi):
        if np.isfinite(l) and np.isfinite(h):
            a.plot([l, h], [r, r], "-", color="0.6", lw=3, solid_capstyle="butt", zorder=1)
    a.plot(u[ig], rounds[ig], "o", color="tab:red", label="ignites", zorder=3)
    a.plot(u[~ig], rounds[~ig], "o", color="tab:blue", label="does not ignite", zorder=3)
    a.set_yticks(rs)
    a.set_ylim(rs.max() + 0.6, rs.min() - 0.6)
    a.set_ylabel("k-section round")


def fig_tube_threshold(ds):
    """The runs of a tube-threshold search: (a) each run's piston speed
    against its k-section round (red: ignites, blue: not), the bracket
    after each round as a grey bar; (b) the same over the last rounds
    (:func:`_zoom_window`), where the final bracket is wide enough to see,
    shaded; (c) the initial position of the igniting cell. The threshold
    (the final bracket's midpoint) dashed."""
    fig, ax = _fig(1, 3, w=4.0, h=3.7)
    u = ds["u_p"].values
    ig = ds["ignited"].values == 1
    rounds = ds["round"].values.astype(int)
    rs, lo, hi = brackets(u, ig, rounds)
    thr = float(result(ds, "u_p_threshold", np.nan))
    (x_lo, x_hi), r0 = _zoom_window(rs, lo, hi)
    _runs_panel(ax[0], u, ig, rounds, rs, lo, hi)
    _runs_panel(ax[1], u, ig, rounds, rs, lo, hi)
    ax[1].set_xlim(x_lo, x_hi)
    ax[1].set_ylim(rs.max() + 0.6, r0 - 0.6)
    shown = f"rounds {r0}-{rs.max()}" if rs.max() > r0 else f"round {r0}"
    ax[0].axvspan(x_lo, x_hi, color="tab:green", alpha=0.12, lw=0, label=f"zoomed in (b): {shown}")
    ax[2].plot(u[ig], ds["ignition_x0"].values[ig] * 1e3, "o", color="tab:red", label="ignites")
    ax[2].set_ylabel(r"run distance to ignition, $x_0$ (mm)")      # the igniting cell's initial position
    _plain(ax[2])
    for a, letter in zip(ax, "abc"):
        a.set_xlabel(r"piston speed, $u_p$ (m/s)")
        _plain(a, "x")
        _tag(a, letter)
        if np.isfinite(thr):
            a.axvline(thr, color="k", ls="--", lw=0.8, label=f"threshold {thr:.3f} m/s")
    if np.isfinite(thr):
        ax[1].axvspan(float(result(ds, "u_p_lo")), float(result(ds, "u_p_hi")), color="0.85", zorder=0,
                      label=f"final bracket, {float(result(ds, 'u_p_lo')):.3f}-{float(result(ds, 'u_p_hi')):.3f}")
    handles, labels = ax[0].get_legend_handles_labels()
    for h, lab in zip(*ax[1].get_legend_handles_labels()):
        if lab.startswith("final bracket"):       # drawn in (b) only, where it is wide enough to see
            handles.append(h)
            labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize="small")
    ax[1].xaxis.set_major_locator(ticker.MaxNLocator(4))
    at = ds.attrs
    fig.suptitle(f"Tube threshold: {at.get('drive')} drive, bed {float(at.get('length', 0)) * 1e3:g} mm, "
                 rf"dx = {float(at.get('dx', 0)) * 1e6:g} $\mu$m, $x_{{min}}$ = {float(at.get('x_min', 0)) * 1e3:g} mm",
                 fontsize="medium")
    return fig


def is_tube_threshold_sweep(sweeps: dict) -> bool:
    """Whether every sweep of a file is a transient threshold sweep (each
    point a tube threshold, ``[solver] threshold = true``)."""
    rest = [ds for k, ds in sweeps.items() if k != "/"]
    return bool(rest) and all(ds.attrs.get("study") == "transient" and int(ds.attrs.get("threshold", 0))
                              and "u_p_threshold" in ds for ds in rest)


def tube_thresholds(sweeps: dict):
    """The tube threshold (m/s) of each point of transient threshold sweeps,
    with its final bracket [u_p_lo, u_p_hi] as an error bar; a point that
    did not ignite up to the bracket's top as a triangle there ("none up
    to"); the experiments' 80-90 m/s band shaded. One point per sweep (the
    usual case: one option each): the sweeps side by side, labelled;
    otherwise one line per sweep against its first setting."""
    from .sweeps import EXPERIMENT
    names = [k for k in sweeps if k != "/"]
    single = all(sweeps[k]["u_p_threshold"].size == 1 for k in names)
    fig, (a,) = _fig(1, 1, w=6.4 if single else 5.0, h=3.8)
    a.axhspan(*EXPERIMENT, color="tab:green", alpha=0.15, lw=0,
              label=f"experiment, {EXPERIMENT[0]:g}-{EXPERIMENT[1]:g} m/s")
    none_label = "no ignition up to the bracket's top"
    for i, name in enumerate(names):
        ds = sweeps[name]
        u = ds["u_p_threshold"].values.ravel()
        lo, hi = ds["u_p_lo"].values.ravel(), ds["u_p_hi"].values.ravel()
        if single:
            x, label = np.array([float(i)]), None
        else:
            dim = ds["u_p_threshold"].dims[0]
            xlabel, xscale = _axis(ds, dim)
            x, label = ds[dim].values.ravel() * xscale, ds.attrs.get("label", name)
        ok = np.isfinite(u)
        if single and ok.any():
            a.annotate(f"{u[ok][0]:.2f}", (x[ok][0], u[ok][0]), xytext=(7, 0), textcoords="offset points",
                       va="center", fontsize="small")
        line = a.errorbar(x[ok], u[ok], yerr=[u[ok] - lo[ok], hi[ok] - u[ok]], fmt="o-" if not single else "o",
                          color="k" if single else None, capsize=3, label=label if not single else
                          ("tube threshold (final bracket)" if i == 0 else None))
        err = np.asarray(ds["error"].values, dtype=object).ravel() if "error" in ds else np.full(u.shape, "")
        none = ~ok & np.array(["does not ignite" in str(e) for e in err])
        if none.any():       # the bracket's top did not ignite: the point sits there, open
            top = embedded(ds.attrs.get("settings", "")).get("solver", {}).get("hi", np.nan)
            c = "k" if single else line[0].get_color()
            y_none = np.where(np.isfinite(hi[none]), hi[none], top)
            a.plot(x[none], y_none, "^", color=c, mfc="none", ms=8, label=none_label)
            if single:
                a.annotate(f"none up to {y_none[0]:g}", (x[none][0], y_none[0]), xytext=(0, -14),
                           textcoords="offset points", ha="center", fontsize="small")
            none_label = None
    if single:
        a.set_xticks(range(len(names)), [textwrap.fill(sweeps[k].attrs.get("label", k), 22) for k in names],
                     fontsize="small")
        a.set_xlim(-0.6, len(names) - 0.4)
        a.set_xlabel("sweep (the run file's [[sweep]] tables)")
    else:
        a.set_xlabel(xlabel)
    a.set_ylabel(r"tube threshold $u_p$ (m/s)")
    _tag(a, "a")
    y0, y1 = a.get_ylim()
    a.set_ylim(y0, y1 + 0.08 * (y1 - y0))          # the open triangles at the top show whole
    _plain(a)
    a.legend(fontsize="x-small", loc="best")
    root = sweeps.get("/")
    fig.suptitle((root.attrs.get("title") if root is not None else "") or "Tube thresholds", fontsize="medium")
    return fig
