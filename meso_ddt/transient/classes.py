"""Grain-size classes in every cell of the tube (docs/size_classes.md): K
hot-spot spheres per cell, one per class, the bulk shared.

Each class k is a :class:`~meso_ddt.transient.spheres.Spheres` layer of
its own (its grid: ``r_o`` of R_k, N radial cells), stepped by the same
kernel over the same :class:`~meso_ddt.transient.bulk.StageRecord`; the
sphere index ``(cell, class)`` is (row of a layer, layer). What a class
receives (:mod:`meso_ddt.classes`): the share ``a_k`` of the Eq. 5
dissipation, ``a_k de`` (J/kg), its centre grown by it,
``sigma_k = sigma0 + a_k (sigma - sigma0)`` (Eq. 12: sigma0 =
(r_c0/r_o)^3 does not depend on R), and the bulk thermal energy less the
dissipation the class did not take, ``e_th + (a_k - 1) e_diss``, so that
every class's sphere holds its own energy identity and the mass average
holds the bulk's (``sum w_k a_k = 1``). A class with ``a_k = 1`` gets the
record itself (the monodisperse layer bit for bit).

The cell's table (the columns ``CELL_*`` the run loop, the ignition log
and the frames read) is the classes' combined: energies, ``T`` and
``lam`` mass averages; peaks and max the largest; a cell is ignited when
a class with ``w_k >= 0.01`` is, at the earliest such class's time. The
profiles ``T``, ``lam`` of the file are class 0's.
"""
from __future__ import annotations

import numpy as np

from .. import classes as cl
from ..params import ParameterError
from .bulk import StageRecord
from .spheres import (CELL_ELOC, CELL_ENUM, CELL_ETH, CELL_FAIL, CELL_LAVG, CELL_NEWTON, CELL_SRATE, CELL_STATE,
                      CELL_T_IGN, CELL_TAVG, CELL_TMAX, CELL_TPEAK, CELL_TPEAK_TIME, N_CELL_COLS, SPHERE_ACTIVE,
                      SPHERE_IGNITED, SPHERE_SKIP, Spheres)

AVERAGED = (CELL_TAVG, CELL_LAVG, CELL_ENUM, CELL_ELOC, CELL_ETH, CELL_SRATE)    # mass averages over classes


