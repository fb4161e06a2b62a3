"""The Python API: every ``meso-ddt`` command as a function (docs/python.md).

    import meso_ddt as md
    ds = md.run("runs/hmx_piston_85p6.toml", set={"piston.u_p": 100.0})   # xarray.Dataset
    th = md.threshold(lo=80, hi=95, N=100, phi0=0.7)                        # steady threshold
    tt = md.tube_threshold("runs/tube_threshold.toml", lo=80, hi=95, workers=2)
    sw = md.sweep("runs/pop_plot.toml", workers=2)                          # xarray.DataTree
    fig = md.plot(ds)                                                       # matplotlib Figure

Each function returns what the command writes, read back from the file
(the same variables, attributes and bits); ``output=`` keeps that file,
without it the file goes to a temporary directory and is removed once
read, so the result stays in memory only. Bad input raises
:class:`~meso_ddt.params.ParameterError` whose ``errors`` list every
problem, one line each (the command line prints the same lines). The
command line (:mod:`meso_ddt.cli`) calls the ``compute_*`` functions of
this module, which write the file and return the command's summary;
the public functions add the reading back. SI units throughout (speeds
m/s, lengths m, times s).
"""
from __future__ import annotations

import contextlib
import copy
import os
import tempfile
from typing import TYPE_CHECKING

from . import tomlio
from .params import DEFAULT, ParameterError, check_value, param_spec, unknown_message
from .spec import Spec

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr

__all__ = ["steady_wave", "threshold", "run", "tube_threshold", "sweep", "plot", "parameters", "run_config",
           "sweep_config", "ParameterError"]

# the arguments the functions check (the command line's, with the same ranges)
ARG_SPECS = {
    "u_p": Spec("m s-1", "piston speed", 0.0),
    "N": Spec("1", "radial cells of the sphere", 2, None, False, kind="int"),
    "tol": Spec("m s-1", "bracket width to reach", 0.0),
    "lo": Spec("m s-1", "lower bracket", 0.0, optional=True),
    "hi": Spec("m s-1", "upper bracket", 0.0, optional=True),
    "method": Spec(kind="choice", choices=("numba", "scipy")),
    "workers": Spec("1", "LocalCluster processes", 1, None, False, kind="int", optional=True),
    "x_min": Spec("m", "ignition counted beyond", 0.0, None, False, optional=True),
    "inert": Spec(kind="bool"),
    "progress": Spec(kind="bool"),
}
CLOSURE_A_PHI0 = 0.655      # the porosity closure A is calibrated at (docs/closures.md)


def _check_args(errors: list, **values) -> None:
    """Every argument of ``values`` not allowed by :data:`ARG_SPECS` to ``errors``."""
    for name, v in values.items():
        msg = ARG_SPECS[name].check(name, v)
        if msg:
            errors.append(msg)
    lo, hi = values.get("lo"), values.get("hi")
    if all(isinstance(x, (int, float)) and ARG_SPECS["lo"].check("lo", x) is None for x in (lo, hi)) \
            and lo is not None and hi is not None and not lo < hi:
        errors.append(f"bracket lo = {lo!r}, hi = {hi!r} is not allowed: need lo < hi (m/s)")


def _check_output(errors: list, output, ending: str = ".nc", probe: bool = True) -> None:
    """``output`` checked before any work (a real block written and removed
    with ``probe``, so a full disk is found then)."""
    from .output import check_writable
    if output is not None:
        msg = check_writable(os.fspath(output), ending, probe=probe)
        if msg:
            errors.append(msg)


def _raise(errors: list) -> None:
    if errors:
        raise ParameterError(errors)


# -- inputs ----------------------------------------------------------------
def parameters(set=None, **values):
    """The :class:`~meso_ddt.params.Params` of the defaults changed by
    ``values`` (``phi0=0.7``, ``solid="murnaghan"``; SI units) and ``set``
    (``--set`` texts ``["phi0=0.7"]`` or a dict ``{"params.phi0": 0.7}``;
    a bare name means ``params.NAME``). Every problem is reported at once.

    >>> md.parameters(phi0=0.7).phi0
    0.7
    """
    errors, changes = [], {}
    sets = tomlio.settings(set, errors)
    for s in sets:
        s = _as_float(s)
        if s.section != "params":
            errors.append(f"{s.label}: {s.name} is not a parameter: the steady solver takes Params "
                          f"fields only (NAME or params.NAME); {s.section}.KEY belongs to a run file")
            continue
        msg = check_value(s.key, s.value) if param_spec(s.key) is not None else _unknown(s.key)
        if msg:
            errors.append(f"{s.label}: {msg}")
        changes[s.key] = s.value
    for name, v in values.items():
        msg = check_value(name, v) if param_spec(name) is not None else _unknown(name)
        if msg:
            errors.append(msg)
        changes.setdefault(name, v)
    _raise(errors)
    return DEFAULT.replace(**changes)


