"""The precomputed line integral of a Gaussian-blurred light disk (paper section 3.3).

With the disk's angular radius alpha as the unit, C(rho, sigma) is the chance
that a reflection drawn from a circular Gaussian of standard deviation sigma
around a point at distance rho from the disk's centre lands inside the disk.
Along a straight segment at perpendicular distance h from the centre, running
from along-line distance u0 to u1 (measured from the foot of that
perpendicular), the time fraction spent in the light is

    fraction = (F(h, u1, sigma) - F(h, u0, sigma)) / (u1 - u0),
    F(h, u, sigma) = integral_0^u C(sqrt(h^2 + x^2), sigma) dx   (odd in u).

The table stores F in coordinates that keep every cell useful for every sigma
and keep the disk's rim on the same nodes at every blur level, so that
interpolating between blur levels never blends a rim with a shifted copy:

    s   = sigma / (1 + sigma)                      in [0, 1]   (s = 1: sigma = inf)
    x(v) = v / 2                   for v <= 1      (inside the disk: fixed map)
         = 1/2 + (v - 1) / (2 K sigma)  for v > 1  (C's tail, K = 5), clamped to 1
    x_h = x(h),  x_u = x(|u|)  (F is odd in u)
    T   = (1 + sigma^2) / (1 + K sigma) * F        finite as sigma -> inf

so ``fraction = (1 + K sigma) (T(u1) - T(u0)) / ((1 + sigma^2) (u1 - u0))``.
Inputs beyond the table clamp, which is exact up to C's tail (exp(-K^2 / 2) =
4e-6).  Array layout is [s, x_h, x_u] (C order), i.e. a 3-D texture of width
N_u, height N_h and depth N_s; grid points sit on both ends of each axis and,
with N_h and N_u odd, on x = 1/2, the rim.

:func:`table_lookup` interpolates trilinearly from the eight neighbouring grid
values in float32 arithmetic: the GLSL's sampler filter at texel centres does
the same (a GPU rounds its weights to 8 bits; measured harmless in
tests/core/test_table.py).
"""

from __future__ import annotations

import hashlib
import inspect
import os
import sys
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

TABLE_VERSION = 2
SUPPORT_K = 5.0
DEFAULT_SHAPE = (64, 129, 257)  # (N_s, N_h, N_u): 8.5 MB of float32


def erfc(x):
    """Complementary error function, fractional error < 1.2e-7 (Numerical Recipes' erfcc)."""
    x = np.asarray(x, dtype=np.float64)
    z = np.abs(x)
    t = 1.0 / (1.0 + 0.5 * z)
    poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (
        -0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (
            -0.82215223 + t * 0.17087277))))))))
    ans = t * np.exp(poly)
    return np.where(x >= 0, ans, 2.0 - ans)


def normal_cdf(x):
    return 0.5 * erfc(-np.asarray(x) / np.sqrt(2.0))


def sigma_of_s(s):
    s = np.asarray(s, dtype=np.float64)
    return np.where(s < 1.0, s / np.maximum(1.0 - s, 1e-300), np.inf)


def blurred_disk(rho, sigma, nodes=160):
    """C(rho, sigma) for a unit disk, sigma > 0: a 1-D integral of normal CDFs.

    With the Gaussian centred at (rho, 0), integrate over the disk's chord
    coordinate y = a sin(theta), a = min(1, 9 sigma), which is smooth in theta.
    """
    rho = np.asarray(rho, dtype=np.float64)[..., None]
    a = min(1.0, 9.0 * float(sigma))
    x, w = np.polynomial.legendre.leggauss(nodes)
    theta = 0.5 * np.pi * x
    y = a * np.sin(theta)
    half_chord = np.sqrt(np.maximum(1.0 - y * y, 0.0))
    dens = np.exp(-0.5 * (y / sigma) ** 2) / (np.sqrt(2.0 * np.pi) * sigma)
    inside = normal_cdf((half_chord - rho) / sigma) - normal_cdf((-half_chord - rho) / sigma)
    return np.sum(w * 0.5 * np.pi * a * np.cos(theta) * dens * inside, axis=-1)


def table_axis(v, tail):
    """The axis coordinate x(v) of a distance v in light radii, with ``tail`` = K sigma
    (at least 1e-6); float32 like the GLSL twin."""
    f32 = np.float32
    v = np.abs(np.asarray(v, f32))
    tail = np.asarray(tail, f32)
    return np.minimum(np.where(v <= f32(1), f32(0.5) * v,
                               f32(0.5) + f32(0.5) * (v - f32(1)) / tail), f32(1))


