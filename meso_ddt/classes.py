"""Grain-size classes in every bulk cell (beyond the paper; docs/size_classes.md).

A cell holds K classes ``{R_k, w_k}``: grain radius R_k (m) and mass
fraction w_k (sum w_k = 1), each with its own hot-spot sphere (its own
``r_o``, ``r_c0``, Sec. 3.2.2, and N radial cells). The bulk is shared:
one phi, one Eq. 5 dissipation ``e_diss`` per unit mass of the bed. The
classes are given as

* explicit pairs, ``size_classes = [[R_1, w_1], ...]`` (``fine_fraction``
  replaces the w of two classes: f to the finer, 1 - f to the coarser);
* a lognormal mass distribution in ln R of median ``R`` and standard
  deviation ``R_sigma`` by ``n_classes``-point Gauss-Hermite quadrature:
  ``ln R_k = ln R + sqrt(2) R_sigma x_k``, ``w_k = g_k / sqrt(pi)``
  (``x_k``, ``g_k`` the Gauss-Hermite nodes and weights);
* ``R`` alone: the monodisperse bed of the paper (one class, w = 1).

``partition`` shares the cell's dissipation among the classes: class k
receives ``a_k e_diss`` per unit mass, with ``sum w_k a_k = 1`` (the
deposit is conserved):

* ``"mass"``: ``a_k = 1``, every class takes the same specific dissipation,
  as if it were alone;
* ``"surface"``: in proportion to the specific surface ``3 / R_k``:
  ``a_k = R32 / R_k``, ``R32 = 1 / sum_j (w_j / R_j)`` the Sauter mean radius
  of the mass fractions.

The bed's reaction progress is the mass average ``sum w_k lam_k``; the bed
ignites when a class with ``w_k >= IGNITION_MIN_W`` ignites.
"""
from __future__ import annotations

import math

import numpy as np

from .spec import parse_classes  # noqa: F401  (the command line's R:w form)

IGNITION_MIN_W = 0.01       # classes lighter than this take no part in the ignition test


def is_polydisperse(params) -> bool:
    """True if ``params`` gives size classes (explicit or lognormal)."""
    return bool(params.size_classes) or params.R_sigma > 0.0


def size_classes(params) -> tuple[np.ndarray, np.ndarray]:
    """(R_k in m, w_k) of ``params``; one class (R, 1) when monodisperse."""
    if params.size_classes:
        R = np.array([c[0] for c in params.size_classes])
        w = np.array([c[1] for c in params.size_classes])
        if params.fine_fraction is not None:
            fine = int(np.argmin(R))
            w = np.where(np.arange(2) == fine, params.fine_fraction, 1.0 - params.fine_fraction)
        return R, w
    if params.R_sigma > 0.0:
        x, g = np.polynomial.hermite.hermgauss(params.n_classes)
        return params.R * np.exp(math.sqrt(2.0) * params.R_sigma * x), g / math.sqrt(math.pi)
    return np.array([params.R]), np.array([1.0])


def shares(params, R: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Share factors a_k of the cell's specific dissipation (``partition``):
    ones for ``"mass"``; ``R32 / R_k`` for ``"surface"`` (ones when every R_k
    is the same: equal specific surfaces, exactly the monodisperse bed)."""
    if params.partition == "mass" or np.all(R == R[0]):
        return np.ones(R.size)
    R32 = 1.0 / np.sum(w / R)
    return R32 / R


def class_params(params, R_k: float):
    """The monodisperse Params of one class (grain radius ``R_k``, m)."""
    return params.replace(R=float(R_k), size_classes=(), R_sigma=0.0, fine_fraction=None)


def tested(w: np.ndarray) -> np.ndarray:
    """Classes the ignition test looks at: ``w_k >= IGNITION_MIN_W``."""
    return w >= IGNITION_MIN_W


def class_errors(params) -> list[str]:
    """Messages for size-class settings that do not go together."""
    errors = []
    if params.size_classes and params.R_sigma > 0.0:
        errors.append(f"R_sigma = {params.R_sigma!r} is not allowed with size_classes: give either explicit "
                      f"size_classes or a lognormal (R as its median, R_sigma > 0), not both")
    if params.fine_fraction is not None and len(params.size_classes) != 2:
        errors.append(f"fine_fraction = {params.fine_fraction!r} needs exactly two size_classes, "
                      f"got {len(params.size_classes)}")
    if params.fine_fraction is not None and len(params.size_classes) == 2 and \
            params.size_classes[0][0] == params.size_classes[1][0]:
        errors.append(f"fine_fraction = {params.fine_fraction!r} needs two size_classes of different R")
    return errors


def class_variables(summary: dict, kind: str) -> dict:
    """``{name: (dims, values, attrs)}`` of a run's per-class results
    (``summary``: arrays over the classes, and the scalars
    ``ignited_class``, ``ignition_class``): variables on the dimension ``size_class``, with
    ``R`` and ``w`` as its coordinates (docs/output.md)."""
    from .output import dtype_of, var_attrs
    out = {"size_class": (("size_class",), np.arange(len(summary["R"]), dtype=np.int32),
                          var_attrs("size_class"))}
    for k, v in summary.items():
        if k in ("ignited_class", "ignition_class"):
            out[k] = ((), np.int32(v), var_attrs(k, kind))
        else:
            out[k] = (("size_class",), np.asarray(v, dtype=dtype_of(k)), var_attrs(k, kind))
    return out