def _as_float(s):
    """A setting of a real-valued parameter given as an integer, as a float."""
    import dataclasses
    sp = param_spec(s.key) if s.section == "params" else None
    if sp is not None and sp.kind == "float" and isinstance(s.value, int) and not isinstance(s.value, bool):
        return dataclasses.replace(s, value=float(s.value))
    return s


def _unknown(name: str) -> str:
    """Unknown parameter ``name``, with a run file's key of that name as the hint."""
    from .transient.config import SCHEMA
    home = next((sec for sec, specs in SCHEMA.items() if name in specs), None)
    return unknown_message(name) + (f" ({name} is a key of [{home}]: --set {home}.{name}=...)"
                                    if home else "")


def run_config(config, set=None):
    """A validated :class:`~meso_ddt.transient.config.RunConfig` from a TOML
    path, a config dict (TOML layout) or a RunConfig, with ``set`` applied
    (``["grid.dx=1e-5", "phi0=0.7"]`` or ``{"grid.dx": 1e-5}``). Every problem
    at once; a file's at its line (``FILE:LINE: ...``), a setting's under
    its own name (``--set grid.dx=abc: ...``).

    >>> md.run_config("runs/hmx_piston_85p6.toml", set={"grid.dx": 2e-5}).dx
    2e-05
    """
    from .transient.config import SCHEMA, RunConfig, config_from_dict
    errors = []
    sets = tomlio.settings(set, errors)
    if isinstance(config, RunConfig) and not sets and not errors:
        return config
    text, path, base = "", None, None
    if isinstance(config, RunConfig):
        doc = copy.deepcopy(config.data)
    elif isinstance(config, dict):
        doc = copy.deepcopy(config)
    else:
        path = os.fspath(config)
        doc, text = tomlio.read(path)
        base = os.path.dirname(os.path.abspath(path))
    errors += tomlio.apply_settings(doc, sets, ("params",) + tuple(SCHEMA))
    try:
        cfg = config_from_dict(doc, (), base_dir=base)
    except ParameterError as e:
        errors += tomlio.annotate(e.errors, text, path, sets)
    _raise(errors)
    return cfg


def closure_note(p) -> str | None:
    """One line when closure A runs at a porosity other than the one it is
    calibrated at, else None."""
    if p.closure == "A" and abs(p.phi0 - CLOSURE_A_PHI0) > 1e-12:
        return (f"note: closure A is calibrated at phi0 = {CLOSURE_A_PHI0} (this run: phi0 = {p.phi0:g}); "
                f"it is used unchanged (docs/closures.md, Closure A)")
    return None


# -- results through the file ------------------------------------------------
@contextlib.contextmanager
def _target(output, name="result.nc"):
    """``output``, or a file in a temporary directory removed afterwards."""
    if output is not None:
        yield os.fspath(output)
        return
    with tempfile.TemporaryDirectory(prefix="meso_ddt-") as d:
        yield os.path.join(d, name)


def _load(path) -> xr.Dataset:
    import xarray as xr
    return xr.load_dataset(path, engine="netcdf4")


def _load_tree(path) -> xr.DataTree:
    import xarray as xr
    return xr.load_datatree(path, engine="netcdf4")


# -- steady -------------------------------------------------------------------
def _collect(errors: list, make, *args, **kwargs):
    """``make(*args, **kwargs)``, or None with its ParameterError's lines in ``errors``."""
    try:
        return make(*args, **kwargs)
    except ParameterError as e:
        errors += e.errors
        return None


