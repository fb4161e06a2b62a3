"""The ignition record of a tube run, typed (README, "Ignition zones"):

* :class:`Ignition` - one ignition event: the first anywhere, or the
  first beyond the face layer ``x_face``;
* :class:`Zone` - one zone's ignited spheres and the peak centre T_hat of
  those that did not ignite;
* :class:`IgnitionRecord` - a run's record: both events, the zones and the
  wave's steadiness;
* :class:`RunRecord` - one run of a tube threshold.

Each encodes to the flat names of the run's summary and file (the 0-d
variables and attributes users read, :mod:`meso_ddt.output`) and decodes
from them: :meth:`IgnitionRecord.encode`, :meth:`IgnitionRecord.decode`.
The names are written here once; in the code the events are ``anywhere``
and ``beyond_face``, in the file ``first_ignition_*`` and ``ignition_*``.
SI units throughout.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

ZONE_NAMES = ("face", "start-up", "steady-wave")
# the zones' suffix in the file's names (T_hat_peak_<suffix>, n_ignited_<suffix>)
ZONE_SUFFIX = {"face": "face", "start-up": "startup", "steady-wave": "steady"}
NONE = "none"                 # the zone and level of an event that did not happen


@dataclass(frozen=True)
class EventNames:
    """The file's names of one event's entries: ``prefix``_cell, _time,
    _x0, _distance, _zone, _D_local, _D_local_level, and the piston speed
    and D_local/D_steady, named apart for the event beyond the face."""

    prefix: str
    u_piston: str
    ratio: str

    def of(self, entry: str) -> str:
        return f"{self.prefix}_{entry}"


ANYWHERE = EventNames("first_ignition", "u_piston_at_first_ignition", "first_ignition_D_local_over_D_steady")
BEYOND_FACE = EventNames("ignition", "u_piston_at_ignition", "D_local_over_D_steady")


@dataclass(frozen=True)
class Ignition:
    """One ignition: ``cell`` (index from the piston), ``time`` (s since
    the piston start), ``x0`` (m, the cell's initial distance from the
    piston), ``distance`` (m from the piston then), ``zone`` (one of
    :data:`ZONE_NAMES`), ``u_piston`` (m/s, the piston speed then),
    ``D_local`` (m/s, the local wave speed at the cell) measured at
    ``D_local_level`` ("mid-level" or "foot"), and ``D_ratio`` = D_local /
    D_steady."""

    cell: int
    time: float
    x0: float
    distance: float
    zone: str
    u_piston: float
    D_local: float
    D_local_level: str
    D_ratio: float

    def encode(self, names: EventNames) -> dict:
        return {names.of("zone"): self.zone, names.of("cell"): self.cell, names.of("time"): self.time,
                names.of("x0"): self.x0, names.of("distance"): self.distance,
                names.of("D_local"): self.D_local, names.of("D_local_level"): self.D_local_level,
                names.ratio: self.D_ratio, names.u_piston: self.u_piston}

    @staticmethod
    def encode_none(names: EventNames) -> dict:
        """The entries of an event that did not happen (cell -1, NaN, "none")."""
        nan = math.nan
        return {names.of("zone"): NONE, names.of("cell"): -1, names.of("time"): nan, names.of("x0"): nan,
                names.of("distance"): nan, names.of("D_local"): nan, names.of("D_local_level"): NONE,
                names.ratio: nan, names.u_piston: nan}

    @classmethod
    def decode(cls, values: dict, names: EventNames) -> Ignition | None:
        """The event in ``values`` (a summary or a file's scalars), None if it
        did not happen or is not recorded."""
        zone = values.get(names.of("zone"), NONE)
        cell = values.get(names.of("cell"), -1)
        if zone in (NONE, "", None) or cell is None or not math.isfinite(float(cell)) or int(cell) < 0:
            return None
        get = lambda key: float(values.get(key, math.nan))  # noqa: E731
        return cls(int(cell), get(names.of("time")), get(names.of("x0")), get(names.of("distance")), str(zone),
                   get(names.u_piston), get(names.of("D_local")),
                   str(values.get(names.of("D_local_level"), NONE)), get(names.ratio))


@dataclass(frozen=True)
class Zone:
    """One zone (``name`` of :data:`ZONE_NAMES`): ``n_ignited`` spheres
    ignited in it, ``T_hat_peak`` (K) the peak centre temperature of its
    spheres that did not ignite (NaN: none)."""

    name: str
    n_ignited: int
    T_hat_peak: float

    def encode(self) -> dict:
        s = ZONE_SUFFIX[self.name]
        return {f"T_hat_peak_{s}": self.T_hat_peak, f"n_ignited_{s}": self.n_ignited}

    @classmethod
    def decode(cls, values: dict, name: str) -> Zone:
        s = ZONE_SUFFIX[name]
        return cls(name, int(values.get(f"n_ignited_{s}", 0)), float(values.get(f"T_hat_peak_{s}", math.nan)))


@dataclass(frozen=True)
class IgnitionRecord:
    """A tube run's ignition record: the first ignition ``anywhere`` and
    the first ``beyond_face`` (beyond ``x_face``, m; None: none), the
    ``zones`` (one :class:`Zone` each of :data:`ZONE_NAMES`),
    ``n_ignited_cells``, the wave steady within ``steady_tol`` from
    ``t_steady`` (s; the front at ``x_front_steady``, m; NaN: not steady at
    the end), the run's ``stop`` mode and ``x_startup`` (m, None: zones
    from the wave's history)."""

    anywhere: Ignition | None
    beyond_face: Ignition | None
    zones: tuple
    n_ignited_cells: int
    x_face: float
    steady_tol: float
    t_steady: float
    x_front_steady: float
    stop: str
    x_startup: float | None = None

    @property
    def ignited(self) -> bool:
        """A sphere beyond ``x_face`` ignited (the run's ignition flag)."""
        return self.beyond_face is not None

    @property
    def face_ignited(self) -> bool:
        """The first ignition was in the face layer."""
        return self.anywhere is not None and self.anywhere.zone == "face"

    def zone(self, name: str) -> Zone:
        return self.zones[ZONE_NAMES.index(name)]

    def encode(self) -> dict:
        """The record under the summary's and the file's names."""
        out = {"ignited": int(self.ignited), "face_ignited": int(self.face_ignited),
               "n_ignited_cells": self.n_ignited_cells, "x_face": self.x_face, "steady_tol": self.steady_tol,
               "t_steady": self.t_steady, "x_front_steady": self.x_front_steady, "stop": self.stop}
        if self.x_startup is not None:
            out["x_startup"] = self.x_startup
        for event, names in ((self.anywhere, ANYWHERE), (self.beyond_face, BEYOND_FACE)):
            out.update(Ignition.encode_none(names) if event is None else event.encode(names))
        for z in self.zones:
            out.update(z.encode())
        return out

    @classmethod
    def decode(cls, values: dict) -> IgnitionRecord | None:
        """The record in ``values`` (a run's summary, or a file's
        :func:`meso_ddt.output.scalars`); None if it holds none (a run
        without spheres)."""
        if ANYWHERE.of("zone") not in values and ANYWHERE.of("cell") not in values:
            return None
        x_startup = values.get("x_startup")
        return cls(Ignition.decode(values, ANYWHERE), Ignition.decode(values, BEYOND_FACE),
                   tuple(Zone.decode(values, z) for z in ZONE_NAMES), int(values.get("n_ignited_cells", 0)),
                   float(values.get("x_face", math.nan)), float(values.get("steady_tol", math.nan)),
                   float(values.get("t_steady", math.nan)), float(values.get("x_front_steady", math.nan)),
                   str(values.get("stop", "")), None if x_startup in (None, "") else float(x_startup))


def result_names() -> tuple:
    """The names of the record that a file holds as results (0-d
    variables, :mod:`meso_ddt.output`): every number it finds; its text
    (zones, levels, the stop mode) and its settings (``x_face``,
    ``steady_tol``, ``x_startup``) are attributes."""
    rec = IgnitionRecord(None, None, tuple(Zone(z, 0, math.nan) for z in ZONE_NAMES), 0, 0.0, 0.0,
                         math.nan, math.nan, "")
    settings = ("x_face", "steady_tol", "x_startup")
    return tuple(k for k, v in rec.encode().items() if not isinstance(v, str) and k not in settings)


# a threshold run's entries of its ignition record (the event beyond the face)
RUN_EVENT = ("time", "distance", "x0", "zone")


@dataclass
class RunRecord:
    """One run of a tube threshold: at piston speed ``u_p`` (m/s), its
    ignition ``record``; ``wall_time`` (s) and ``compile_time`` (s of it
    compiling); ``round`` its k-section round (0: the bracket check)."""

    u_p: float
    record: IgnitionRecord
    wall_time: float = math.nan
    compile_time: float = math.nan
    round: int = 0

    @property
    def ignited(self) -> bool:
        return self.record.ignited

    @property
    def beyond_face(self) -> Ignition | None:
        """The run's first ignition beyond ``x_face`` (the one a threshold counts)."""
        return self.record.beyond_face

    # the names of the event beyond the face a run keeps, and all it encodes to
    EVENT = tuple(BEYOND_FACE.of(e) for e in RUN_EVENT) + (BEYOND_FACE.u_piston, BEYOND_FACE.ratio)
    NAMES = ("u_p", "ignited") + EVENT + ("t_steady",) + tuple(
        f"T_hat_peak_{ZONE_SUFFIX[z]}" for z in ZONE_NAMES) + ("wall_time", "compile_time", "round")

    def encode(self) -> dict:
        """The run under the names of a tube-threshold file's ``run``
        variables (:data:`NAMES`)."""
        rec = self.record.encode()
        out = {k: rec[k] for k in self.NAMES if k in rec}
        out.update(u_p=float(self.u_p), ignited=bool(self.ignited), wall_time=self.wall_time,
                   compile_time=self.compile_time, round=self.round)
        return {k: out[k] for k in self.NAMES}

    @classmethod
    def decode(cls, row: dict) -> RunRecord:
        """A run back from a row of a tube-threshold file's ``run``
        variables (the names of :data:`NAMES` it holds), so that a rerun
        of the same search takes it instead of running it again: its
        event beyond the face (the cell and local wave speed are not
        stored), the zones' peaks if stored, the wall and compile time."""
        get = lambda k: float(row.get(k, math.nan))  # noqa: E731
        f = BEYOND_FACE
        beyond = None
        if int(row.get("ignited", 0)):
            beyond = Ignition(-1, get(f.of("time")), get(f.of("x0")), get(f.of("distance")),
                              str(row.get(f.of("zone"), NONE)), get(f.u_piston), math.nan, NONE, get(f.ratio))
        rec = IgnitionRecord(None, beyond, tuple(Zone.decode(row, z) for z in ZONE_NAMES), 0, math.nan,
                             math.nan, get("t_steady"), math.nan, "")
        return cls(get("u_p"), rec, get("wall_time"), get("compile_time"), int(row.get("round", 0)))
