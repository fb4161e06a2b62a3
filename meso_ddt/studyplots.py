"""Figures of the transient studies (issue 10 §5, DESIGN 8): the tube's
run-to-ignition map ("Pop plot") of a transient sweep and the runs of a
tube-threshold search. SI in the files, mm/us/m s-1 on the axes."""
from __future__ import annotations

import json

import numpy as np

from .spec import ParameterError

ZONE_STYLE = {"face": ("tab:red", "s"), "start-up": ("tab:orange", "^"), "steady-wave": ("tab:blue", "o")}


def _steady_threshold(base: dict):
    """The steady threshold (m/s) of a base run configuration's parameters."""
    from .params import Params
    from .steady import threshold
    p = Params(**{k: v for k, v in base.get("params", {}).items()})
    return threshold(p, N=int(base.get("spheres", {}).get("N", 100)), tol=0.01, lo=1.0, hi=1000.0).u_p_threshold


def pop_plot(sweeps: dict):
    """Distance (initial position x0, mm) and time (us) to the first
    ignition beyond x_face against the swept speed, log-log, one row per
    transient sweep; points coloured by zone, runs that did not ignite as
    crosses on the axis, the steady threshold of the base parameters as a
    dashed line."""
    from .plotting import _fig
    names = [k for k, ds in sweeps.items() if k != "/" and ds.attrs.get("study") == "transient"]
    if not names:
        raise ParameterError(["the sweep file holds no transient sweeps"])
    fig, ax = _fig(len(names), 2, w=4.6, h=3.6)
    for row, name in enumerate(names):
        ds = sweeps[name]
        dim = ds["wall_time"].dims[0]
        u = ds[dim].values
        rest = {d: 0 for d in ds["wall_time"].dims[1:]}        # a grid: its first line
        sel = ds.isel(rest) if rest else ds
        ig = sel["ignited"].values == 1
        zones = np.asarray(sel["ignition_zone"].values, dtype=object)
        a_x, a_t = ax[2 * row], ax[2 * row + 1]
        for z, (c, m) in ZONE_STYLE.items():
            k = ig & (zones == z)
            if k.any():
                a_x.loglog(u[k], sel["ignition_x0"].values[k] * 1e3, m, color=c, label=z)
                a_t.loglog(u[k], sel["ignition_time"].values[k] * 1e6, m, color=c, label=z)
        for a in (a_x, a_t):
            if (~ig).any():
                a.plot(u[~ig], np.full((~ig).sum(), a.get_ylim()[0] if ig.any() else 1.0), "kx",
                       label="no ignition")
            if dim == "u_p":
                base = json.loads(ds.attrs["settings"]).get("base", {})
                try:
                    a.axvline(_steady_threshold(base), color="k", ls="--", lw=0.8, label="steady threshold")
                except Exception:  # noqa: BLE001 - the figure does not need it
                    pass
            a.set_xlabel(f"{ds[dim].attrs.get('long_name', dim)} ({ds[dim].attrs.get('units', '')})")
            a.grid(True, which="both", alpha=0.3)
        a_x.set_ylabel("run distance to ignition, x0 (mm)")
        a_t.set_ylabel("time to ignition (us)")
        a_x.set_title(f"{ds.attrs.get('label') or name}", loc="left", fontsize="medium")
        a_x.legend(fontsize="small")
    fig.suptitle("Run to ignition in the tube (first ignition beyond x_face)", fontsize="medium")
    return fig


def fig_tube_threshold(ds):
    """The runs of a tube-threshold search: ignited or not against the
    piston speed, and the initial position of the igniting cell; the
    bracket and the threshold marked."""
    from .plotting import _fig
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
    ax[1].plot(u[ig], ds["ignition_x0"].values[ig] * 1e3, "o", color="tab:red")
    ax[1].set_ylabel("initial position of the igniting cell (mm)")
    thr = float(ds["u_p_threshold"])
    for a in ax:
        a.set_xlabel("piston speed u_p (m/s)")
        if np.isfinite(thr):
            a.axvline(thr, color="k", ls="--", lw=0.8, label=f"threshold {thr:.3f} m/s")
            a.axvspan(float(ds["u_p_lo"]), float(ds["u_p_hi"]), color="0.85")
    ax[0].legend(fontsize="small")
    ax[0].set_title("runs (numbers: round)", loc="left", fontsize="medium")
    fig.suptitle(f"Tube threshold: {ds.attrs.get('drive')} drive, bed {ds.attrs.get('length', 0) * 1e3:g} mm, "
                 f"dx {ds.attrs.get('dx', 0) * 1e6:g} um, x_min {ds.attrs.get('x_min', 0) * 1e3:g} mm",
                 fontsize="medium")
    return fig
