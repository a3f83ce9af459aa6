"""The strongest plain supersampler: the baseline every figure of Glint is judged by.

A supersampled pixel is the mean of point samples, each at its own position in the
pixel and its own time in the shutter.  The samples of one pixel are the 3-D Halton
points in bases 2, 3 and 5 (x, y, shutter fraction), one per pass, under a toroidal
shift that differs from pixel to pixel (a Cranley-Patterson rotation, from an integer
hash of the pixel).  Within a pixel they are low-discrepancy in position, in time and
jointly; across pixels they are decorrelated, so that what is left of the error is
noise, not a pattern repeated in every pixel.  At 512 samples this has 512 distinct
positions and 512 distinct instants, where a regular 8 x 8 grid crossed with 8 times
(``render.frame.supersample_frames``, kept as the weaker second row) has 64 and 8.

The GPU takes a run of passes in one draw (``supersample_lib.glsl``, the twin of the
functions here, under the same names): each pixel loops over the run's Halton points,
adds its shift to each and sums the samples, so that a sample costs its own work and
not a draw's.  A run holds at most ``samples_per_draw`` passes, which keeps a pixel's
loops within llvmpipe's budget (``rdf.LOOP_BUDGET``).

A sample hits the light when its mirror reflection lies inside the light's cone at its
time: the test of the brute-force reference (``reference._light_hits``), so that the
supersampler converges to it.
"""

from __future__ import annotations

import numpy as np

from . import environment, rdf
from .geometry import (
    Camera,
    Light,
    in_extent,
    light_cone,
    normalize,
    pixel_centres,
    pixel_ray,
    reflect_dir,
)
from .optics import facet_fresnel
from .waves import Waves, fold_phases, surface_normal

HALTON_BASES = (2, 3, 5)  # x, y within the pixel; the shutter fraction
HASH_SCALE = 2.0 ** -24  # a hash word's top 24 bits as a float in [0, 1), exact in float32
DRAW_SAMPLES = 256  # the passes one draw takes at most: a draw's own cost spread thin


