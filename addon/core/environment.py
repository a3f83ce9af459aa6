"""The rest of the water: the sky reflected through the pixel's reflection distribution,
and the water body's own colour beneath it.

The World is a lat-long radiance map in Blender's equirectangular convention
(that of the Environment Texture and of a Cycles equirectangular panorama):
column u = (pi - atan2(y, x)) / 2 pi, row v = (pi/2 - asin z) / pi from the top.

**Prefiltered map.**  Level l has 2^-l of level 0's resolution (H_l rows, 2 H_l
columns) and holds the map convolved with a spherical Gaussian of standard
deviation sigma_l = pi / H_l radians (one of its own pixels).  Each level is
built from the one before: a separable blur, exact along each row (a wrapped
Gaussian in azimuth of width sigma / cos(elevation), through the FFT) and along
the meridians (rows continued across the poles, 180 degrees round), then a
2x2 box.  That is the classic separable approximation of a spherical blur; it
is within 2 % of a direct spherical convolution away from the poles (test).

**The lobe.**  A pixel's reflections over the shutter interval are the mean
reflection sweeping along its arc r_a -> r_b (the glint's linear motion), each
spread by the RDF covariance Sigma (the glint's, circular or elliptical).  The
environment sees their moment-matched Gaussian: mean at the arc's midpoint,
covariance Sigma + theta^2 / 12 along the arc (a box of length theta).  It is
filtered the way anisotropic texture filtering does it: the level is picked by
the lobe's minor width and up to ``MAX_TAPS`` taps spread along its major axis
supply the rest of its variance.  Lookups interpolate by hand, bilinearly and
between levels, exactly as the GLSL twin does with texelFetch.

**Water colour.**  A deep water body as a diffuse scatterer of albedo rho (the
ocean's ``water_color``) under the sky's and the light's irradiance on the
surface, seen through the transmitted part: (1 - F) rho (E_sky + E_light) / pi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arc import arc_from_endpoints, rotate_about
from .optics import reflection_fresnel
from .rdf import circular_variance, principal_axes

MAX_TAPS = 8     # taps along a lobe's major axis
MIN_HEIGHT = 2   # rows of the coarsest level


@dataclass(frozen=True)
class EnvMap:
    """A prefiltered environment.  ``atlas`` (sum of H_l, 2 H_0, 4) float32 holds level l
    in rows [offset(l), offset(l) + H_l) and columns [0, 2 H_l); the GPU uploads it as is."""

    atlas: np.ndarray
    levels: int
    irradiance: np.ndarray  # (3,) on a horizontal surface, from the upper hemisphere
    yaw: float = 0.0        # the map's turn about +Z relative to the directions looked up

    @property
    def height0(self) -> int:
        return self.atlas.shape[1] // 2

    @property
    def sigma0(self) -> float:
        return np.pi / self.height0

    def offset(self, level: int) -> int:
        return 2 * self.height0 - 2 * (self.height0 >> level)

    def level(self, level: int) -> np.ndarray:
        h = self.height0 >> level
        return self.atlas[self.offset(level):self.offset(level) + h, :2 * h, :3]

    @property
    def nbytes(self) -> int:
        return int(self.atlas.nbytes)


# -- the map -------------------------------------------------------------------------------

def env_uv(direction, yaw=0.0):
    """(u, v) of unit directions (..., 3) in Blender's equirectangular map, for directions
    turned by ``yaw`` about +Z (u may leave [0, 1]: lookups wrap it)."""
    x, y, z = direction[..., 0], direction[..., 1], direction[..., 2]
    u = (np.pi - np.arctan2(y, x) - yaw) / (2.0 * np.pi)
    v = (0.5 * np.pi - np.arcsin(np.clip(z, -1.0, 1.0))) / np.pi
    return u, v


def latlong_directions(height: int) -> np.ndarray:
    """Unit directions (height, 2 height, 3) of the pixel centres of a lat-long map."""
    v = (np.arange(height) + 0.5) / height
    u = (np.arange(2 * height) + 0.5) / (2 * height)
    elevation = 0.5 * np.pi - np.pi * v[:, None]
    azimuth = np.pi - 2.0 * np.pi * u[None, :]
    return np.stack(np.broadcast_arrays(np.cos(elevation) * np.cos(azimuth),
                                        np.cos(elevation) * np.sin(azimuth),
                                        np.sin(elevation)), axis=-1)


def row_elevations(height: int) -> np.ndarray:
    return 0.5 * np.pi - np.pi * (np.arange(height) + 0.5) / height


def blur_rows(image, sigma):
    """Each row convolved with a wrapped Gaussian in azimuth of width sigma / cos(elevation)."""
    height, width = image.shape[:2]
    cos_el = np.maximum(np.cos(row_elevations(height)), 1e-6)
    sigma_phi = sigma / cos_el                       # radians of azimuth, per row
    m = np.fft.rfftfreq(width, d=1.0 / width)        # whole cycles per turn
    gain = np.exp(-0.5 * (m[None, :] * sigma_phi[:, None]) ** 2)
    spectrum = np.fft.rfft(image, axis=1) * gain[..., None]
    return np.fft.irfft(spectrum, n=width, axis=1)


def blur_columns(image, sigma):
    """Each meridian convolved with a Gaussian of width sigma, continued across the poles."""
    height, width = image.shape[:2]
    s = sigma / (np.pi / height)  # in rows
    reach = min(int(np.ceil(4.0 * s)), height)
    if reach == 0:
        return image.copy()
    over = np.roll(image[::-1], width // 2, axis=1)  # the meridian beyond either pole
    padded = np.concatenate([over[height - reach:], image, over[:reach]], axis=0)
    offsets = np.arange(-reach, reach + 1)
    kernel = np.exp(-0.5 * (offsets / s) ** 2)
    kernel /= kernel.sum()
    out = np.zeros_like(image)
    for w, o in zip(kernel, offsets, strict=True):
        out += w * padded[reach + o:reach + o + height]
    return out


def spherical_blur(image, sigma):
    return blur_columns(blur_rows(image, sigma), sigma)


def horizontal_irradiance(latlong) -> np.ndarray:
    """E = integral of L max(z, 0) over directions, exact for a map constant per pixel."""
    height, width = latlong.shape[:2]
    edges = 0.5 * np.pi - np.pi * np.arange(height + 1) / height
    band = 0.5 * (np.sin(np.maximum(edges[:-1], 0.0)) ** 2
                  - np.sin(np.maximum(edges[1:], 0.0)) ** 2)   # integral of sin cos d(el)
    return (2.0 * np.pi / width) * np.einsum("h,hwc->c", band, latlong[..., :3])


def prefilter(latlong) -> EnvMap:
    """The prefiltered map of a (H, 2H, 3) lat-long radiance image, H a power of two >= 2."""
    latlong = np.asarray(latlong, np.float64)[..., :3]
    height = latlong.shape[0]
    if latlong.shape[1] != 2 * height or height < MIN_HEIGHT or height & (height - 1):
        raise ValueError(f"a lat-long map must be H x 2H with H a power of two >= {MIN_HEIGHT}, "
                         f"got {latlong.shape[0]} x {latlong.shape[1]}")
    if not np.all(np.isfinite(latlong)):
        raise ValueError("the environment map holds NaN or infinite values")
    levels = [np.maximum(latlong, 0.0)]
    while levels[-1].shape[0] > MIN_HEIGHT:
        prev = levels[-1]
        h = prev.shape[0]
        # sigma_l^2 = sigma_{l-1}^2 + blur^2 + box: the box adds 1/4 of a fine pixel^2
        pixel = np.pi / h
        blur = pixel * np.sqrt(4.0 - 1.0 - 0.25)
        smooth = spherical_blur(prev, blur)
        levels.append(0.25 * (smooth[0::2, 0::2] + smooth[1::2, 0::2]
                              + smooth[0::2, 1::2] + smooth[1::2, 1::2]))
    atlas = np.zeros((sum(lv.shape[0] for lv in levels), 2 * height, 4), np.float32)
    row = 0
    for lv in levels:
        atlas[row:row + lv.shape[0], :lv.shape[1], :3] = lv
        atlas[row:row + lv.shape[0], :lv.shape[1], 3] = 1.0
        row += lv.shape[0]
    return EnvMap(atlas, len(levels), horizontal_irradiance(latlong))


def constant(color) -> EnvMap:
    """A World of one colour: the smallest map, exact at every blur."""
    color = np.asarray(color, np.float64)[:3]
    return prefilter(np.broadcast_to(color, (MIN_HEIGHT, 2 * MIN_HEIGHT, 3)))


# -- lookups (the GLSL's env_lib mirrors these) -------------------------------------------

def env_fetch(env: EnvMap, level, u, v):
    """Bilinear lookup in one level (arrays of levels allowed): wraps in u, clamps in v."""
    level = np.asarray(level)
    h = (env.height0 >> level).astype(np.float32)
    w = 2.0 * h
    x = np.asarray(u, np.float32) * w - np.float32(0.5)
    y = np.clip(np.asarray(v, np.float32) * h - np.float32(0.5), 0.0, h - 1.0)
    x0 = np.floor(x)
    y0 = np.minimum(np.floor(y), h - 2.0)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    xi0 = np.mod(x0, w).astype(np.int64)
    xi1 = np.mod(x0 + 1.0, w).astype(np.int64)
    row = (2 * env.height0 - 2 * (env.height0 >> level)) + y0.astype(np.int64)
    a = env.atlas
    top = (1.0 - fx) * a[row, xi0, :3] + fx * a[row, xi1, :3]
    bottom = (1.0 - fx) * a[row + 1, xi0, :3] + fx * a[row + 1, xi1, :3]
    return (1.0 - fy) * top + fy * bottom


def env_level(env: EnvMap, sigma):
    """The fractional level whose blur is sigma (level 0 below its own blur)."""
    ratio = np.maximum(np.asarray(sigma, np.float64), 1e-30) / env.sigma0
    return np.clip(np.log2(np.maximum(ratio, 1.0)), 0.0, env.levels - 1.0)


def env_sample(env: EnvMap, direction, sigma):
    """Radiance around unit directions blurred by a spherical Gaussian of width sigma."""
    lf = env_level(env, sigma)
    l0 = np.floor(lf).astype(np.int64)
    l1 = np.minimum(l0 + 1, env.levels - 1)
    u, v = env_uv(direction, env.yaw)
    t = (lf - l0)[..., None]
    return (1.0 - t) * env_fetch(env, l0, u, v) + t * env_fetch(env, l1, u, v)


def lobe_taps(env: EnvMap, cov):
    """(tap count, level blur, tap spacing, major axis) for Gaussian lobes of covariance
    ``cov`` (..., 2, 2): the level's blur covers the minor width, the taps the rest."""
    lmax, lmin, e = principal_axes(cov)
    lmax = np.maximum(lmax, 0.0)
    spread = np.sqrt(np.maximum(lmax - lmin, 0.0))
    sigma_min = np.sqrt(lmin)
    n = np.clip(np.ceil(np.sqrt(3.0) * spread / np.maximum(sigma_min, env.sigma0)), 1, MAX_TAPS)
    sigma = np.clip(np.sqrt(3.0) * spread / n, sigma_min, np.sqrt(lmax))
    rest = np.maximum(lmax - sigma * sigma, 0.0)
    spacing = np.where(n > 1, np.sqrt(rest * 12.0 / np.maximum(n * n - 1.0, 1.0)), 0.0)
    return n, sigma, spacing, e