def coordinate_inverse(x, sigma):
    """The distance v at axis coordinate x (x in [0, 1], sigma finite)."""
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.5, 2.0 * x, 1.0 + (2.0 * x - 1.0) * SUPPORT_K * sigma)


def _level(s, x_h, x_u, oversample=8):
    """T[x_h, x_u] at one s."""
    sigma = float(sigma_of_s(s))
    if not np.isfinite(sigma):  # the limit (1/2) exp(-(h^2 + u^2)/(2 sigma^2)), u, h ~ K sigma
        k = SUPPORT_K
        m_h = np.maximum(2.0 * x_h - 1.0, 0.0)[:, None]
        m_u = np.maximum(2.0 * x_u - 1.0, 0.0)[None, :]
        return (np.exp(-0.5 * (k * m_h) ** 2) * np.sqrt(np.pi / 2.0) / (2.0 * k)
                * (1.0 - erfc(k * m_u / np.sqrt(2.0))))
    h = coordinate_inverse(x_h, sigma)[:, None]
    if sigma == 0.0:  # a hard disk: F = clamp(u, -w, w), w = sqrt(1 - h^2)
        half = np.sqrt(np.maximum(1.0 - h**2, 0.0))
        return np.minimum(coordinate_inverse(x_u, 0.0)[None, :], half)
    radius = 1.0 + SUPPORT_K * sigma
    rho_grid = np.linspace(0.0, radius * np.sqrt(2.0), 8193)
    c_grid = blurred_disk(rho_grid, sigma)
    fine = coordinate_inverse(np.linspace(0.0, 1.0, (len(x_u) - 1) * oversample + 1), sigma)
    c = np.interp(np.sqrt(h**2 + fine[None, :] ** 2), rho_grid, c_grid)
    cumulative = np.concatenate([np.zeros((len(x_h), 1)), np.cumsum(
        0.5 * np.diff(fine)[None, :] * (c[:, 1:] + c[:, :-1]), axis=1)], axis=1)
    return (1.0 + sigma**2) / radius * cumulative[:, ::oversample]


@dataclass(frozen=True)
class LineTable:
    values: np.ndarray  # float32, shape (N_s, N_h, N_u)

    @property
    def shape(self):
        return self.values.shape

    @property
    def nbytes(self) -> int:
        return int(self.values.nbytes)


def compute_table(shape=DEFAULT_SHAPE) -> LineTable:
    n_s, n_h, n_u = shape
    s = np.linspace(0.0, 1.0, n_s)
    x_h = np.linspace(0.0, 1.0, n_h)
    x_u = np.linspace(0.0, 1.0, n_u)
    values = np.stack([_level(si, x_h, x_u) for si in s]).astype(np.float32)
    return LineTable(values)


_CACHE_DIR: Path | None = None


def set_cache_dir(path) -> None:
    """Where tables are cached (the add-on points this at its user folder); None: default."""
    global _CACHE_DIR
    _CACHE_DIR = None if path is None else Path(path)


