import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from addon.core.waves import (
    Waves,
    fold_phases,
    surface_normal,
    wave_height,
    wave_normal,
    wave_slopes,
)


def random_waves(seed, n=8):
    rng = np.random.default_rng(seed)
    return Waves.from_lists(rng.uniform(0.0, 0.3, n), rng.uniform(0.5, 40.0, n),
                            rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000), st.floats(-50, 50), st.floats(-50, 50), st.floats(0, 100))
def test_slopes_match_finite_differences_of_height(seed, x, y, t):
    waves = random_waves(seed)
    eps = 1e-5
    dx = (wave_height(waves, x + eps, y, t) - wave_height(waves, x - eps, y, t)) / (2 * eps)
    dy = (wave_height(waves, x, y + eps, t) - wave_height(waves, x, y - eps, t)) / (2 * eps)
    np.testing.assert_allclose(wave_slopes(waves, x, y, t), [dx, dy], atol=1e-6)


def test_height_matches_the_defining_sum():
    waves = random_waves(3)
    x, y, t = 1.7, -4.2, 12.5
    k = 2 * np.pi / waves.wavelength
    expected = np.sum(waves.amplitude * np.sin(
        k * np.cos(waves.direction) * x + k * np.sin(waves.direction) * y
        - np.sqrt(9.81 * k) * t + waves.phase))
    assert wave_height(waves, x, y, t) == pytest.approx(expected, abs=1e-12)


def test_normal_is_unit_and_orthogonal_to_the_surface_tangents():
    waves = random_waves(5)
    xs = np.linspace(-10, 10, 50)
    n = wave_normal(waves, xs, xs * 0.3, 2.0)
    s = wave_slopes(waves, xs, xs * 0.3, 2.0)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)
    tx = np.stack([np.ones_like(xs), np.zeros_like(xs), s[:, 0]], -1)
    ty = np.stack([np.zeros_like(xs), np.ones_like(xs), s[:, 1]], -1)
    np.testing.assert_allclose(np.sum(n * tx, -1), 0, atol=1e-12)
    np.testing.assert_allclose(np.sum(n * ty, -1), 0, atol=1e-12)
    assert (n[:, 2] > 0).all()


def test_dispersion_and_direction_convention():
    waves = Waves.from_lists([1.0], [10.0], [np.pi / 2])
    k = waves.k[0]
    np.testing.assert_allclose(k, [0.0, 2 * np.pi / 10.0], atol=1e-15)
    assert waves.omega[0] ** 2 == pytest.approx(9.81 * 2 * np.pi / 10.0)
    # crest moves towards +Y at the phase speed w / k
    c = waves.omega[0] / waves.wavenumber[0]
    assert wave_height(waves, 0.0, c * 3.0, 3.0) == pytest.approx(wave_height(waves, 0, 0, 0))


def long_double_height(waves, x, y, t):
    ld = np.longdouble
    k = ld(2) * ld(np.pi) / waves.wavelength.astype(ld)
    om = np.sqrt(ld(waves.gravity) * k)
    ph = (k * np.cos(waves.direction.astype(ld)) * ld(x) + k * np.sin(waves.direction.astype(ld))
          * ld(y) - om * ld(t) + waves.phase.astype(ld))
    return float(np.sum(waves.amplitude.astype(ld) * np.sin(ph)))


@pytest.mark.skipif(np.finfo(np.longdouble).eps > 1e-18, reason="needs 80-bit long double")
def test_float32_stays_accurate_at_large_time_and_position():
    waves = Waves.from_lists([0.01, 0.02, 0.05], [0.01, 0.5, 30.0], [0.3, 1.2, 2.5], [0.1, 2, 4])
    origin, t0 = (1e5 - 3.0, -1e5 + 2.0), 1e6
    x, y, t = 1e5, -1e5, 1e6 + 0.04
    truth = long_double_height(waves, x, y, t)
    local = wave_height(waves, np.float32(x - origin[0]), np.float32(y - origin[1]),
                        np.float32(t - t0), origin=origin, t0=t0, dtype=np.float32)
    assert abs(local - truth) < 2e-5
    # Without the fold, float32 has no idea where the wave is.
    naive = wave_height(waves, np.float32(x), np.float32(y), np.float32(t), dtype=np.float32)
    assert abs(naive - truth) > 1e-3


def test_fold_phases_is_reduced_and_consistent():
    waves = random_waves(9)
    p = fold_phases(waves, (1234.5, -77.25), 5000.0)
    assert ((p >= 0) & (p < 2 * np.pi)).all()
    h_fold = wave_height(waves, 0.5, 0.25, 0.01, origin=(1234.5, -77.25), t0=5000.0)
    assert h_fold == pytest.approx(wave_height(waves, 1235.0, -77.0, 5000.01), abs=1e-9)


def test_flat_surface_normal_is_up():
    np.testing.assert_allclose(surface_normal(np.zeros((3, 2))), [[0, 0, 1]] * 3)
    assert len(Waves.empty()) == 0
    assert wave_height(Waves.empty(), 1.0, 2.0, 3.0) == 0.0


@pytest.mark.parametrize("field,value,message", [
    ("wavelength", 0.0, "wavelength"), ("wavelength", -1.0, "wavelength"),
    ("amplitude", -0.1, "amplitude"), ("phase", np.nan, "phase"),
    ("direction", np.inf, "direction")])
def test_bad_waves_are_refused_with_the_field_named(field, value, message):
    args = {"amplitude": [0.1, 0.1], "wavelength": [1.0, 2.0], "direction": [0, 1],
            "phase": [0, 0]}
    args[field] = [args[field][0], value]
    with pytest.raises(ValueError, match=f"wave 1: {message}"):
        Waves.from_lists(**args)
