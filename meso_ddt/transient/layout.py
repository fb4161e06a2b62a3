"""The layout of a transient file (README, "Output files"): the one encoder of its two
forms, the file streamed frame by frame (:class:`~.writer.FrameWriter`)
and the frames kept in memory as a Dataset (:func:`frames_dataset`).

Dimensions ``t_frame`` (unlimited) and ``cell``, with ``t_profile``
(unlimited, the radial profiles' own coarser cadence) and ``r`` where
profiles are written. Every variable is a :class:`Var` of
:meth:`FrameLayout.variables`: its dimensions, storage type, CF attributes
(those of :mod:`meso_ddt.output`), chunking and compression. The cell
fields are on ``(t_frame, cell)``, with ``x(t_frame, cell)`` the auxiliary
coordinate each of them names in ``coordinates``; the per-frame scalars
on ``t_frame``; the per-cell variables (:data:`~.fields.CELL_VARS`, the
front arrival times) on ``cell``, those of the last frame; scalar results
are 0-d variables, settings and the run's record global attributes
(:func:`split_scalars`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..output import dtype_of, global_attrs, scalar_vars, split_results, var_attrs
from .fields import CELL_FIELDS, CELL_VARS, FRAME_SCALARS, PROFILE_FIELDS

if TYPE_CHECKING:          # imported where used: `meso-ddt run` never loads xarray (or pandas)
    import xarray as xr

KIND = "transient"
TITLE = "meso_ddt transient compaction run"
# summary entries a file does not keep: the piston speed is already a
# setting (the run's info), the output path is the file's own
NOT_IN_FILE = ("u_p", "output")

# what a variable holds, i.e. where its values come from in a frame
FRAME_TIME, CELL_INDEX, PROFILE_TIME, RADIUS = "frame_time", "cell_index", "profile_time", "radius"
FIELD, PROFILE, FRAME_SCALAR, CELL_VAR = "field", "profile", "frame_scalar", "cell_var"

# Fields stored without deflate: they differ in their low bits from cell
# to cell and frame to frame, so that deflate (level 1, with shuffle) keeps
# 60-85 % of their bytes, slowly: deflating them too takes twice the
# writer's CPU time for a file 15 % smaller (the reference run with
# stop = "never": 62.5 MB against 73.4 MB; docs/output.md). The other
# fields (long runs of one value ahead of the front and on the compacted
# plateau, a few flag values) and the profiles compress to 2-45 %, fast.
RAW_FIELDS = ("x", "u", "P", "P_s", "beta", "e_diss", "e_num", "S_hat", "e_uniform")


@dataclass(frozen=True)
class Var:
    """One variable of the layout: ``dims``, storage ``dtype`` and ``role``
    (what it holds: the module's role names). ``coord``: a coordinate
    variable (no _FillValue: CF); ``on_x``: a field that names ``x`` in
    its ``coordinates``; ``chunks`` and ``compress`` (lossless deflate with
    shuffle: the profiles and the fields not in :data:`RAW_FIELDS`)."""

    name: str
    dims: tuple
    dtype: type
    role: str
    coord: bool = False
    on_x: bool = False
    chunks: tuple | None = None
    compress: bool = False

    @property
    def attrs(self) -> dict:
        """CF attributes (:func:`meso_ddt.output.var_attrs`)."""
        return var_attrs(self.name, KIND)

    def nc_attrs(self) -> dict:
        """Attributes of the netCDF variable: :attr:`attrs`, and
        ``coordinates`` for a field on ``x``."""
        return {**self.attrs, "coordinates": "x"} if self.on_x else self.attrs

    def nc_args(self) -> dict:
        """Keyword arguments of ``netCDF4.Dataset.createVariable``."""
        kw = {"fill_value": False} if self.coord else {}
        if self.chunks is not None:
            kw["chunksizes"] = self.chunks
        if self.compress:
            kw.update(zlib=True, complevel=1, shuffle=True)
        return kw

    def encoding(self) -> dict:
        """The same layout as an xarray encoding, so that writing the
        in-memory Dataset gives the streamed file's storage."""
        enc = {"dtype": np.dtype(self.dtype)}
        if self.coord:
            enc["_FillValue"] = None
        if self.chunks is not None:
            enc["chunksizes"] = self.chunks
        if self.compress:
            enc.update(zlib=True, complevel=1, shuffle=True)
        return enc


@dataclass(frozen=True)
class FrameLayout:
    """The layout of the file of a run with ``n_cells`` (already strided)
    cells, the per-cell ``fields`` and, with ``n_r`` radial cells, the
    sphere profiles."""

    n_cells: int
    fields: tuple = CELL_FIELDS
    n_r: int | None = None

    @property
    def profiles(self) -> tuple:
        return PROFILE_FIELDS if self.n_r is not None else ()

    def dims(self) -> dict:
        """Dimension sizes (None: unlimited), in the order they are created."""
        d = {"t_frame": None, "cell": self.n_cells}
        if self.n_r is not None:
            d.update(t_profile=None, r=self.n_r)
        return d

    def variables(self) -> tuple:
        """Every variable but the scalar results, in the order they are created."""
        n = self.n_cells
        out = [Var("t_frame", ("t_frame",), np.float64, FRAME_TIME, coord=True),
               Var("cell", ("cell",), np.int32, CELL_INDEX, coord=True)]
        if self.n_r is not None:
            out += [Var("t_profile", ("t_profile",), np.float64, PROFILE_TIME, coord=True),
                    Var("r", ("r",), np.float64, RADIUS, coord=True)]
            out += [Var(name, ("t_profile", "cell", "r"), np.float32, PROFILE, chunks=(1, n, self.n_r),
                        compress=True) for name in PROFILE_FIELDS]
        out += [Var(name, ("t_frame", "cell"), dtype_of(name), FIELD, on_x=name != "x", chunks=(1, n),
                    compress=name not in RAW_FIELDS) for name in self.fields]
        out += [Var(name, ("t_frame",), np.float64, FRAME_SCALAR) for name in FRAME_SCALARS]
        out += [Var(name, ("cell",), np.float64, CELL_VAR) for name in CELL_VARS]
        return tuple(out)


def file_scalars(values: dict) -> dict:
    """The scalars of a run's summary that its file keeps: numbers and
    text, less :data:`NOT_IN_FILE` (arrays and missing values are not
    scalars of the file)."""
    return {k: v for k, v in values.items() if isinstance(v, (int, float, str)) and k not in NOT_IN_FILE}


def split_scalars(info: dict, summary: dict | None = None) -> tuple[dict, dict]:
    """(results, attributes) of a run's scalars: its ``info`` (the
    settings and set-up known at the start) updated by the
    :func:`file_scalars` of its ``summary``. Results are 0-d variables,
    the rest (settings, the record) global attributes
    (:func:`meso_ddt.output.split_results`)."""
    return split_results({**info, **file_scalars(summary or {})}, KIND)


def _stack(frames, key):
    return np.array([f[1][key] for f in frames])


def _values(v: Var, frames, prof, cells, r):
    """The in-memory values of ``v``: as stored, except a field the file
    packs into fewer bits (float32 profiles), which keeps the computed
    values (the encoding holds the storage type)."""
    if v.role == FRAME_TIME:
        a = np.array([f[0] for f in frames])
    elif v.role == CELL_INDEX:
        a = np.asarray(cells)
    elif v.role == PROFILE_TIME:
        a = np.array([f[0] for f in prof])
    elif v.role == RADIUS:
        a = np.asarray(r)
    elif v.role == PROFILE:
        return _stack(prof, v.name)
    elif v.role == FIELD:
        a = _stack(frames, v.name)
    elif v.role == FRAME_SCALAR:
        a = np.array([f[2][v.name] for f in frames])
    else:
        a = np.asarray(frames[-1][1][v.name])
    return a.astype(v.dtype, copy=False)


def frames_dataset(frames, cells, info, toml_text, summary, fields=CELL_FIELDS, r=None) -> xr.Dataset:
    """The frames kept in memory, ``[(t, fields, scalars), ...]``, as the
    Dataset of the file :class:`~.writer.FrameWriter` streams (the same
    :class:`FrameLayout`; ``r`` the sphere's radial cell centres, m, if
    profiles were kept: the frames whose fields hold them), with the
    scalars of ``info`` and ``summary`` (:func:`split_scalars`)."""
    import xarray as xr
    layout = FrameLayout(len(cells), tuple(fields), None if r is None else len(r))
    prof = [f for f in frames if PROFILE_FIELDS[0] in f[1]]
    coords, data = {}, {}
    for v in layout.variables():
        var = xr.Variable(v.dims, _values(v, frames, prof, cells, r), v.attrs, encoding=v.encoding())
        (coords if v.coord or v.name == "x" else data)[v.name] = var
    results, settings = split_scalars(info, summary)
    data.update(scalar_vars(results, KIND))
    if (summary or {}).get("size_classes"):
        from ..classes import class_variables
        cv = class_variables(summary["size_classes"], KIND)
        for k in ("size_class", "R", "w"):
            coords[k] = cv.pop(k)
        data.update(cv)
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(global_attrs(TITLE, toml_text))
    ds.attrs.update(settings)
    return ds