class ClassSpheres:
    """The K sphere layers of a polydisperse bed (module docstring); the
    interface of :class:`~meso_ddt.transient.spheres.Spheres` the run loop
    uses (``cells``, ``T``, ``lam``, ``grid``, ``N``, ``sp``, ``advance``,
    ``z``, the counters)."""

    def __init__(self, n_cells, grids, sp, R, w, a, substeps=1):
        self.layers = [Spheres(n_cells, g, sp, substeps) for g in grids]
        self.R, self.w, self.a = np.asarray(R, float), np.asarray(w, float), np.asarray(a, float)
        self.test = cl.tested(self.w)
        first = self.layers[0]
        self.grid, self.N, self.n, self.sp, self.substeps = first.grid, first.N, n_cells, first.sp, first.substeps
        self.cells = np.zeros((n_cells, N_CELL_COLS))
        self.e_diss = np.zeros(n_cells)         # the bulk's Eq. 5 dissipation so far (J/kg)
        self.ignition_class = np.full(n_cells, -1, dtype=np.int64)
        self._combine()

    # the run loop's view ------------------------------------------------
    T = property(lambda self: self.layers[0].T)
    lam = property(lambda self: self.layers[0].lam)
    z = property(lambda self: self.layers[0].z)
    chunks = property(lambda self: self.layers[0].chunks)
    node_updates = property(lambda self: sum(s.node_updates for s in self.layers))
    kernel_time = property(lambda self: sum(s.kernel_time for s in self.layers))
    melt = property(lambda self: self.layers[0].melt)   # 0: melting with classes is refused

    def temperature(self, H=None):
        """T_hat (K) of class 0's rows (the file's profiles)."""
        return self.layers[0].temperature(H)

    def sync(self):
        """Every class's spheres at the last bulk step (single rate: already)."""
        for s in self.layers:
            s.sync()

    @property
    def state(self):
        return self.cells[:, CELL_STATE].astype(np.int64)

    def advance(self, rec: StageRecord):
        """One sphere step of every class over the StageRecord ``rec``."""
        for s, a_k in zip(self.layers, self.a):
            s.advance(rec if a_k == 1.0 else self._share(rec, a_k))
        self.e_diss += rec.de[2]
        self._combine()

    def _share(self, rec, a_k) -> StageRecord:
        """The record as class ``a_k`` receives it (module docstring)."""
        sigma = self._sigma0 + a_k * (rec.sigma - self._sigma0)
        e_th = rec.e_th + (a_k - 1.0) * (self.e_diss + rec.de[2])
        return StageRecord(rec.t0, rec.t, a_k * rec.de, sigma, rec.rho_s, e_th)

    _sigma0 = 0.0       # set by make_class_spheres: sigma at rest, (r_c0/r_o)^3

    def _combine(self):
        """The cells' table from the layers' (module docstring)."""
        c = self.cells
        cs = [s.cells for s in self.layers]
        for col in AVERAGED:
            acc = np.zeros(self.n)
            for w_k, ck in zip(self.w, cs):
                acc = acc + w_k * ck[:, col]
            c[:, col] = acc
        peaks = np.array([ck[:, CELL_TPEAK] for ck in cs])
        top = np.argmax(peaks, axis=0)
        c[:, CELL_TPEAK] = peaks.max(axis=0)
        c[:, CELL_TPEAK_TIME] = np.array([ck[:, CELL_TPEAK_TIME] for ck in cs])[top, np.arange(self.n)]
        c[:, CELL_TMAX] = np.max([ck[:, CELL_TMAX] for ck in cs], axis=0)
        c[:, CELL_NEWTON] = np.sum([ck[:, CELL_NEWTON] for ck in cs], axis=0)
        c[:, CELL_FAIL] = np.max([ck[:, CELL_FAIL] for ck in cs], axis=0)
        states = np.array([ck[:, CELL_STATE] for ck in cs])
        t_ign = np.array([np.where(ck[:, CELL_STATE] == SPHERE_IGNITED, ck[:, CELL_T_IGN], np.inf) for ck in cs])
        t_ign[~self.test] = np.inf
        first = np.argmin(t_ign, axis=0)
        hit = np.isfinite(t_ign.min(axis=0))
        c[:, CELL_T_IGN] = np.where(hit, t_ign.min(axis=0), np.nan)
        self.ignition_class = np.where(hit, first, -1)
        c[:, CELL_STATE] = np.where(hit, SPHERE_IGNITED,
                                    np.where((states == SPHERE_ACTIVE).any(axis=0), SPHERE_ACTIVE, SPHERE_SKIP))

    def sphere_energy(self):
        """Mass average over classes of c_v (T_avg - T0) - q lam_avg (J/kg) per cell."""
        return sum(w_k * s.sphere_energy() for w_k, s in zip(self.w, self.layers))

    def r_c(self, b):
        """Class 0's localization centre radii (m)."""
        return self.layers[0].r_c(b) if self.a[0] == 1.0 else \
            self.grid.r_o * np.cbrt(np.minimum(self._sigma0 + self.a[0] * (b.sigma - self._sigma0), 1.0))

    def summary(self, record=None) -> dict:
        """Per class (dimension ``size_class``): R, w, share, r_o, the peak
        centre T_hat over the cells, the cells ignited; and the class of
        the first ignition anywhere (``ignited_class``) and beyond the face
        (``ignition_class``) of the ignition ``record``
        (:class:`~meso_ddt.records.IgnitionRecord`; -1: none)."""
        def of(event):
            return int(self.ignition_class[event.cell]) if event is not None else -1
        return {"R": self.R, "w": self.w, "share": self.a,
                "class_r_o": np.array([s.grid.r_o for s in self.layers]),
                "class_T_hat_peak": np.array([s.cells[:, CELL_TPEAK].max() for s in self.layers]),
                "class_n_ignited": np.array([int(np.count_nonzero(s.cells[:, CELL_STATE] == SPHERE_IGNITED))
                                             for s in self.layers]),
                "ignited_class": of(getattr(record, "anywhere", None)),
                "ignition_class": of(getattr(record, "beyond_face", None))}


def make_class_spheres(cfg, N, sv, substeps):
    """The :class:`ClassSpheres` of a run config whose params give size
    classes (a restart file cannot hold them yet: refused)."""
    from .. import localization as loc
    from ..sphere import make_grid
    if cfg.checkpoint_every is not None:
        raise ParameterError([f"output.checkpoint_every = {cfg.checkpoint_every!r} is not available with size "
                              "classes yet: the restart file holds one sphere layer (docs/size_classes.md)"])
    p = cfg.params
    if p.melt != "off":
        raise ParameterError([f"params.melt = {p.melt!r} is not available with size classes in the tube yet "
                              "(allowed there: 'off'; docs/size_classes.md)"])
    R, w = cl.size_classes(p)
    a = cl.shares(p, R, w)
    grids = []
    for R_k in R:
        pk = cl.class_params(p, R_k)
        errs = loc.check_geometry(pk)
        if errs:
            raise ParameterError(errs)
        grids.append(make_grid(N, loc.r_o(pk), p.alpha))
    s = ClassSpheres(cfg.n_cells, grids, sv, R, w, a, substeps)
    s._sigma0 = (loc.r_c0(p) / loc.r_o(p)) ** 3
    return s
