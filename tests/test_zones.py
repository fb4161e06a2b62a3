"""Ignition zones from the wave's own history (meso_ddt.transient.zones):
the local wave speed is exact for uniform and uniformly accelerating
fronts, the wave counts as steady from where its speed settles within the
tolerance, and hot spots are classified by the wave they saw."""
import numpy as np
import pytest

from meso_ddt.transient import zones as Z

D = 296.0


def test_local_speed_is_exact_for_a_uniform_front_on_uneven_samples():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0.0, 60e-6, 3000))
    x = 1e-3 + D * t
    v = Z.local_speed(t, x)
    assert np.nanmax(np.abs(v / D - 1.0)) < 1e-9
    assert np.isfinite(v).all()


def test_local_speed_of_an_accelerating_front_is_its_mid_window_speed():
    t = np.linspace(0.0, 60e-6, 1234)         # window edges fall between samples
    a = 1e6                                   # m/s^2
    v = Z.local_speed(t, 0.5 * a * t ** 2)
    inner = (t > Z.WINDOW) & (t < t[-1] - Z.WINDOW)
    np.testing.assert_allclose(v[inner], a * t[inner], rtol=1e-9)


def test_steady_since_finds_where_an_exponential_approach_enters_the_tolerance():
    # D(t) = D (1 + A exp(-t/tau)): steady to tol from t* = tau ln(A/tol)
    A, tau, tol = 0.05, 8e-6, 1e-3
    t = np.linspace(0.0, 80e-6, 4001)
    x = D * t + D * A * tau * (1.0 - np.exp(-t / tau))
    dev = Z.speed_deviation(t, x, D)
    t_s, x_s = Z.steady_since(t, x, dev, tol)
    t_star = tau * np.log(A / tol)
    assert t_s == pytest.approx(t_star, abs=0.2e-6)
    assert x_s == pytest.approx(np.interp(t_s, t, x), rel=1e-12)
    # never steady: the deviation is still above tol at the end
    assert np.isnan(Z.steady_since(t, x, dev, 1e-8)[0])


def test_zones_face_start_up_and_steady_wave():
    A, tau = 0.05, 8e-6
    t = np.linspace(0.0, 80e-6, 4001)
    x = D * t + D * A * tau * (1.0 - np.exp(-t / tau))
    dev = Z.speed_deviation(t, x, D)
    tol = 1e-3                                 # steady from ~31 us
    x0 = np.array([50e-6, 2e-3, 8e-3, 15e-3, 19e-3])
    t_pass = np.array([0.1e-6, 6e-6, 27e-6, 50e-6, np.nan])
    t_event = t_pass + 3e-6
    zc = Z.zones_of_cells(x0, 100e-6, None, t_pass, t_event, t, dev, tol)
    assert list(zc) == [0, 1, 1, 2, -1]        # 27-30 us is still start-up
    assert Z.zone(8e-3, 100e-6, None, 33e-6, 36e-6, t, dev, tol) == "steady-wave"
    assert Z.zone(8e-3, 100e-6, None, np.nan, 36e-6, t, dev, tol) == "start-up"
    # a fixed x_startup overrides the history
    assert list(Z.zones_of_cells(x0, 100e-6, 4e-3, t_pass, t_event, t, dev, tol)) == [0, 1, 2, 2, -1]