def env_lobe(env: EnvMap, mean, e1, e2, cov, incident=None):
    """Mean radiance of a Gaussian lobe around unit ``mean``, covariance ``cov`` in the
    tangent basis (e1, e2).  A tap below the horizon sees the sky mirrored in it.  With
    the view direction ``incident`` each tap is weighted by its own facet's Fresnel."""
    n, sigma, spacing, e = lobe_taps(env, cov)
    major = e[..., :1] * e1 + e[..., 1:] * e2
    total = np.zeros((*mean.shape[:-1], 3))
    for j in range(MAX_TAPS):
        x = (j - 0.5 * (n - 1.0)) * spacing
        d = np.cos(x)[..., None] * mean + np.sin(x)[..., None] * major
        d = d / np.linalg.norm(d, axis=-1, keepdims=True)
        weight = 1.0 if incident is None else reflection_fresnel(incident, d)[..., None]
        d = np.concatenate([d[..., :2], np.abs(d[..., 2:])], -1)
        total += np.where((j < n)[..., None], weight * env_sample(env, d, sigma), 0.0)
    return total / n[..., None]


def environment_segment(env: EnvMap, r_a, r_b, cov_a, cov_b, circular: bool, incident=None):
    """The environment over one shutter segment: the mean reflection sweeps r_a -> r_b,
    ``cov_a``/``cov_b`` give the RDF at its ends as callables of a tangent basis.  With
    ``incident``, Fresnel-weighted per tap (``env_lobe``)."""
    axis, theta = arc_from_endpoints(r_a, r_b)
    mid = rotate_about(r_a, axis, 0.5 * theta)
    along = np.cross(axis, mid)
    if cov_a is None:
        cov = np.zeros((*mid.shape[:-1], 2, 2))
    else:
        cov = 0.5 * (cov_a(along, axis) + cov_b(along, axis))
        if circular:
            cov = circular_variance(cov)[..., None, None] * np.eye(2)
    cov = cov.copy()
    cov[..., 0, 0] += theta * theta / 12.0
    return env_lobe(env, mid, along, axis, cov, incident)


def water_radiance(env: EnvMap, water_color, fresnel, light_direction, light_alpha,
                   light_radiance):
    """(1 - F) rho (E_sky + E_light) / pi: the body colour seen through the surface."""
    sin_a = np.sin(np.minimum(light_alpha, 0.5 * np.pi))
    e_light = (np.pi * sin_a * sin_a * np.maximum(light_direction[..., 2], 0.0))[..., None] \
        * np.asarray(light_radiance, np.float64)
    irradiance = np.asarray(env.irradiance, np.float64) + e_light
    return (1.0 - fresnel)[..., None] * np.asarray(water_color, np.float64) * irradiance / np.pi
