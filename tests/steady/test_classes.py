"""Grain-size classes along the steady wave (docs/size_classes.md): one
class and duplicated classes are the monodisperse run bit for bit; with
``partition = "mass"`` a bimodal bed ignites at the lower of its classes'
thresholds; per class, the sphere holds the class's share of the Eq. 5
dissipation; the ``surface`` rule conserves the deposit."""
import numpy as np
import pytest

from meso_ddt import classes as cl
from meso_ddt.params import Params, ParameterError
from meso_ddt.steady import solve, threshold
from meso_ddt.steady import path
from meso_ddt.steady.classes import class_datasets
from meso_ddt.steady.problem import setup

FAST = dict(N=20, t_obs=40e-6)
BED = [[60e-6, 0.75], [5e-6, 0.25]]


def _same(mono, ds):
    """Every variable of the monodisperse Dataset equal, bit for bit, in ``ds``."""
    for v in mono.variables:
        np.testing.assert_array_equal(mono[v].values, ds[v].values, err_msg=v)


@pytest.mark.parametrize("inert", [True, False])
def test_one_and_duplicated_classes_are_the_monodisperse_run(inert):
    p = Params()
    mono = solve(85.6, p, inert=inert, **FAST)
    assert int(mono["ignited"]) == int(not inert)          # both branches of the march run
    for classes, part in (([[25e-6, 1.0]], "mass"), ([[25e-6, 0.5], [25e-6, 0.5]], "mass"),
                          ([[25e-6, 0.25]] * 4, "surface")):
        ds = solve(85.6, p.replace(size_classes=classes, partition=part), inert=inert, **FAST)
        _same(mono, ds)
        assert list(ds["class_ignited"].values) == [int(not inert)] * len(classes)
        assert int(ds["ignited_class"]) == (-1 if inert else 0)
    # unrecorded (as a sweep point's reference solve): the same peaks
    ds = solve(85.6, p.replace(size_classes=[[60e-6, 0.5], [5e-6, 0.5]]), inert=inert, record=False, **FAST)
    assert ds.sizes["xi"] == 0 and np.isfinite(ds["class_T_hat_peak"].values).all()


def test_bimodal_mass_threshold_is_the_lowest_class_threshold():
    """With ``mass`` every class takes the specific dissipation it would
    alone, so the bed ignites where its most sensitive class does."""
    p = Params()
    kw = dict(N=20, tol=0.5, lo=20.0, hi=400.0)
    coarse = threshold(p.replace(R=60e-6), **kw).u_p_threshold
    fine = threshold(p.replace(R=5e-6), **kw).u_p_threshold
    assert coarse < fine - 50.0                             # Fig. 7d: small grains need faster pistons
    for f, low in ((0.25, coarse), (0.995, fine), (0.005, coarse)):
        bed = threshold(p.replace(size_classes=BED, fine_fraction=f), **kw).u_p_threshold
        assert bed == pytest.approx(low, abs=kw["tol"])
    # a class under 1 % of the mass takes no part: the lighter one does not count
    assert threshold(p.replace(size_classes=BED, fine_fraction=0.009), **kw).u_p_threshold == \
        pytest.approx(coarse, abs=kw["tol"])


@pytest.mark.parametrize("part", ["mass", "surface"])
def test_sphere_energy_is_the_class_share_of_the_dissipation(part):
    """Per class, Eq. 20: the sphere's volume average of c_v (T_hat - T0)
    is the class's cumulative dissipation a_k e_diss (J/kg), and its centre
    grows by Eq. 12 with it; at the end state sum w_k e_diss_k is the
    bed's dissipation."""
    p = Params(size_classes=BED, partition=part)
    mono = solve(85.6, Params(), inert=True, **FAST)
    R, w = cl.size_classes(p)
    dss = class_datasets(85.6, p, inert=True, **FAST)
    vol = np.diff((np.arange(FAST["N"] + 1) / FAST["N"]) ** 3)
    total = 0.0
    for k, ds in enumerate(dss):
        a_k = ds.attrs["share"]
        sphere = p.c_v * (ds.T_hat.values @ vol - p.T0)
        assert np.max(np.abs(sphere - ds.e_diss.values)) < 1e-7 * max(a_k, 1.0)
        r_o = ds.attrs["r_o"]
        lhs = ds.r_c.values ** 3 - ds.r_c.values[0] ** 3
        np.testing.assert_allclose(lhs, r_o ** 3 * p.rho_s0 * ds.e_diss.values / p.P_Y, rtol=1e-9, atol=1e-30)
        assert ds.e_diss.values[-1] == pytest.approx(a_k * mono.e_diss.values[-1], rel=1e-6)
        total += w[k] * ds.e_diss.values[-1]
    assert total == pytest.approx(mono.e_diss.values[-1], rel=1e-6)


