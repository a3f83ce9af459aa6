"""Band split, covariances and the affine map into reflection space."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from addon.core.arc import perpendicular
from addon.core.geometry import normalize, reflect_dir
from addon.core.rdf import (
    aliasing_covariance,
    elliptical_rescale,
    footprint_covariance,
    nyquist_weight,
    principal_axes,
    rdf_covariance,
    rdf_jacobian,
    screen_frequency,
    segment_coordinates,
)
from addon.core.waves import Waves, surface_normal, wave_slopes


def test_weights_fade_smoothly_before_nyquist():
    f = np.linspace(0, 1, 1001)
    w = nyquist_weight(f, 0.2, 0.45)
    assert w[f <= 0.2].min() == 1.0 and w[f >= 0.45].max() == 0.0
    assert np.all(np.diff(w) <= 0)
    assert np.max(np.abs(np.diff(w))) < 0.01  # no jumps


def test_screen_frequency_counts_cycles_per_pixel():
    k = np.array([[2 * np.pi / 4.0, 0.0]])  # 4 m waves along x
    f = screen_frequency(k, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    assert f[0, 0] == pytest.approx(0.25)


def test_aliasing_covariance_is_the_slope_covariance_over_space():
    waves = Waves.from_lists([0.05, 0.02, 0.01], [3.0, 1.1, 0.7], [0.2, 1.4, 2.9], [0, 1, 2])
    rng = np.random.default_rng(0)
    x, y = rng.uniform(-1e4, 1e4, (2, 400_000))
    s = wave_slopes(waves, x, y, 0.0)
    cov = aliasing_covariance(waves.k, waves.amplitude, np.zeros(3))
    np.testing.assert_allclose(cov, np.cov(s.T), rtol=0.02, atol=1e-5)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0, 1), min_size=3, max_size=3))
def test_split_conserves_total_slope_variance(w):
    waves = Waves.from_lists([0.05, 0.02, 0.01], [3.0, 1.1, 0.7], [0.2, 1.4, 2.9], [0, 1, 2])
    w = np.array(w)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-1e4, 1e4, (2, 200_000))
    sampled = np.cov(wave_slopes(waves, x, y, 0.0, weight=w).T)  # the point-sampled band
    total = aliasing_covariance(waves.k, waves.amplitude, w) + sampled
    full = aliasing_covariance(waves.k, waves.amplitude, np.zeros(3))
    np.testing.assert_allclose(total, full, rtol=0.03, atol=2e-5)


def test_footprint_covariance_matches_sampling_the_pixel():
    waves = Waves.from_lists([0.2, 0.1], [20.0, 9.0], [0.3, 2.0], [0.4, 1.0])
    dpdx, dpdy = np.array([0.05, 0.01, 0]), np.array([-0.02, 0.08, 0])
    x0, y0 = 3.0, -2.0
    phase = waves.k @ [x0, y0] + waves.phase
    cov = footprint_covariance(waves.k, waves.amplitude, np.ones(2), np.sin(phase), dpdx, dpdy)
    rng = np.random.default_rng(2)
    u, v = rng.uniform(-0.5, 0.5, (2, 400_000))
    s = wave_slopes(waves, x0 + u * dpdx[0] + v * dpdy[0], y0 + u * dpdx[1] + v * dpdy[1], 0.0)
    np.testing.assert_allclose(cov, np.cov(s.T), rtol=0.03)


@settings(max_examples=60, deadline=None)
@given(st.floats(-0.9, 0.9), st.floats(-0.9, 0.9), st.floats(0.05, 1.5), st.floats(0, 6.28))
def test_rdf_jacobian_matches_finite_differences(sx, sy, elev, azim):
    v = -np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    s = np.array([sx, sy])
    jac = rdf_jacobian(v, s)
    eps = 1e-6
    for j in range(2):
        d = np.zeros(2)
        d[j] = eps
        fd = (reflect_dir(v, surface_normal(s + d)) - reflect_dir(v, surface_normal(s - d))) / (
            2 * eps)
        np.testing.assert_allclose(jac[:, j], fd, atol=1e-6)


def test_affine_map_matches_monte_carlo_reflections():
    v = normalize(np.array([1.0, 0.2, -0.15]))
    mean = np.array([0.03, -0.01])
    cov_s = np.array([[4e-4, 1e-4], [1e-4, 1e-4]])
    rng = np.random.default_rng(3)
    s = rng.multivariate_normal(mean, cov_s, 400_000)
    r = reflect_dir(v, surface_normal(s))
    r_bar = reflect_dir(v, surface_normal(mean))
    e1 = perpendicular(r_bar)
    e2 = np.cross(r_bar, e1)
    coords = np.stack([r @ e1, r @ e2], -1)
    predicted = rdf_covariance(rdf_jacobian(v, mean), cov_s, e1, e2)
    np.testing.assert_allclose(np.cov(coords.T), predicted, rtol=0.03, atol=1e-7)


@settings(max_examples=60, deadline=None)
@given(st.floats(1e-6, 1), st.floats(-1, 1), st.floats(1e-6, 1))
def test_principal_axes_match_eigh(a, b, c):
    m = np.array([[a, b * np.sqrt(a * c)], [b * np.sqrt(a * c), c]])
    lmax, lmin, e = principal_axes(m)
    vals = np.linalg.eigvalsh(m)
    assert lmax == pytest.approx(vals[1], abs=1e-12)
    assert lmin == pytest.approx(max(vals[0], 0.0), abs=1e-12)
    np.testing.assert_allclose(m @ e, lmax * e, atol=1e-10)


def test_elliptical_rescale_is_identity_for_a_circle():
    cov = np.eye(2) * 3e-5
    p0, p1 = np.array([0.01, -0.002]), np.array([-0.003, 0.004])
    sigma2, alpha, q0, q1 = elliptical_rescale(cov, 0.01, p0, p1)
    assert sigma2 == pytest.approx(3e-5)
    assert alpha == pytest.approx(0.01)
    np.testing.assert_allclose([q0, q1], [p0, p1])


def test_elliptical_rescale_keeps_total_covariance_isotropic():
    cov = np.array([[9e-4, 2e-4], [2e-4, 1e-4]])
    alpha = 0.02
    sigma2, alpha_e, _, _ = elliptical_rescale(cov, alpha, np.zeros(2), np.zeros(2))
    lmax, lmin, _ = principal_axes(cov)
    kappa = np.sqrt((lmin + alpha**2 / 4) / (lmax + alpha**2 / 4))
    assert sigma2 + alpha_e**2 / 4 == pytest.approx(lmin + alpha**2 / 4)
    assert alpha_e**2 == pytest.approx(alpha**2 * kappa)  # equal area after the squeeze


def test_segment_coordinates():
    h, u0, u1 = segment_coordinates(np.array([-1.0, 0.5]), np.array([2.0, 0.5]))
    assert (h, u0, u1) == pytest.approx((0.5, -1.0, 2.0))
    h, u0, u1 = segment_coordinates(np.array([0.3, 0.4]), np.array([0.3, 0.4]))
    assert h**2 + u0**2 == pytest.approx(0.25) and u0 == u1
