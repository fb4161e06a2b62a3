"""Figures of the transient studies (README, Transient studies): the tube's
run-to-ignition map ("Pop plot") of a transient sweep and the runs of a
tube-threshold search. SI in the files, mm/us/m s-1 on the axes."""
from __future__ import annotations

import numpy as np

from ..output import result
from ..spec import ParameterError
from ..tomlio import embedded
from .style import RUN_AXES as AXES, _fig, _log_labels, _plain, _tag, run_axis as _axis  # noqa: F401 (AXES)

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


def fig_tube_threshold(ds):
    """The runs of a tube-threshold search: ignited or not against the
    piston speed, and the initial position of the igniting cell; the
    bracket and the threshold marked."""
    fig, ax = _fig(1, 2, w=4.6, h=3.4)
    u = ds["u_p"].values
    ig = ds["ignited"].values == 1
    ax[0].plot(u[ig], np.ones(ig.sum()), "o", color="tab:red", label="ignites")
    ax[0].plot(u[~ig], np.zeros((~ig).sum()), "o", color="tab:blue", label="does not ignite")
    for k, (a, b) in enumerate(zip(u, ds["round"].values)):
        ax[0].annotate(str(int(b)), (a, 1.0 if ig[k] else 0.0), textcoords="offset points", xytext=(0, 6),
                       fontsize="x-small", ha="center")
    ax[0].set_yticks([0, 1], ["no", "yes"])
    ax[0].set_ylim(-0.5, 1.5)
    ax[0].set_ylabel(r"ignition beyond $x_{min}$")
    ax[1].plot(u[ig], ds["ignition_x0"].values[ig] * 1e3, "o", color="tab:red")
    ax[1].set_ylabel(r"initial position of the igniting cell, $x_0$ (mm)")
    _plain(ax[1])
    thr = float(result(ds, "u_p_threshold", np.nan))
    for a, letter in zip(ax, "ab"):
        a.set_xlabel(r"piston speed, $u_p$ (m/s)")
        _plain(a, "x")
        _tag(a, letter)
        if np.isfinite(thr):
            a.axvspan(float(result(ds, "u_p_lo")), float(result(ds, "u_p_hi")), color="0.85",
                      label="final bracket")
            a.axvline(thr, color="k", ls="--", lw=0.8, label=f"threshold {thr:.3f} m/s")
    ax[0].legend(fontsize="x-small", loc="center right")
    ax[0].set_title("runs (numbers: round)", loc="right", fontsize="small")
    at = ds.attrs
    fig.suptitle(f"Tube threshold: {at.get('drive')} drive, bed {float(at.get('length', 0)) * 1e3:g} mm, "
                 rf"dx = {float(at.get('dx', 0)) * 1e6:g} $\mu$m, $x_{{min}}$ = {float(at.get('x_min', 0)) * 1e3:g} mm",
                 fontsize="medium")
    return fig
