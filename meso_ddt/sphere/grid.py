"""Radial finite-volume grid of one localization sphere (docs/model.md).

``N`` equal radial cells on ``[0, r_o]``; cell ``i`` spans
``[i, i+1] * r_o/N``. Radii enter the kernels normalized,
``sigma = (r/r_o)^3``, so the volume fraction of cell i is ``b_i - a_i``
with ``a_i = (i/N)^3``, ``b_i = ((i+1)/N)^3``. The conduction operator is a
three-point flux difference, so ``sum_i (b_i - a_i) (A T)_i = 0`` to
round-off.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..spec import ParameterError
from .layout import G_A, G_B, G_L, G_U, G_W, N_G


@dataclass(frozen=True)
class SphereGrid:
    """Radial grid: ``r`` cell centres (m), ``r_faces`` the N+1 faces,
    ``a``/``b`` the normalized inner/outer ``(r/r_o)^3`` of each cell,
    ``w = b - a`` the volume fractions (sum 1), ``L``/``U`` the conduction
    coefficients (1/s) to the inner/outer neighbour, and ``g`` the same
    rows packed for the kernels (:mod:`meso_ddt.sphere.layout`)."""

    N: int
    r_o: float
    r: np.ndarray
    r_faces: np.ndarray
    g: np.ndarray

    @property
    def a(self):
        return self.g[G_A]

    @property
    def b(self):
        return self.g[G_B]

    @property
    def w(self):
        return self.g[G_W]

    @property
    def L(self):
        return self.g[G_L]

    @property
    def U(self):
        return self.g[G_U]


def make_grid(N: int, r_o: float, alpha: float) -> SphereGrid:
    """Grid of ``N`` equal cells on [0, r_o] (m) for diffusivity ``alpha`` (m^2/s)."""
    if int(N) != N or N < 2:
        raise ParameterError([f"N = {N!r} is out of range: must be an integer >= 2"])
    N = int(N)
    dr = r_o / N
    faces = np.arange(N + 1) * dr
    g = np.zeros((N_G, N))
    g[G_A] = (np.arange(N) / N) ** 3
    g[G_B] = (np.arange(1, N + 1) / N) ** 3
    g[G_W] = g[G_B] - g[G_A]
    vol = (faces[1:] ** 3 - faces[:-1] ** 3) / 3.0     # volume / (4 pi)
    flux = alpha * faces ** 2 / dr                      # conductance / (4 pi)
    g[G_L, 1:] = flux[1:-1] / vol[1:]
    g[G_U, :-1] = flux[1:-1] / vol[:-1]
    r = 0.5 * (faces[1:] + faces[:-1])
    return SphereGrid(N, r_o, r, faces, g)


def make_slab_grid(N: int, length: float, alpha: float) -> SphereGrid:
    """Planar grid of ``N`` equal cells on [0, length] (m) for diffusivity
    ``alpha`` (m^2/s), zero flux at both ends, in the layout of
    :func:`make_grid` (``a``, ``b`` the normalized x of the faces, volume
    fractions 1/N). The sphere kernels see only the conduction coefficients
    and the volume fractions, so they run unchanged on it: exact planar
    solutions (the Neumann melting problem, docs/melting.md) test them
    without curvature."""
    if int(N) != N or N < 2:
        raise ParameterError([f"N = {N!r} is out of range: must be an integer >= 2"])
    N = int(N)
    dx = length / N
    faces = np.arange(N + 1) * dx
    g = np.zeros((N_G, N))
    g[G_A] = np.arange(N) / N
    g[G_B] = np.arange(1, N + 1) / N
    g[G_W] = g[G_B] - g[G_A]
    g[G_L, 1:] = alpha / dx ** 2
    g[G_U, :-1] = alpha / dx ** 2
    return SphereGrid(N, length, 0.5 * (faces[1:] + faces[:-1]), faces, g)


def sphere_energy(T, lam, w, c_v, q):
    """Volume-averaged thermal energy c_v T - q lam (J/kg) of sphere(s)."""
    return c_v * (np.asarray(T) @ w) - q * (np.asarray(lam) @ w)
