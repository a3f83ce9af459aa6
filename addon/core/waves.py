"""The wave model: the ocean is the local plane z = 0 plus a sum of sine waves.

    h(x, y, t) = sum_i a_i sin(k_i . (x, y) - w_i t + phi_i)
    k_i = (2 pi / lambda_i) (cos theta_i, sin theta_i),   w_i = sqrt(g |k_i|)

Units: amplitude and wavelength in metres, direction and phase in radians
(direction measured from local +X towards +Y), time in seconds.

Precision.  ``k . x - w t`` reaches 1e8 rad for t = 1e6 s and short waves, far
beyond what float32 can hold.  :func:`fold_phases` folds a local origin x0 and a
reference time t0 into one per-wave phase, reduced modulo 2 pi in float64, so
the float32 code (and the GLSL twin) only sees ``k . (x - x0) - w (t - t0)``
with small local coordinates and a phase in [0, 2 pi).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRAVITY = 9.81
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Waves:
    """A set of sine waves, stored as float64 arrays of equal length."""

    amplitude: np.ndarray
    wavelength: np.ndarray
    direction: np.ndarray
    phase: np.ndarray
    gravity: float = GRAVITY

    @staticmethod
    def from_lists(amplitude, wavelength, direction, phase=None, gravity=GRAVITY) -> Waves:
        a = np.atleast_1d(np.asarray(amplitude, dtype=np.float64))
        lam = np.atleast_1d(np.asarray(wavelength, dtype=np.float64))
        th = np.atleast_1d(np.asarray(direction, dtype=np.float64))
        ph = np.zeros_like(a) if phase is None else np.atleast_1d(np.asarray(phase, np.float64))
        a, lam, th, ph = np.broadcast_arrays(a, lam, th, ph)
        waves = Waves(a.copy(), lam.copy(), th.copy(), ph.copy(), float(gravity))
        waves.validate()
        return waves

    @staticmethod
    def empty(gravity=GRAVITY) -> Waves:
        return Waves.from_lists([], [], [], [], gravity)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if not np.isfinite(self.gravity) or self.gravity <= 0.0:
            raise ValueError(f"gravity must be a positive finite number, got {self.gravity!r}")
        for name in ("amplitude", "wavelength", "direction", "phase"):
            values = getattr(self, name)
            bad = ~np.isfinite(values)
            if bad.any():
                raise ValueError(f"wave {int(np.argmax(bad))}: {name} is not finite")
        if (self.amplitude < 0).any():
            raise ValueError(f"wave {int(np.argmax(self.amplitude < 0))}: amplitude is negative")
        if (self.wavelength <= 0).any():
            raise ValueError(f"wave {int(np.argmax(self.wavelength <= 0))}: wavelength must be > 0")

    def __len__(self) -> int:
        return int(self.amplitude.shape[0])

    def subset(self, keep) -> Waves:
        """The waves selected by a boolean mask or index array."""
        return Waves(self.amplitude[keep], self.wavelength[keep], self.direction[keep],
                     self.phase[keep], self.gravity)

    @property
    def wavenumber(self) -> np.ndarray:
        """|k| in rad/m."""
        return TWO_PI / self.wavelength

    @property
    def k(self) -> np.ndarray:
        """Wave vectors, shape (N, 2), rad/m."""
        kn = self.wavenumber
        return np.stack([kn * np.cos(self.direction), kn * np.sin(self.direction)], axis=-1)

    @property
    def omega(self) -> np.ndarray:
        """Angular frequency from deep-water dispersion, rad/s."""
        return np.sqrt(self.gravity * self.wavenumber)

    @property
    def max_slope(self) -> float:
        """Upper bound of |grad h| anywhere, at any time: sum a |k|."""
        return float(np.sum(self.amplitude * self.wavenumber))


def fold_phases(waves: Waves, origin=(0.0, 0.0), t0: float = 0.0) -> np.ndarray:
    """Per-wave phase at (origin, t0), ``(k . x0 - w t0 + phi) mod 2 pi``, in float64.

    Each product is reduced on its own before summing, so the result keeps the
    float64 relative accuracy of the products: about 1e-8 rad at 1e8 rad of
    phase (t = 1e6 s, 1 mm waves), ample for float32 shading afterwards.
    """
    k = waves.k
    x0 = np.asarray(origin, dtype=np.float64)
    total = (
        np.mod(waves.phase, TWO_PI)
        + np.mod(k[:, 0] * x0[0], TWO_PI)
        + np.mod(k[:, 1] * x0[1], TWO_PI)
        - np.mod(waves.omega * float(t0), TWO_PI)
    )
    return np.mod(total, TWO_PI)


def local_phase(k, omega, phase0, x, y, t):
    """``k . (x, y) - w t + phase0`` with local x, y, t; broadcasts pixels (...) over waves (N)."""
    x = np.asarray(x)[..., None]
    y = np.asarray(y)[..., None]
    t = np.asarray(t)[..., None]
    return k[:, 0] * x + k[:, 1] * y - omega * t + phase0


def wave_arrays(waves: Waves, origin=(0.0, 0.0), t0: float = 0.0, dtype=np.float64):
    """(k, omega, amplitude, phase0) ready for local evaluation, in ``dtype``."""
    return (
        waves.k.astype(dtype),
        waves.omega.astype(dtype),
        waves.amplitude.astype(dtype),
        fold_phases(waves, origin, t0).astype(dtype),
    )


def wave_height(waves: Waves, x, y, t, origin=(0.0, 0.0), t0=0.0, dtype=np.float64):
    """Height h at local (x, y) = world - origin and local time t = time - t0."""
    k, om, a, p0 = wave_arrays(waves, origin, t0, dtype)
    x, y, t = (np.asarray(v, dtype) for v in (x, y, t))
    return np.sum(a * np.sin(local_phase(k, om, p0, x, y, t)), axis=-1)


def wave_slopes(waves: Waves, x, y, t, origin=(0.0, 0.0), t0=0.0, dtype=np.float64, weight=None):
    """Slopes (dh/dx, dh/dy), shape (..., 2).  ``weight`` (..., N) scales each amplitude."""
    k, om, a, p0 = wave_arrays(waves, origin, t0, dtype)
    x, y, t = (np.asarray(v, dtype) for v in (x, y, t))
    c = a * np.cos(local_phase(k, om, p0, x, y, t))
    if weight is not None:
        c = c * weight
    return c @ k


def surface_normal(slopes):
    """Unit normal ``normalize(-dh/dx, -dh/dy, 1)`` from slopes (..., 2)."""
    slopes = np.asarray(slopes)
    m = np.concatenate([-slopes, np.ones_like(slopes[..., :1])], axis=-1)
    return m / np.linalg.norm(m, axis=-1, keepdims=True)


def wave_normal(waves: Waves, x, y, t, origin=(0.0, 0.0), t0=0.0, dtype=np.float64):
    return surface_normal(wave_slopes(waves, x, y, t, origin, t0, dtype))
