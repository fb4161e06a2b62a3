"""The sweep figures: the paper's Fig. 7 (ignition threshold over each
sweep of a steady sweep file), :func:`fig7_closures` (several sweep
files, e.g. closures A and B, overlaid) and :func:`fig_bimodal` (the
threshold of a two-class bed against its fine fraction, one curve per
partition rule; docs/size_classes.md)."""
from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..params import ParameterError
from .style import PARAM_LABELS, _fig, _log_labels, _plain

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
    from ..params import DEFAULT
    from ..tomlio import embedded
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
            _baseline_point(a, ds, _COLOURS[i % len(_COLOURS)], first=i == 0,
                            file_baseline=_file_baseline(sweeps))
        a.set_xlabel(_param_label(dim0)[0])
        a.set_ylabel(r"threshold piston speed, $u_p$ (m/s)")
        if dim0 == "R":
            a.set_xscale("log")
            xs = np.unique(np.concatenate([sw[name][dim0].values for sw in sweeps_by_label.values()
                                           if name in sw])) * _param_label(dim0)[1]
            _log_labels(a.xaxis, value_ticks(xs))
        else:
            _plain(a, "x")
        a.set_ylim(0, None)
        _plain(a)
        a.legend(fontsize="x-small")
        a.set_title(label if label.startswith("(") else f"({letter}) {label}", loc="left",
                    fontsize="medium")
    fig.suptitle(title + _solver_text(sweeps_by_label), fontsize="medium")
    return fig


MAX_VALUE_TICKS = 8       # a log axis of this many swept values or fewer has its ticks at them


def value_ticks(values):
    """The ticks of a log axis of swept ``values`` (in the axis' units): all
    of them if :data:`MAX_VALUE_TICKS` or fewer, else those of mantissa 1,
    2.5 or 5 (2.5, 5, 10, 25, 50, 100 of Fig. 7's R: the baseline 25 um
    among them; not 2 too, whose 20 would touch 25) if at least three,
    else None (the decades)."""
    v = np.unique(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    if v.size <= MAX_VALUE_TICKS:
        return v if v.size else None
    m = v / 10.0 ** np.floor(np.log10(v) + 1e-9)
    nice = v[np.any(np.isclose(m[:, None], [1.0, 2.5, 5.0], rtol=1e-9), axis=1)]
    return nice if nice.size >= 3 else None


def _solver_text(sweeps_by_label):
    """', N = 100 sphere cells, tol = 0.01 m/s': the steady solver's
    resolution and the bisection tolerance, where every sweep has the
    same ("" where they differ: the files' titles should say)."""
    got = {(ds.attrs.get("N"), ds.attrs.get("tol")) for sw in sweeps_by_label.values()
           for k, ds in sw.items() if k != "/"}
    got.discard((None, None))
    if len(got) != 1:
        return ""
    N, tol = got.pop()
    return (f" (N = {int(N)} sphere cells" if N is not None else " (") + \
        (f", tol = {float(tol):g} m/s)" if tol is not None else ")")


def _hits(ds, base, dims):
    """{dim: index} of the grid points at the baseline values of ``dims``
    (None if one is not a grid value)."""
    out = {}
    for d in dims:
        hit = np.flatnonzero(np.isclose(ds[d].values, base.get(d, np.nan), rtol=1e-9, atol=0.0))
        if not hit.size:
            return None
        out[d] = int(hit[0])
    return out


def _file_baseline(sweeps):
    """The threshold (m/s) at the full baseline, from the first sweep of a
    file that has the baseline as one of its points (every sweep of a file
    shares its solver settings), else NaN."""
    for k, ds in sweeps.items():
        if k == "/" or "u_p_threshold" not in ds:
            continue
        dims = list(ds["u_p_threshold"].dims)
        hit = _hits(ds, sweep_baseline(ds), dims)
        if hit is not None:
            v = float(ds["u_p_threshold"].isel(hit))
            if np.isfinite(v):
                return v
    return np.nan


def _baseline_point(a, ds, colour, first, file_baseline=np.nan):
    """The threshold at the baseline, as an open star at the baseline value
    of the sweep's parameter: on the line of a grid whose other parameters
    are at their baseline (interpolated along it where the baseline is not a
    point of the sweep); where no line is (a grid of P_Y/Y = 2, 4 and a
    baseline 3), the file's threshold at the full baseline
    (``file_baseline``, :func:`_file_baseline`), the same configuration."""
    thr = ds["u_p_threshold"]
    dims = list(thr.dims)
    base = sweep_baseline(ds)
    if dims[0] not in base:
        return
    x0 = base[dims[0]]
    where = ", ".join(_param_value(d, base[d]) for d in dims if d in base)
    hit = _hits(ds, base, dims[1:])
    x = ds[dims[0]].values
    if hit is None:
        if not (np.isfinite(file_baseline) and x.min() <= x0 <= x.max()):
            return
        u0, how = file_baseline, ""
    else:
        u = thr.isel(hit).values
        ok = np.isfinite(u)
        if ok.sum() < 1 or not (x[ok].min() <= x0 <= x[ok].max()):
            return
        order = np.argsort(x[ok])
        u0 = float(np.interp(x0, x[ok][order], u[ok][order]))
        how = "" if np.isclose(x[ok], x0, rtol=1e-9, atol=0.0).any() else " (interpolated)"
    a.plot([x0 * _param_label(dims[0])[1]], [u0], "*", ms=12, mfc="none", mec=colour, mew=1.3, zorder=5,
           label=f"baseline, {where}{how}" if first else None)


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


def is_bimodal(sweeps: dict) -> bool:
    """True if every sweep of a steady sweep file varies ``fine_fraction`` alone."""
    names = [k for k in sweeps if k != "/"]
    return bool(names) and all(list(sweeps[k]["u_p_threshold"].dims) == ["fine_fraction"] for k in names)


def fig_bimodal(sweeps: dict) -> Figure:
    """Threshold piston speed (m/s) of a two-class bed against the mass
    fraction of its finer class (%), one curve per sweep (a partition
    rule), the experimental 80-90 m/s band shaded; the end points are the
    monodisperse beds of the coarse (0 %) and the fine (100 %) grains.
    Failed points are crosses on the axis."""
    root = sweeps.get("/")
    title = (root.attrs.get("title") if root is not None else "") or "Bimodal bed"
    fig, ax = _fig(1, 1, w=6.0, h=4.0)
    a = ax[0]
    a.axhspan(*EXPERIMENT, color="tab:green", alpha=0.15, lw=0,
              label=f"experiment, {EXPERIMENT[0]:g}-{EXPERIMENT[1]:g} m/s")
    for i, name in enumerate(k for k in sweeps if k != "/"):
        ds = sweeps[name]
        _threshold_curves(a, ds, ds.attrs.get("label", "") or name, _COLOURS[i % len(_COLOURS)],
                          _STYLES[i % len(_STYLES)], many=True)
    a.set_xlabel(_param_label("fine_fraction")[0])
    a.set_ylabel(r"threshold piston speed, $u_p$ (m/s)")
    a.set_title("(a) 0 %: the coarse grains alone, 100 %: the fine grains alone", loc="left",
                fontsize="medium")
    a.text(0.02, 0.02, "a class under 1 % of the mass takes no part in the ignition test",
           transform=a.transAxes, fontsize="x-small", color="0.3")
    a.set_ylim(0, None)
    _plain(a)
    _plain(a, "x")
    a.legend(fontsize="x-small")
    fig.suptitle(title, fontsize="medium")
    return fig