def compute_steady(u_p, set=None, values=None, inert=False, N=100, method="numba", solver=None,
                   output=None):
    """Solve the steady wave of the parameters ``set``/``values``
    (:func:`parameters`) and write ``output`` (if given): (Params,
    Dataset, wall s, compile s). The ``meso-ddt steady`` command's work."""
    import time

    from ._numba import CompileTimer
    from .output import write_netcdf
    from .steady import solve
    errors = []
    p = _collect(errors, parameters, set, **(values or {}))
    _check_args(errors, u_p=u_p, N=N, method=method, inert=inert)
    _check_output(errors, output)
    _raise(errors)
    t0 = time.perf_counter()
    with CompileTimer() as ct:
        ds = solve(float(u_p), p, inert=inert, N=int(N), method=method, **(solver or {}))
    wall = time.perf_counter() - t0
    if output is not None:
        write_netcdf(ds, os.fspath(output))
    return p, ds, wall, ct.seconds


def steady_wave(u_p=85.6, inert=False, N=100, method="numba", solver=None, set=None, output=None,
           **values) -> xr.Dataset:
    """The steady compaction wave at piston speed ``u_p`` (m/s) with one
    hot-spot sphere of ``N`` radial cells (``meso-ddt steady``); ``values``
    and ``set`` change parameters (:func:`parameters`), ``solver`` the steady
    solver's options (``{"T_cut": 1800.0}``, K). Returns the file's Dataset
    (on ``xi`` (m) and ``r`` (m); ``ignited``, ``D`` (m/s), ``T_hat_peak``
    (K), ... as 0-d variables).

    >>> ds = md.steady_wave(85.6, inert=True, N=50)
    >>> float(ds.D)          # m/s
    297.5...
    """
    with _target(output) as path:
        compute_steady(u_p, set, values, inert, N, method, solver, path)
        return _load(path)


def compute_threshold(set=None, values=None, lo=1.0, hi=1000.0, tol=0.01, N=100, method="numba",
                      solver=None, output=None):
    """The steady ignition threshold of the parameters ``set``/``values``
    (:func:`parameters`) by bisection, written to ``output`` (if given):
    (Params, :class:`~meso_ddt.steady.ThresholdResult`). The ``meso-ddt
    threshold`` command's work."""
    from .output import write_netcdf
    from .steady import threshold as steady_threshold
    errors = []
    p = _collect(errors, parameters, set, **(values or {}))
    _check_args(errors, lo=lo, hi=hi, tol=tol, N=N, method=method)
    _check_output(errors, output)
    _raise(errors)
    r = steady_threshold(p, N=int(N), tol=float(tol), lo=float(lo), hi=float(hi), method=method,
                         **(solver or {}))
    if output is not None:
        write_netcdf(r.to_dataset(), os.fspath(output))
    return p, r


def threshold(lo=1.0, hi=1000.0, tol=0.01, N=100, method="numba", solver=None, set=None, output=None,
              **values) -> xr.Dataset:
    """The lowest piston speed (m/s) whose steady wave ignites, by bisection
    in [``lo``, ``hi``] (m/s; ``hi`` doubled if it does not ignite) to
    ``tol`` (m/s) (``meso-ddt threshold``); ``values``/``set`` change
    parameters (:func:`parameters`). Returns the file's Dataset: 0-d
    ``u_p_threshold``, ``u_p_lo``, ``u_p_hi`` (m s-1), ``D``, ``phi_f``,
    ``P_s_f`` (Pa).

    >>> th = md.threshold(lo=80, hi=95, N=50, tol=0.1)
    >>> float(th.u_p_threshold)          # m/s
    85.36...
    """
    with _target(output) as path:
        compute_threshold(set, values, lo, hi, tol, N, method, solver, path)
        return _load(path)


# -- transient ----------------------------------------------------------------
def compute_run(config, set=None, output=None, progress=True, restart=None):
    """A tube run written to ``output`` (required here): (RunConfig, summary
    dict). The ``meso-ddt run`` command's work."""
    from .transient import run_from_toml
    errors = []
    if output is None:
        errors.append("output = None: the run's file is required (-o FILE.nc)")
    _check_output(errors, output)
    _check_args(errors, progress=progress)
    cfg = _collect(errors, run_config, config, set)
    if cfg is not None and output is not None and cfg.checkpoint_every is not None and not errors:
        _check_output(errors, f"{os.fspath(output)}.restart.nc", probe=False)   # the restart file beside it
    _raise(errors)
    return cfg, run_from_toml(cfg, (), os.fspath(output), progress=progress, restart=restart)


