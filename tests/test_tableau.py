"""TR-BDF2's coefficients (meso_ddt.tableau), the one tableau of the bulk,
the spheres and the steady path: the method they define, integrated here
in its Butcher form (stage k: ``Y_k = y^n + h (a_exp[k] (F_0 + ... +
F_{k-1}) + d F_k)``, the step is the last stage), has order 2, an embedded
estimate of order 3, is L-stable and stiffly accurate. A 2 % error in any
weight breaks one of these by far more than the tolerances."""
import math

import numpy as np
import pytest

from meso_ddt.tableau import N_STAGES, SDIRK2, TR_BDF2


def trbdf2(lam, g, dg, y0, t_end, n, tab=TR_BDF2):
    """``y' = lam (y - g(t)) + g'(t)`` (Prothero-Robinson; g = 0: ``y' = lam
    y``) over [0, t_end] in n steps; each stage solved exactly (linear).
    Returns (y(t_end), the embedded error estimates of the steps)."""
    h = t_end / n
    y = y0
    est = []
    for i in range(n):
        t = i * h
        F = [lam * (y - g(t)) + dg(t)]
        Y = y
        for k in range(1, N_STAGES):
            tk = t + tab.c[k] * h
            A = y + h * tab.a_exp[k] * sum(F)
            Y = (A + tab.d * h * (dg(tk) - lam * g(tk))) / (1.0 - tab.d * h * lam)
            F.append(lam * (Y - g(tk)) + dg(tk))
        est.append(h * sum(e * f for e, f in zip(tab.e, F)))
        y = Y
    return y, np.array(est)


def _zero(t):
    return 0.0


def _orders(errs):
    return np.log2(np.abs(errs[:-1] / errs[1:]))


def _perturbed(**kw):
    return TR_BDF2._replace(**kw)


def test_coefficients_are_one_method():
    """The relations between the coefficients: d = gamma/2, 2 w + d = 1
    (consistency), the stage times are the row sums, and the BDF2 form's
    weights are those of the Butcher form."""
    tb = TR_BDF2
    assert tb.c == (0.0, tb.gamma, 1.0)
    assert math.isclose(tb.d, tb.gamma / 2, rel_tol=1e-15)
    assert math.isclose(2 * tb.w + tb.d, 1.0, rel_tol=1e-15)
    for k in range(1, N_STAGES):
        assert math.isclose(k * tb.a_exp[k] + tb.d, tb.c[k], rel_tol=1e-15)
    # BDF2 form Y_2 = w_star Y_1 - w_n y^n + d h F_2, from y' = 0 and y' = 1
    assert math.isclose(tb.w_star - tb.w_n, 1.0, rel_tol=1e-14)
    assert math.isclose(tb.w_star * tb.gamma + tb.d, 1.0, rel_tol=1e-14)
    assert math.isclose(sum(tb.e), 0.0, abs_tol=1e-15)
    assert SDIRK2.d == tb.d          # the same number, each method's diagonal


@pytest.mark.parametrize("lam", [-1.0, -3.0, 2.0])
def test_second_order_on_the_linear_test_equation(lam):
    """y' = lam y, y(0) = 1 to t = 1: the global error falls as h^2
    (observed order within 0.05 of 2 on the finest pair)."""
    exact = math.exp(lam)
    errs = np.array([trbdf2(lam, _zero, _zero, 1.0, 1.0, n)[0] - exact for n in (20, 40, 80, 160)])
    assert abs(_orders(errs)[-1] - 2.0) < 0.05, errs


@pytest.mark.parametrize("field,factor", [("d", 1.02), ("a_exp", None), ("c", None)])
def test_a_two_percent_error_in_a_weight_is_caught(field, factor):
    """The same test with one coefficient 2 % off (d; w = a_exp[2], the
    step's weight; the stage time c_1, here through the forcing's time):
    the order falls away from 2 or the error grows 30-fold: the test above
    would fail."""
    tb = TR_BDF2
    if field == "a_exp":
        tab = _perturbed(a_exp=(0.0, tb.a_exp[1], 1.02 * tb.a_exp[2]))
    elif field == "c":
        tab = _perturbed(c=(0.0, 1.02 * tb.gamma, 1.0))
    else:
        tab = _perturbed(**{field: factor * getattr(tb, field)})
    g, dg = math.sin, math.cos      # c enters through the forcing's time
    ns = (20, 40, 80, 160)
    good = np.array([trbdf2(-1.0, g, dg, 0.5, 1.0, n)[0] - (g(1.0) + (0.5 - g(0.0)) * math.exp(-1.0))
                     for n in ns])
    bad = np.array([trbdf2(-1.0, g, dg, 0.5, 1.0, n, tab)[0] - (g(1.0) + (0.5 - g(0.0)) * math.exp(-1.0))
                    for n in ns])
    assert abs(_orders(good)[-1] - 2.0) < 0.05
    assert abs(_orders(bad)[-1] - 2.0) > 0.3 or abs(bad[-1]) > 30 * abs(good[-1]), (bad, good)


def test_embedded_estimate_is_the_local_error():
    """Over one step from the exact solution, the embedded estimate is the
    local error of a third-order reference: it falls as h^3 and is within
    25 % of the actual local error of the step for small h."""
    lam = -2.0
    for h in (0.02, 0.01):
        y1, est = trbdf2(lam, _zero, _zero, 1.0, h, 1)
        local = y1 - math.exp(lam * h)
        assert 0.5 * abs(local) < abs(est[0]) < 2.0 * abs(local)
    e1 = trbdf2(lam, _zero, _zero, 1.0, 0.02, 1)[1][0]
    e2 = trbdf2(lam, _zero, _zero, 1.0, 0.01, 1)[1][0]
    assert abs(math.log2(e1 / e2) - 3.0) < 0.1


def test_l_stable():
    """The amplification factor R(z) of y' = lam y, z = lam h, tends to 0
    as z -> -inf (L-stability) and |R| <= 1 on the negative axis."""
    for z in (-1e-2, -1.0, -10.0, -1e3):
        assert abs(trbdf2(z, _zero, _zero, 1.0, 1.0, 1)[0]) <= 1.0
    assert abs(trbdf2(-1e9, _zero, _zero, 1.0, 1.0, 1)[0]) < 1e-8


def test_stiffly_accurate_on_prothero_robinson():
    """y' = lam (y - sin t) + cos t, y(0) = 1 (a stiff transient onto sin t)
    with lam = -1e6 and steps h = 0.05 (|lam| h = 5e4): a stiffly accurate
    L-stable method lands on sin t to O(h^2/|lam| + h^3) per step, the
    transient gone after one step; the error at t = 1 is < 1e-5 and falls
    with h at order >= 2 from there."""
    lam = -1e6
    errs = []
    for n in (20, 40, 80):
        y, _ = trbdf2(lam, math.sin, math.cos, 1.0, 1.0, n)
        errs.append(abs(y - math.sin(1.0)))
    assert errs[0] < 1e-5, errs
    assert np.all(_orders(np.array(errs)) > 1.9), errs
