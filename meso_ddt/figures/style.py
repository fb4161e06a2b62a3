"""Shared pieces of the figures (the bottom of :mod:`meso_ddt.figures`):
units and labels, the Agg-canvas Figure, panel tags, tick labels without
offset text, log-axis labels as plain numbers, and :func:`save`.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas,
so importing this package never changes the pyplot backend.
"""
from __future__ import annotations

import os

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib import ticker
from matplotlib.figure import Figure

from ..params import ParameterError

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
    "fine_fraction": ("mass fraction of the fine grains (%)", 100.0),
}
# a swept run setting of a transient study: (axis label, scale from SI)
RUN_AXES = {"u_p": (r"piston speed, $u_p$ (m/s)", 1.0), "dx": (r"cell size, $dx$ ($\mu$m)", 1e6),
            "t_ramp": (r"ramp time, $t_{ramp}$ ($\mu$s)", 1e6), "accel": (r"piston acceleration (m/s$^2$)", 1.0),
            "length": ("bed length (mm)", 1e3), "x_face": (r"$x_{face}$ (mm)", 1e3)}


# ----------------------------------------------------------------------
def _fig(nrows, ncols, w=4.2, h=3.2):
    fig = Figure(figsize=(w * ncols, h * nrows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    return fig, axes


def _tag(ax, letter):
    ax.set_title(f"({letter})", loc="left", fontsize="medium")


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


# "nice" mantissas of the ticks of a log axis spanning less than a decade,
# coarse to fine: the first that gives at least NICE_MIN ticks in view
NICE = ((1.0, 2.0, 5.0), (1.0, 1.5, 2.0, 3.0, 5.0, 7.0), (1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0),
        (1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.8, 2.0, 2.2, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0, 7.0, 8.0, 9.0))
NICE_MIN = 4


def _span(axis):
    """Decades in view of a log axis (9 when unknown)."""
    lo, hi = sorted(axis.get_view_interval()) if axis is not None else (1.0, 1e9)
    return np.log10(hi / lo) if lo > 0 and hi > 0 else 9.0


class _LogTicks(ticker.Locator):
    """Major ticks of a log axis: the decades over a decade or more, else
    the coarsest "nice" values (:data:`NICE`) that put :data:`NICE_MIN` or
    more ticks in view (80 to 200: 80, 100, 120, 150, 200; over a narrower
    span, evenly spaced values, as on a linear axis), or the given
    ``values`` (the points of a sweep), all labelled by :class:`_LogLabels`."""

    def __init__(self, values=None):
        self.values = None if values is None else np.unique(np.asarray(values, dtype=float))

    def __call__(self):
        lo, hi = sorted(self.axis.get_view_interval())
        return self.tick_values(lo, hi)

    def tick_values(self, vmin, vmax):
        lo, hi = sorted((vmin, vmax))
        if self.values is not None:
            return self.values
        if not (lo > 0 and hi > lo):
            return np.array([])
        k0, k1 = int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi)))
        if np.log10(hi / lo) >= 1.0:
            return 10.0 ** np.arange(k0, k1 + 1)
        for subs in NICE:
            v = np.array([m * 10.0 ** k for k in range(k0, k1 + 1) for m in subs])
            inside = v[(v >= lo * (1 - 1e-9)) & (v <= hi * (1 + 1e-9))]
            if inside.size >= NICE_MIN:
                return v
        # a narrow span (a factor under ~1.5): a log axis there is nearly linear
        v = ticker.MaxNLocator(5, steps=[1, 2, 2.5, 5, 10]).tick_values(lo, hi)
        return v[v > 0]


class _LogLabels(ticker.Formatter):
    """Tick labels of a log axis as plain numbers (5, 10, 20, not 10^1):
    every major tick (:class:`_LogTicks`; evenly spaced ones, over a narrow
    span, with the decimals of their spacing) and, over one to two decades,
    the minor 2 and 5 (under one decade the major ticks are dense enough)."""

    def __init__(self, minor=False):
        self.minor = minor
        self.ticks = ()

    def set_locs(self, locs):
        self.ticks = tuple(locs)            # the axis' ticks, before it asks for their labels

    def __call__(self, v, pos=None):
        if not v > 0:
            return ""
        if not self.minor:
            d = np.diff(np.sort(np.asarray(self.ticks, dtype=float)))
            if d.size > 1 and np.allclose(d, d[0], rtol=1e-6) and d[0] > 0:     # evenly spaced: 0.49, 0.50
                return f"{v:.{max(0, int(np.ceil(-np.log10(d[0]) - 1e-9)))}f}"
            return f"{v:.3g}"
        m = v / 10.0 ** np.floor(np.log10(v) + 1e-9)
        if 1.0 <= _span(self.axis) < 2.0 and any(np.isclose(m, s) for s in (2.0, 5.0)):
            return f"{v:.3g}"
        return ""


def _log_labels(axis, values=None):
    """Plain-number labels (:class:`_LogLabels`) on the log ``axis``
    (an ``Axes.xaxis`` or ``yaxis``), the major ticks of :class:`_LogTicks`
    (at ``values``, if given: the swept values of a sweep axis, and then
    no minor tick is labelled)."""
    axis.set_major_locator(_LogTicks(values))
    axis.set_major_formatter(_LogLabels())
    axis.set_minor_formatter(_LogLabels(minor=True) if values is None else ticker.NullFormatter())
    xy = axis.axis_name
    rc = mpl.rcParams
    axis.set_tick_params(which="minor", pad=rc[f"{xy}tick.major.size"] + rc[f"{xy}tick.major.pad"]
                         - rc[f"{xy}tick.minor.size"])      # minor labels level with the major ones


def _log_margins(a, axis, values, frac=0.06):
    """Limits of a log ``axis`` ("x" or "y") of axes ``a`` around the
    finite positive ``values`` with ``frac`` of their span (in log) free
    on each side, so that no point sits on a corner."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if not v.size:
        return
    lo, hi = np.log10(v.min()), np.log10(v.max())
    pad = frac * (hi - lo) if hi > lo else 0.02
    (a.set_xlim if axis == "x" else a.set_ylim)(10.0 ** (lo - pad), 10.0 ** (hi + pad))


def run_axis(ds, dim):
    """(label, scale) of a swept coordinate."""
    if dim in RUN_AXES:
        return RUN_AXES[dim]
    units = str(ds[dim].attrs.get("units", "")).replace("m s-1", "m/s")
    name = ds[dim].attrs.get("long_name", dim)
    return (f"{name} ({units})" if units else name), 1.0


def _need(ds, names, what):
    missing = [n for n in names if n not in ds.variables]
    if missing:
        raise ParameterError([f"{what} needs variable(s) {', '.join(missing)}, which the file lacks"])



def _check_output(output) -> str:
    output = os.fspath(output)
    ext = os.path.splitext(output)[1].lower()
    if ext not in FORMATS:
        raise ParameterError([f"output = {output!r}: the figure file must end in "
                              f"{', '.join(FORMATS)}"])
    from ..output import check_writable
    msg = check_writable(output, ext)
    if msg:
        raise ParameterError([msg])
    return output


def save(fig: Figure, output: str) -> str:
    """Write ``fig`` to ``output`` (.png, .pdf or .svg, 150 dpi); returns it."""
    output = _check_output(output)
    fig.savefig(output, dpi=150)
    return output

