import itertools

import numpy as np
import pytest

from addon.core.spectrum import (
    SpectrumSettings,
    band_edges,
    band_energy,
    dispersion_omega,
    generate_waves,
    jonswap,
    jonswap_peak,
    pierson_moskowitz,
    spectral_density,
)
from addon.core.waves import wave_height


def test_pierson_moskowitz_total_variance_matches_closed_form():
    # integral of alpha g^2 w^-5 exp(-B w^-4) dw = alpha g^2 / (4 B), B = 0.74 (g / U)^4
    u, g = 12.0, 9.81
    closed = 8.1e-3 * g**2 / (4 * 0.74 * (g / u) ** 4)
    cfg = SpectrumSettings(spectrum="PIERSON_MOSKOWITZ", wind_velocity=u, count=256,
                           wave_scale_min=0.01, wave_scale_max=5000.0)
    assert band_energy(cfg).sum() == pytest.approx(closed, rel=1e-3)
    # and the significant wave height is the textbook 0.21 U^2 / g
    assert 4 * np.sqrt(closed) == pytest.approx(0.21 * u**2 / g, rel=0.01)


def test_band_energy_matches_an_independent_fine_trapezoid():
    cfg = SpectrumSettings(count=12, wave_scale_min=0.1, wave_scale_max=150.0)
    w_edges = dispersion_omega(band_edges(cfg))
    trapz = []
    for lo, hi in itertools.pairwise(w_edges):
        w = np.linspace(lo, hi, 20001)
        s = spectral_density(cfg, w)
        trapz.append(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(w)))
    np.testing.assert_allclose(band_energy(cfg), trapz, rtol=1e-5, atol=1e-12)


def test_jonswap_peak_frequency_and_enhancement():
    u, fetch = 15.0, 80.0
    alpha, wp = jonswap_peak(u, fetch)
    w = np.linspace(0.2 * wp, 3 * wp, 200001)
    assert w[np.argmax(jonswap(w, u, fetch))] == pytest.approx(wp, rel=2e-3)
    # at the peak the enhancement factor is exactly gamma
    plain = alpha * 9.81**2 * wp**-5 * np.exp(-1.25)
    assert jonswap(wp, u, fetch, gamma=3.3) == pytest.approx(3.3 * plain, rel=1e-12)
    assert jonswap(wp, u, fetch, gamma=1.0) == pytest.approx(plain, rel=1e-12)


def test_pierson_moskowitz_peak_closed_form():
    u = 10.0
    w = np.linspace(0.3, 3.0, 300001)
    peak = w[np.argmax(pierson_moskowitz(w, u))]
    assert peak == pytest.approx((9.81 / u) * (4 * 0.74 / 5) ** 0.25, rel=1e-4)


def test_amplitudes_carry_their_band_energy():
    cfg = SpectrumSettings(count=16)
    waves = generate_waves(cfg)
    np.testing.assert_allclose(0.5 * waves.amplitude**2, band_energy(cfg), rtol=1e-12)
    edges = band_edges(cfg)
    assert ((waves.wavelength <= edges[:-1]) & (waves.wavelength >= edges[1:])).all()


def test_height_variance_over_space_is_the_spectrum_variance():
    cfg = SpectrumSettings(count=24, wave_scale_min=0.5, wave_scale_max=80.0, random_seed=4)
    waves = generate_waves(cfg)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-5e4, 5e4, (2, 200_000))
    var = np.var(wave_height(waves, x, y, 0.0))
    assert var == pytest.approx(band_energy(cfg).sum(), rel=0.03)


def test_generation_is_deterministic_per_seed():
    a = generate_waves(SpectrumSettings(random_seed=7))
    b = generate_waves(SpectrumSettings(random_seed=7))
    c = generate_waves(SpectrumSettings(random_seed=8))
    np.testing.assert_array_equal(a.phase, b.phase)
    np.testing.assert_array_equal(a.direction, b.direction)
    assert not np.allclose(a.phase, c.phase)


def test_spread_shapes_the_directions():
    narrow = generate_waves(SpectrumSettings(count=400, spread=0.05, wave_direction=1.0))
    d = np.angle(np.exp(1j * (narrow.direction - 1.0)))
    assert np.std(d) == pytest.approx(0.05, rel=0.15)
    aligned = generate_waves(SpectrumSettings(count=10, spread=0.0, wave_direction=2.0))
    np.testing.assert_allclose(aligned.direction, 2.0)


@pytest.mark.parametrize("field,value", [
    ("wind_velocity", 0.0), ("wind_velocity", np.nan), ("fetch_jonswap", -1.0),
    ("wave_scale_min", 0.0), ("spread", -0.1), ("count", 0), ("count", 10**6),
    ("spectrum", "PHILLIPS")])
def test_bad_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field if field != "spectrum" else "spectrum"):
        generate_waves(SpectrumSettings(**{field: value}))


def test_min_must_be_below_max():
    with pytest.raises(ValueError, match="wave_scale_min"):
        generate_waves(SpectrumSettings(wave_scale_min=10.0, wave_scale_max=5.0))