def cache_dir() -> Path:
    """``set_cache_dir``'s folder, else $GLINT_CACHE_DIR, else ~/.cache/glint."""
    if _CACHE_DIR is not None:
        return _CACHE_DIR
    root = os.environ.get("GLINT_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "glint")
    return Path(root)


# The functions whose results the table holds: a cached table is named after their
# source, so an edit of any of them can never load a table the old code computed.
COMPUTED_BY = ("erfc", "normal_cdf", "sigma_of_s", "blurred_disk", "table_axis",
               "coordinate_inverse", "_level", "compute_table")


@cache
def code_digest() -> str:
    module = sys.modules[__name__]
    source = "".join(inspect.getsource(getattr(module, name)) for name in COMPUTED_BY)
    return hashlib.sha256(source.encode()).hexdigest()[:12]


def cache_key(shape) -> str:
    tag = f"v{TABLE_VERSION}-K{SUPPORT_K}-{'x'.join(map(str, shape))}-{code_digest()}"
    return f"line_table_{tag}_{hashlib.sha1(tag.encode()).hexdigest()[:8]}.npy"


_MEMO: dict = {}


def is_cached(shape=DEFAULT_SHAPE, directory: Path | None = None) -> bool:
    """Whether ``load_table`` finds the table in memory or on disk (no computing)."""
    shape = tuple(int(n) for n in shape)
    directory = Path(directory) if directory else cache_dir()
    return shape in _MEMO or (directory / cache_key(shape)).is_file()


def load_table(shape=DEFAULT_SHAPE, directory: Path | None = None) -> LineTable:
    """The table for ``shape``: from memory, the disk cache, or computed and cached.

    The cache file is written to a temporary name and renamed, so a crash never
    leaves a partial table; an unreadable or mis-shaped file is recomputed.
    """
    shape = tuple(int(n) for n in shape)
    if shape in _MEMO:
        return _MEMO[shape]
    directory = Path(directory) if directory else cache_dir()
    path = directory / cache_key(shape)
    table = None
    try:
        values = np.load(path, allow_pickle=False)
        if values.shape == shape and values.dtype == np.float32 and np.isfinite(values).all():
            table = LineTable(values)
    except (OSError, ValueError):
        table = None
    if table is None:
        table = compute_table(shape)
        try:
            directory.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
            with os.fdopen(fd, "wb") as handle:
                np.save(handle, table.values)
            os.replace(tmp, path)
        except OSError:
            pass  # a read-only cache only costs the recomputation next time
    _MEMO[shape] = table
    return table


def table_lookup(values, x_h, x_u, s):
    """Trilinear interpolation of T, float32 throughout like the GLSL twin.

    x_h and s clamp to [0, 1]; x_u is odd (T(-x) = -T(x)) and clamps to [-1, 1].
    """
    n_s, n_h, n_u = values.shape
    f32 = np.float32
    sign = np.where(np.asarray(x_u) < 0, f32(-1), f32(1))
    coords = []
    for x, n in ((s, n_s), (x_h, n_h), (np.abs(x_u), n_u)):
        f = np.clip(np.asarray(x, f32), f32(0), f32(1)) * f32(n - 1)
        i = np.minimum(np.floor(f), f32(n - 2)).astype(np.int32)
        coords.append((i, (f - i).astype(f32)))
    (i_s, f_s), (i_h, f_h), (i_u, f_u) = coords
    result = np.zeros(np.broadcast_shapes(i_s.shape, i_h.shape, i_u.shape), f32)
    for ds in (0, 1):
        ws = f_s if ds else f32(1) - f_s
        for dh in (0, 1):
            wh = f_h if dh else f32(1) - f_h
            for du in (0, 1):
                wu = f_u if du else f32(1) - f_u
                result = result + ws * wh * wu * values[i_s + ds, i_h + dh, i_u + du]
    return sign * result


def line_integral(values, h, u0, u1, sigma2, alpha):
    """Fraction of the segment (h, u0 -> u1) inside the disk of radius alpha blurred by sigma2.

    All lengths are angles in radians.  A segment shorter than one table cell
    along u is widened to one cell about its midpoint: the static limit is C
    averaged over that cell along the line.
    """
    f32 = np.float32
    alpha = np.maximum(np.asarray(alpha, f32), f32(1e-9))
    sigma = np.minimum(np.sqrt(np.maximum(np.asarray(sigma2, f32), f32(0))) / alpha, f32(1e9))
    tail = np.maximum(f32(SUPPORT_K) * sigma, f32(1e-6))
    big = f32(1e15)  # far past the table at any blur; keeps inf - inf out
    u0 = np.clip(np.asarray(u0, f32) / alpha, -big, big)
    u1 = np.clip(np.asarray(u1, f32) / alpha, -big, big)
    mid = f32(0.5) * (u0 + u1)
    # One table cell along u: 2 / (N_u - 1) light radii inside the disk, K sigma
    # times that in the tail; never below float32 resolution at the midpoint.
    cell = (f32(2.0 / (values.shape[2] - 1)) * np.maximum(f32(1), tail)
            + np.abs(mid) * f32(2.0**-20))
    short = np.abs(u1 - u0) < cell
    u0 = np.where(short, mid - f32(0.5) * cell, u0)
    u1 = np.where(short, mid + f32(0.5) * cell, u1)

    x_h = table_axis(np.clip(np.asarray(h, f32) / alpha, -big, big), tail)
    s = sigma / (f32(1) + sigma)
    t0 = table_lookup(values, x_h, np.sign(u0) * table_axis(u0, tail), s)
    t1 = table_lookup(values, x_h, np.sign(u1) * table_axis(u1, tail), s)
    frac = (f32(1) + tail) * (t1 - t0) / ((f32(1) + sigma * sigma) * (u1 - u0))
    return np.clip(frac, f32(0), f32(1))