def run(config, set=None, output=None, progress=True, restart=None) -> xr.Dataset:
    """A transient piston-driven tube run (``meso-ddt run``) of ``config``
    (a TOML path, a config dict in the TOML layout or a RunConfig) with
    ``set`` applied (:func:`run_config`). ``progress``: the bar (terminal
    or notebook). ``restart``: a restart file of an interrupted run of
    ``output``. Returns the file's Dataset: fields on ``(t_frame, cell)``
    (``x`` in m, ``T`` in K, ...), the radial profiles on ``(t_profile,
    cell, r)``, the run's record (``ignited``, ``D_measured`` m/s, ...).

    >>> ds = md.run("runs/hmx_piston_85p6.toml", set={"grid.length": 2e-3}, progress=False)
    >>> int(ds.ignited)
    0
    """
    if restart is not None and output is None:
        raise ParameterError([f"restart = {os.fspath(restart)!r} needs output=, the interrupted run's "
                              f"file that the restart appends to"])
    with _target(output) as path:
        compute_run(config, set, path, progress, restart)
        return _load(path)


def _cluster_args(errors, workers, client, scheduler):
    _check_args(errors, workers=workers)
    given = [n for n, v in (("workers", workers), ("client", client), ("scheduler", scheduler))
             if v is not None]
    if len(given) > 1:
        errors.append(f"{' and '.join(given)} exclude each other: give one (workers starts a "
                      f"LocalCluster on 127.0.0.1; client and scheduler bring their own workers)")


def compute_tube_threshold(config, set=None, lo=None, hi=None, tol=0.05, x_min=None, workers=None,
                           client=None, scheduler=None, security=None, output=None, progress=True):
    """The tube threshold, written to ``output`` (if given): (RunConfig,
    Dataset). The ``meso-ddt tube-threshold`` command's work."""
    from .studies.tube import tube_threshold as tube
    errors = []
    _check_args(errors, lo=lo, hi=hi, tol=tol, x_min=x_min, progress=progress)
    _cluster_args(errors, workers, client, scheduler)
    _check_output(errors, output)
    try:
        cfg = run_config(config, set)
    except ParameterError as e:
        errors += e.errors
    _raise(errors)
    ds = tube(cfg, (), lo=lo, hi=hi, tol=tol, x_min=x_min, workers=workers, scheduler=scheduler,
              client=client, output=None if output is None else os.fspath(output), progress=progress,
              security=security)
    return cfg, ds


def tube_threshold(config, set=None, lo=None, hi=None, tol=0.05, x_min=None, workers=None, client=None,
                   scheduler=None, security=None, output=None, progress=True) -> xr.Dataset:
    """The tube's ignition threshold (``meso-ddt tube-threshold``): the
    lowest piston speed (m/s) at which a cell initially beyond ``x_min``
    (m; default the config's ``spheres.x_face``) ignites, by k-section in
    [``lo``, ``hi``] (m/s; default 0.8x/1.2x the steady threshold) to
    ``tol`` (m/s). ``workers``: a LocalCluster of that many processes on
    127.0.0.1 (default one per core); ``client``: your own
    ``distributed.Client``; ``scheduler``: an address. Returns the file's
    Dataset (0-d ``u_p_threshold``; every run along ``run``).

    >>> tt = md.tube_threshold("runs/tube_threshold.toml", lo=80, hi=95, workers=2)
    >>> float(tt.u_p_threshold)          # m/s
    85.5...
    """
    with _target(output) as path:
        compute_tube_threshold(config, set, lo, hi, tol, x_min, workers, client, scheduler, security,
                               path, progress)
        return _load(path)


# -- studies -----------------------------------------------------------------------
def sweep_config(config):
    """A validated :class:`~meso_ddt.studies.SweepConfig` from a TOML path, a
    dict (TOML layout) or a SweepConfig; errors at their line.

    >>> md.sweep_config("runs/sweep_small.toml").n_points
    7
    """
    from .studies import SweepConfig, load_config, parse_config
    if isinstance(config, SweepConfig):
        return config
    if isinstance(config, dict):
        return parse_config(copy.deepcopy(config), "")
    return load_config(os.fspath(config))


