"""Grain-size classes in every cell of the tube (docs/size_classes.md,
meso_ddt.transient.classes): one class and duplicated classes are the
monodisperse run bit for bit; every class's sphere holds its share of the
bulk thermal energy, and the mass average the bulk's, after every sphere
step; the file carries the per-class results on ``size_class``."""
import numpy as np
import pytest

from meso_ddt.params import ParameterError
from meso_ddt.transient.config import config_from_dict
from meso_ddt.transient.spheres import SPHERE_IGNITED
from helpers import simulate, sphere_energy_error

BED = [[60e-6, 0.75], [5e-6, 0.25]]


def _cfg(params=None, t_end=2e-6, **out):
    return config_from_dict({"params": {"solid": "murnaghan", **(params or {})},
                             "piston": {"u_p": 85.6, "drive": "impulsive"},
                             "grid": {"length": 1.5e-3, "dx": 20e-6}, "run": {"t_end": t_end},
                             "spheres": {"N": 16, "substeps": 5, "stop": "never"},
                             "output": {"frame_every": 0.5e-6, **out}})


def test_one_and_duplicated_classes_are_the_monodisperse_run():
    mono, s0, _ = simulate(_cfg())
    assert s0["n_ignited_cells"] > 0                        # the impulsive face ignites: both branches run
    for classes in ([[25e-6, 1.0]], [[25e-6, 0.5], [25e-6, 0.5]]):
        ds, s, _ = simulate(_cfg({"size_classes": classes}))
        for v in mono.variables:
            np.testing.assert_array_equal(mono[v].values, ds[v].values, err_msg=v)
        assert list(ds["w"].values) == [c[1] for c in classes]
        assert int(ds["ignited_class"]) == 0 and int(ds["ignition_class"]) == (0 if s0["ignited"] else -1)
        assert list(ds["class_n_ignited"].values) == [s0["n_ignited_cells"]] * len(classes)


def test_with_mass_every_class_is_its_monodisperse_run():
    """The bulk does not depend on the spheres: with ``mass`` the sphere of
    class k in every cell is, bit for bit, the sphere of the monodisperse
    run of radius R_k (the (cell, class) indexing and the shared record)."""
    _, _, b = simulate(_cfg({"size_classes": BED}))
    for layer, (R_k, _) in zip(b.spheres.layers, BED):
        _, _, bk = simulate(_cfg({"R": R_k}))
        np.testing.assert_array_equal(layer.T, bk.spheres.T)
        np.testing.assert_array_equal(layer.cells, bk.spheres.cells)


@pytest.mark.parametrize("part", ["mass", "surface"])
def test_every_class_holds_its_share_of_the_energy(part):
    """After every sphere step: sum_k w_k (sphere energy of class k) = the
    bulk thermal energy e - e_cold - B (the deposit is conserved); at the
    end, class k's sphere = e_th + (a_k - 1) e_diss, its share a_k of the
    Eq. 5 dissipation plus the uniform numerical dissipation."""
    cfg = _cfg({"size_classes": BED, "partition": part})
    worst, b, s, e_th = sphere_energy_error(cfg, 2e-6)
    assert worst <= 1e-6, worst
    assert np.max(b.e_diss) > 1000.0
    for layer, a_k in zip(s.layers, s.a):
        assert np.max(np.abs(layer.sphere_energy() - (e_th + (a_k - 1.0) * b.e_diss))) <= 1e-6
    if part == "surface":
        assert s.a[1] > 1.0 > s.a[0] and abs(np.dot(s.w, s.a) - 1.0) < 4e-16


def test_a_class_under_one_percent_does_not_ignite_the_cell():
    """The 60 um class holds 0.5 % of the mass: its spheres are stepped (and
    ignite in more cells than the 5 um ones), but a cell's ignition is the
    5 um class's alone."""
    ds, s, b = simulate(_cfg({"size_classes": [[60e-6, 0.005], [5e-6, 0.995]]}))
    coarse, fine = (layer.state == SPHERE_IGNITED for layer in b.spheres.layers)
    assert coarse.sum() > fine.sum() > 0
    assert np.array_equal(b.spheres.state == SPHERE_IGNITED, fine)
    assert s["n_ignited_cells"] == fine.sum() and int(ds["ignited_class"]) == 1
    assert int(ds["ignition_class"]) == (1 if s["ignited"] else -1)         # the record's event beyond the face
    assert list(ds["class_n_ignited"].values) == [coarse.sum(), fine.sum()]


def test_size_classes_refuse_a_restart_file():
    with pytest.raises(ParameterError, match="checkpoint_every"):
        simulate(_cfg({"size_classes": BED}, checkpoint_every=1e-6), output=None)
