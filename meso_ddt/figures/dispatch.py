"""The file-kind dispatcher (the top of :mod:`meso_ddt.figures`): which
figure ``meso-ddt plot`` draws for a steady, transient, sweep or
tube-threshold file (:func:`figure_for_file`), and :func:`plot_file`, which
saves it."""
from __future__ import annotations

import os

import xarray as xr
from matplotlib.figure import Figure

from ..params import ParameterError
from .ignition_map import ignition_map, is_map
from .steady import fig_steady
from .studies import fig_tube_threshold, is_tube_threshold_sweep, pop_plot, tube_thresholds
from .style import _check_output, save
from .sweeps import fig7, fig_bimodal, is_bimodal
from .transient import fig_transient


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
    sweep file's Fig. 7 (steady sweeps; a bimodal bed's threshold against its fine
    fraction when every sweep varies ``fine_fraction``), run-to-ignition map (transient
    sweeps) or ignition map (transient sweeps over two settings each), the tube thresholds of transient threshold
    sweeps, a tube-threshold file's runs. Raises ParameterError for
    anything else."""
    kind = file_kind(path)
    if kind == "tube_threshold":
        with xr.open_dataset(path, engine="netcdf4") as ds:
            return fig_tube_threshold(ds.load())
    if kind == "threshold":
        raise ParameterError([f"file = {path!r} is a threshold file: it holds only numbers "
                              f"(u_p_threshold = {_attr(path, 'u_p_threshold')} m/s), nothing to plot"])
    if kind == "sweep":
        from ..studies import open_sweeps
        sweeps = open_sweeps(path)
        if any(ds.attrs.get("study") == "transient" for k, ds in sweeps.items() if k != "/"):
            if is_tube_threshold_sweep(sweeps):                             # each point a tube threshold
                return tube_thresholds(sweeps)
            if all(is_map(ds) for k, ds in sweeps.items() if k != "/"):    # every sweep over two settings
                return ignition_map(sweeps)
            return pop_plot(sweeps)
        if is_bimodal(sweeps):
            return fig_bimodal(sweeps)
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