def test_surface_rule_conserves_the_deposit_to_round_off():
    """sum w_k a_k = 1, and at any bulk state the classes' deposit rates
    a_k dE/dt, mass-weighted, sum to the bed's dE/dt to round-off."""
    for classes in (BED, [[2e-6, 0.1], [10e-6, 0.3], [40e-6, 0.4], [90e-6, 0.2]]):
        p = Params(size_classes=classes, partition="surface")
        R, w = cl.size_classes(p)
        a = cl.shares(p, R, w)
        assert abs(np.sum(w * a) - 1.0) < 4e-16
        assert np.all(np.diff(a[np.argsort(R)]) < 0)        # finer grains, more surface, more work
        y = np.array([0.8, 0.0, 0.1, 0.0])
        rates = []
        for share in (1.0, *a):
            prob = setup(85.6, Params(), 20, 1.1e-4, share)
            out = np.empty(4)
            path.bulk_rates(y, prob.bc, prob.model.m, p.rho_s0, out)
            rates.append(out[1])
        assert np.dot(w, rates[1:]) == pytest.approx(rates[0], rel=4e-16)


def test_bed_reaction_progress_is_the_mass_average():
    p = Params(size_classes=BED)
    ds = solve(120.0, p, **FAST)
    dss = class_datasets(120.0, p, **FAST)
    m = int(ds["ignited_class"])
    assert m == 0 and int(ds["class_ignited"][1]) == 0       # the coarse class ignites the bed
    t = ds.t_particle.values
    lam = sum(w * np.interp(t, d.t_particle.values, d.lam.values) for w, d in zip((0.75, 0.25), dss))
    np.testing.assert_allclose(ds.lam.values, lam, rtol=1e-12, atol=1e-15)
    assert float(ds["w"].sum()) == 1.0 and list(ds["R"].values) == [60e-6, 5e-6]


def test_size_class_input_is_checked():
    with pytest.raises(ParameterError, match="sum to"):
        Params(size_classes=[[60e-6, 0.7], [5e-6, 0.25]])
    with pytest.raises(ParameterError, match="class radius R"):
        Params(size_classes=[[0.5, 1.0]])
    with pytest.raises(ParameterError, match="fine_fraction"):
        Params(fine_fraction=0.5)
    with pytest.raises(ParameterError, match="not both"):
        Params(size_classes=[[60e-6, 1.0]], R_sigma=0.5)
    with pytest.raises(ParameterError, match="n_classes = 8"):
        Params(R_sigma=0.5, n_classes=8)
    with pytest.raises(ParameterError, match="method = 'scipy'"):
        solve(85.6, Params(size_classes=BED), method="scipy")


def test_lognormal_classes_integrate_the_distribution():
    """Gauss-Hermite in ln R: the mass fractions sum to 1 and the classes
    give the mean (ln of the median) and variance (R_sigma^2) of ln R, and
    the mean of R itself, exp(mu + s^2/2), to the quadrature's accuracy."""
    for n in (3, 5, 7):
        p = Params(R=25e-6, R_sigma=0.4, n_classes=n)
        R, w = cl.size_classes(p)
        assert R.size == n and w.sum() == pytest.approx(1.0, abs=1e-15)
        lnR = np.log(R)
        assert np.dot(w, lnR) == pytest.approx(np.log(25e-6), abs=1e-12)
        assert np.dot(w, (lnR - np.log(25e-6)) ** 2) == pytest.approx(0.16, rel=1e-12)
        assert np.dot(w, R) == pytest.approx(25e-6 * np.exp(0.08), rel=10.0 ** (-n))


def test_command_line_classes():
    from meso_ddt.params import parse_assignment
    assert parse_assignment("size_classes=60e-6:0.75,5e-6:0.25") == ("size_classes", ((60e-6, 0.75), (5e-6, 0.25)))
    with pytest.raises(ParameterError, match="R:w"):
        parse_assignment("size_classes=60e-6;0.75")