def compute_sweep(config, output=None, workers=None, client=None, scheduler=None, security=None,
                  progress=True):
    """Every sweep of ``config``, written to ``output`` (resumed if it holds
    some of the points): (SweepConfig, DataTree). The ``meso-ddt sweep``
    command's work."""
    from .studies import run_sweeps
    errors = [] if output is not None else ["output = None: the sweep's file is required (-o FILE.nc)"]
    _check_args(errors, progress=progress)
    _cluster_args(errors, workers, client, scheduler)
    _check_output(errors, output)
    try:
        cfg = sweep_config(config)
    except ParameterError as e:
        errors += e.errors
    _raise(errors)
    return cfg, run_sweeps(cfg, os.fspath(output), scheduler, client=client, progress=progress,
                           n_workers=workers, security=security)


def sweep(config, output=None, workers=None, client=None, scheduler=None, security=None,
          progress=True) -> xr.DataTree:
    """A parameter study (``meso-ddt sweep``): every ``[[sweep]]`` of
    ``config`` (a TOML path, a dict or a SweepConfig), steady ignition
    thresholds or transient tube runs, on Dask (``workers``, ``client`` or
    ``scheduler`` as in :func:`tube_threshold`). With ``output`` an
    existing file is resumed. Returns the file as an ``xarray.DataTree``:
    one child per sweep (``u_p_threshold`` m/s, ... on the swept
    parameters), the counts on the root.

    >>> sw = md.sweep("runs/sweep_small.toml", workers=2)
    >>> sw["gamma"].u_p_threshold.values        # m/s
    array([...])
    """
    with _target(output) as path:
        compute_sweep(config, path, workers, client, scheduler, security, progress)
        return _load_tree(path)


# -- figures ---------------------------------------------------------------------
PLOT_KINDS = "steady, transient, sweep and tube-threshold files"


def plot(data, output=None):
    """The figure ``meso-ddt plot`` draws (a steady wave's overview, a
    transient run's x-t diagrams, a sweep's Fig. 7 or run-to-ignition map,
    a tube threshold's runs) of ``data``: a file path, or a Dataset or
    DataTree these functions returned. ``output`` (.png, .pdf, .svg) saves
    it. Returns the ``matplotlib.figure.Figure``.

    >>> fig = md.plot(md.steady_wave(85.6, inert=True, N=50), output="steady.png")
    """
    from .figures import figure_for_file, save
    from .figures.style import _check_output as check_figure_path
    if output is not None:
        check_figure_path(output)               # before drawing: the ending, the directory
    with _as_file(data) as path:
        _refuse_unplottable(path, data if isinstance(data, (str, os.PathLike)) else "data")
        fig = figure_for_file(path)
    if output is not None:
        save(fig, os.fspath(output))
    return fig


@contextlib.contextmanager
def _as_file(data):
    """A file of ``data``: the path itself, or a temporary netCDF file."""
    if isinstance(data, (str, os.PathLike)):
        yield os.fspath(data)
        return
    import xarray as xr
    with _target(None, "plot.nc") as path:
        if isinstance(data, xr.DataTree):
            from .studies import write_sweeps
            write_sweeps(path, dict(data.attrs), {k: v.to_dataset() for k, v in data.children.items()})
        elif isinstance(data, xr.Dataset):
            from .output import write_netcdf
            write_netcdf(data, path)
        else:
            raise ParameterError([f"data = {type(data).__name__}: must be a file path, an xarray.Dataset "
                                  f"or an xarray.DataTree ({PLOT_KINDS})"])
        yield path


def _refuse_unplottable(path, name) -> None:
    """A steady threshold file holds numbers only: say so, and what plots."""
    import xarray as xr
    try:
        with xr.open_dataset(path, engine="netcdf4") as ds:
            numbers = "u_p_threshold" in ds and not ds.sizes and "meso_ddt_kind" not in ds.attrs
            values = tuple(float(ds[v]) for v in ("u_p_threshold", "u_p_lo", "u_p_hi")) if numbers else ()
    except (OSError, ValueError, KeyError):
        return                          # figure_for_file says what is wrong with it
    if numbers:
        raise ParameterError([
            f"file = {os.fspath(name)!r} is a steady threshold file: it holds numbers only "
            f"(u_p_threshold = {values[0]:.3f} m/s, no ignition at {values[1]:.3f}, ignition at "
            f"{values[2]:.3f}); meso-ddt plot draws {PLOT_KINDS} (the wave at a speed: "
            f"meso-ddt steady --up U -o FILE.nc)"])
