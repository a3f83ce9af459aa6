"""Wind-wave spectra and the deterministic generation of N sine waves from them.

The terms follow Blender's Ocean modifier so an artist recognises them:
``wind_velocity`` (m/s), ``fetch_jonswap`` (km), ``sharpen_peak_jonswap``
(the JONSWAP peak enhancement gamma), ``wave_direction`` (radians),
``wave_scale_min``/``wave_scale_max`` (the smallest and largest wavelength, m)
and ``random_seed``.  ``spread`` is the directional spread: the standard
deviation, in radians, of the wave directions around ``wave_direction``
(Blender's "Alignment" is its opposite: alignment 1 is spread 0).

Spectra are one-sided frequency spectra S(w) in m^2 s, so the height variance is
the integral of S over w.  Each generated wave represents one band of equal
log-wavelength width, and its amplitude carries that band's energy exactly:
``a^2 / 2 = integral of S over the band``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .waves import GRAVITY, TWO_PI, Waves

SPECTRA = ("PIERSON_MOSKOWITZ", "JONSWAP")


@dataclass(frozen=True)
class SpectrumSettings:
    spectrum: str = "JONSWAP"
    wind_velocity: float = 10.0
    fetch_jonswap: float = 120.0
    sharpen_peak_jonswap: float = 3.3
    wave_direction: float = 0.0
    spread: float = 0.5
    wave_scale_min: float = 0.05
    wave_scale_max: float = 200.0
    count: int = 32
    random_seed: int = 0
    gravity: float = GRAVITY

    def validate(self) -> None:
        if self.spectrum not in SPECTRA:
            raise ValueError(f"spectrum must be one of {SPECTRA}, got {self.spectrum!r}")
        positive = ("wind_velocity", "fetch_jonswap", "sharpen_peak_jonswap",
                    "wave_scale_min", "wave_scale_max", "gravity")
        for name in positive:
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a positive finite number, got {value!r}")
        if not (np.isfinite(self.spread) and self.spread >= 0):
            raise ValueError(f"spread must be >= 0 radians, got {self.spread!r}")
        if not np.isfinite(self.wave_direction):
            raise ValueError("wave_direction is not finite")
        if self.wave_scale_min >= self.wave_scale_max:
            raise ValueError("wave_scale_min must be smaller than wave_scale_max")
        if not 1 <= int(self.count) <= 4096:
            raise ValueError(f"count must be between 1 and 4096, got {self.count!r}")


def pierson_moskowitz(omega, wind_velocity, gravity=GRAVITY):
    """Pierson-Moskowitz S(w): alpha g^2 w^-5 exp(-0.74 (g / (U w))^4), alpha = 8.1e-3."""
    omega = np.asarray(omega, dtype=np.float64)
    w0 = gravity / wind_velocity
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s = 8.1e-3 * gravity**2 * omega**-5.0 * np.exp(-0.74 * (w0 / omega) ** 4)
    return np.where(omega > 0, s, 0.0)


def jonswap_peak(wind_velocity, fetch_km, gravity=GRAVITY):
    """(alpha, w_p) of JONSWAP for a wind over a fetch (Hasselmann et al. 1973)."""
    fetch = fetch_km * 1000.0
    alpha = 0.076 * (wind_velocity**2 / (fetch * gravity)) ** 0.22
    omega_p = 22.0 * (gravity**2 / (wind_velocity * fetch)) ** (1.0 / 3.0)
    return alpha, omega_p


def jonswap(omega, wind_velocity, fetch_km, gamma=3.3, gravity=GRAVITY):
    """JONSWAP S(w) = alpha g^2 w^-5 exp(-5/4 (w_p/w)^4) gamma^r."""
    omega = np.asarray(omega, dtype=np.float64)
    alpha, wp = jonswap_peak(wind_velocity, fetch_km, gravity)
    sigma = np.where(omega <= wp, 0.07, 0.09)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        r = np.exp(-((omega - wp) ** 2) / (2.0 * sigma**2 * wp**2))
        s = alpha * gravity**2 * omega**-5.0 * np.exp(-1.25 * (wp / omega) ** 4) * gamma**r
    return np.where(omega > 0, s, 0.0)


def spectral_density(settings: SpectrumSettings, omega):
    if settings.spectrum == "PIERSON_MOSKOWITZ":
        return pierson_moskowitz(omega, settings.wind_velocity, settings.gravity)
    return jonswap(omega, settings.wind_velocity, settings.fetch_jonswap,
                   settings.sharpen_peak_jonswap, settings.gravity)


def dispersion_omega(wavelength, gravity=GRAVITY):
    return np.sqrt(gravity * TWO_PI / np.asarray(wavelength, dtype=np.float64))


def band_edges(settings: SpectrumSettings) -> np.ndarray:
    """Wavelength edges of ``count`` bands of equal log-width, longest first."""
    return np.geomspace(settings.wave_scale_max, settings.wave_scale_min, int(settings.count) + 1)


def band_energy(settings: SpectrumSettings, nodes: int = 48) -> np.ndarray:
    """Height variance per band, Gauss-Legendre in log w over each band."""
    w_edges = dispersion_omega(band_edges(settings), settings.gravity)
    x, wq = np.polynomial.legendre.leggauss(nodes)
    lo, hi = np.log(w_edges[:-1, None]), np.log(w_edges[1:, None])
    logw = 0.5 * (hi - lo) * x + 0.5 * (hi + lo)
    omega = np.exp(logw)
    return np.sum(0.5 * (hi - lo) * wq * spectral_density(settings, omega) * omega, axis=-1)


def generate_waves(settings: SpectrumSettings) -> Waves:
    """``count`` waves, one per log-wavelength band; deterministic for a seed."""
    settings.validate()
    rng = np.random.default_rng(int(settings.random_seed))
    edges = np.log(band_edges(settings))
    jitter = rng.random(int(settings.count))
    wavelength = np.exp(edges[:-1] + (edges[1:] - edges[:-1]) * jitter)
    direction = settings.wave_direction + settings.spread * rng.standard_normal(int(settings.count))
    phase = rng.random(int(settings.count)) * TWO_PI
    amplitude = np.sqrt(2.0 * band_energy(settings))
    return Waves.from_lists(amplitude, wavelength, np.mod(direction, TWO_PI), phase,
                            settings.gravity)