def samples_per_draw(wave_count: int) -> int:
    """The passes one draw of the supersampler takes: ``DRAW_SAMPLES``, or fewer where
    a pixel's loops over them and their waves would pass ``rdf.LOOP_BUDGET``."""
    return max(1, min(DRAW_SAMPLES, rdf.LOOP_BUDGET // (int(wave_count) + 2)))


def radical_inverse(index: int, base: int) -> float:
    """The van der Corput radical inverse of ``index`` >= 0 in ``base``: its digits
    mirrored about the radix point (the Halton sequence's coordinate)."""
    if index < 0 or base < 2:
        raise ValueError(f"radical_inverse needs index >= 0 and base >= 2, got {index}, {base}")
    inverse, scale = 0.0, 1.0 / base
    while index:
        index, digit = divmod(index, base)
        inverse += digit * scale
        scale /= base
    return inverse


def pass_point(index: int) -> np.ndarray:
    """The Halton point (x, y, s) of pass ``index`` (float32, as the GPU's uniform)."""
    return np.array([radical_inverse(index, b) for b in HALTON_BASES], np.float32)


def pcg3d(v: np.ndarray) -> np.ndarray:
    """Jarzynski and Olano's pcg3d hash (JCGT 9(3), 2020) of uint32 triples (..., 3):
    one LCG step, two rounds of mixing the three words, a xorshift between them."""
    v = np.asarray(v, np.uint32) * np.uint32(1664525) + np.uint32(1013904223)
    x, y, z = v[..., 0].copy(), v[..., 1].copy(), v[..., 2].copy()
    for shift in (True, False):
        x += y * z
        y += z * x
        z += x * y
        if shift:
            x ^= x >> np.uint32(16)
            y ^= y >> np.uint32(16)
            z ^= z >> np.uint32(16)
    return np.stack([x, y, z], -1)


def pixel_shift(ix, iy) -> np.ndarray:
    """Each pixel's toroidal shift (..., 3) in [0, 1), float32, from the integer pixel
    (ix, iy), row 0 at the bottom: the same shift in every pass and every frame, as a
    renderer's fixed seed."""
    ix, iy = np.broadcast_arrays(np.asarray(ix, np.uint32), np.asarray(iy, np.uint32))
    words = pcg3d(np.stack([ix, iy, np.zeros_like(ix)], -1))
    return (words >> np.uint32(8)).astype(np.float32) * np.float32(HASH_SCALE)


def jittered_sample(point, shift) -> np.ndarray:
    """A pixel's sample of a pass: the pass's point shifted by the pixel's, modulo 1
    (float32, as the GLSL's fract)."""
    u = np.asarray(point, np.float32) + np.asarray(shift, np.float32)
    return u - np.floor(u)


def light_hit(r, l_dir, alpha):
    """Whether unit reflections r reach a light of unit direction ``l_dir`` and angular
    radius ``alpha``: within a right angle the sines are compared, exact to rounding for
    a cone of 1e-3 rad, where a cosine would lose half its digits (the reference's test,
    ``reference._light_hits``); a wider cone compares cosines."""
    cos_t = np.sum(r * l_dir, -1)
    perp = r - cos_t[..., None] * l_dir
    sin_a = np.sin(np.minimum(alpha, 0.5 * np.pi))
    narrow = (cos_t > 0.0) & (np.sum(perp * perp, -1) <= sin_a * sin_a)
    return np.where(alpha < 0.5 * np.pi, narrow, cos_t >= np.cos(alpha)) & (r[..., 2] > 0.0)


def jittered_coverage(waves: Waves, camera: Camera, light: Light, t0: float, t1: float,
                      index: int, env=None, water_color=(0.0, 0.0, 0.0),
                      extent=None) -> dict:
    """One pass of the supersampler: every pixel point-sampled at its own sample of pass
    ``index`` (``jittered_sample``), its time t0 + (t1 - t0) s.  The passes of a pixel
    average to its coverage (0 or 1 each); ``fresnel`` is the sample's facet's factor,
    and with a prefiltered World ``env`` and ``water`` are the mirror's lookups; a sample
    off the ocean's rectangle ``extent`` misses it, as one above the horizon does."""
    px, py = pixel_centres(camera)
    u = jittered_sample(pass_point(index), pixel_shift(np.floor(px), np.floor(py)))
    zero = np.zeros((*px.shape, 3))
    ray = pixel_ray(camera, px + u[..., 0] - 0.5, py + u[..., 1] - 0.5, zero, zero)
    s = u[..., 2].astype(np.float64)
    origin = tuple(camera.position[:2])
    local = ray.hit[..., :2] - np.asarray(origin, np.float64)
    slopes = np.zeros((*px.shape, 2))
    if len(waves):
        t_rel = (s - 1.0) * (t1 - t0)  # from the shutter's end, where the phases fold
        phase = (local @ waves.k.T - waves.omega * t_rel[..., None]
                 + fold_phases(waves, origin, t1))
        slopes = (waves.amplitude * np.cos(phase)) @ waves.k
    incident = normalize(ray.direction)
    normal = surface_normal(slopes)
    r = reflect_dir(incident, normal)
    l_dir, alpha = light_cone(light, ray.hit, s)
    valid = ray.valid & in_extent(ray.hit, extent)
    hit = light_hit(r, l_dir, alpha) & valid
    fres = facet_fresnel(incident, normal)
    out = {"coverage": hit.astype(np.float64), "fresnel": np.where(valid, fres, 0.0),
           "alpha": valid.astype(np.float64)}
    out["glint"] = (out["coverage"] * out["fresnel"])[..., None] * np.asarray(
        light.radiance, np.float64)
    if env is not None:
        sky = environment.environment_segment(env, r, r, None, None, True, incident)
        water = environment.water_radiance(env, water_color, fres, l_dir, alpha,
                                           light.radiance)
        out["env"] = np.where(valid[..., None], sky, 0.0)
        out["water"] = np.where(valid[..., None], water, 0.0)
        out["combined"] = out["glint"] + out["env"] + out["water"]
    return out


def supersample(waves: Waves, camera: Camera, light: Light, t0: float, t1: float,
                samples: int, env=None, water_color=(0.0, 0.0, 0.0), extent=None) -> dict:
    """The mean of passes 0 .. ``samples`` - 1 (``jittered_coverage``)."""
    if samples < 1:
        raise ValueError(f"supersampling needs at least one sample, got {samples}")
    total = None
    for index in range(samples):
        out = jittered_coverage(waves, camera, light, t0, t1, index, env, water_color, extent)
        total = out if total is None else {k: total[k] + v for k, v in out.items()}
    return {k: v / samples for k, v in total.items()}
