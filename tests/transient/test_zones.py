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
    t_arr = np.array([0.1e-6, 6e-6, 27e-6, 50e-6, np.nan])
    t_event = t_arr + 3e-6
    zc = Z.zones_of_cells(x0, 100e-6, None, t_arr, t_event, t, dev, tol)
    assert list(zc) == [0, 1, 1, 2, -1]        # 27-30 us is still start-up
    assert Z.zone(8e-3, 100e-6, None, 33e-6, 36e-6, t, dev, tol) == "steady-wave"
    assert Z.zone(8e-3, 100e-6, None, np.nan, 36e-6, t, dev, tol) == "start-up"
    # a fixed x_startup overrides the history
    assert list(Z.zones_of_cells(x0, 100e-6, 4e-3, t_arr, t_event, t, dev, tol)) == [0, 1, 2, 2, -1]
    # x_face = 0: no face layer
    assert Z.zones_of_cells(x0, 0.0, None, t_arr, t_event, t, dev, tol)[0] == 1


def test_no_speed_sample_between_arrival_and_event_is_start_up():
    """A hot spot that ignites before the wave's speed is known (no sample
    in [t_arr, t_event], e.g. before the mid-level front entered the bed)
    cannot be the steady wave's, however steady the wave is later."""
    t = np.linspace(10e-6, 40e-6, 301)
    dev = np.zeros_like(t)                     # perfectly steady wherever measured
    zc = Z.zones_of_cells(np.array([1e-3, 1e-3]), 1e-4, None, np.array([2e-6, 9e-6]),
                          np.array([8e-6, 12e-6]), t, dev, 1e-3)
    assert list(zc) == [1, 2]


def test_arrival_speeds_of_the_foot():
    x0 = (np.arange(400) + 0.5) * 10e-6
    t_arr = x0 / D + 1e-6
    t_arr[-20:] = np.nan                       # not arrived yet
    v = Z.arrival_speeds(x0, t_arr)
    assert np.all(np.isnan(v[-20:]))
    np.testing.assert_allclose(v[:-20], D, rtol=1e-9)
    # a foot that slows from 2 D to D at t = 2 us: each speed where the window holds one only
    t_arr = np.where(x0 < 2 * D * 2e-6, x0 / (2 * D), 2e-6 + (x0 - 2 * D * 2e-6) / D)
    v = Z.arrival_speeds(x0, t_arr)
    early, late = t_arr < 2e-6 - 0.5 * Z.WINDOW, t_arr > 2e-6 + 0.5 * Z.WINDOW
    np.testing.assert_allclose(v[early], 2 * D, rtol=1e-9)
    np.testing.assert_allclose(v[late], D, rtol=1e-9)


def test_foot_level():
    assert Z.foot_level(0.655, 0.92) == pytest.approx(0.655 + 0.01 * (0.92 - 0.655), rel=1e-15)
