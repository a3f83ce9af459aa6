"""Brute-force reference: stratified sampling of pixel area x shutter interval.

Per sample: a ray through a jittered sub-pixel position, its exact hit on the
plane z = 0, the exact normal of *all* waves at a jittered time, the mirror
reflection, and an exact light test: a ray from outside a sphere hits it iff
it lies in the tangent cone of half-angle asin(R / d); a sun is a cone of half
its angular diameter.  A reflection that points below the horizon hits the sea,
not the light.

Sub-pixel glints make spatial samples dominate the variance (the temporal
integral at a fixed point is smooth), so samples are spent spatially: an
N x N grid of strata per pixel, each stratum with its own jittered time from M
time strata (a Latin-hypercube pairing).  Only pixels that a conservative
coarse pass cannot rule out are sampled.  ``replicas`` independent runs give
the reference's own noise: the standard error of their mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Camera, Light, light_cone, normalize, pixel_centres, pixel_rays, reflect_dir
from .waves import Waves, fold_phases, surface_normal


@dataclass
class Reference:
    coverage: np.ndarray   # (H, W) mean over replicas
    stderr: np.ndarray     # (H, W) standard error of that mean
    sampled: np.ndarray    # (H, W) bool: pixels sampled in full (the pilot found light)
    samples_per_pixel: int

    @property
    def noise(self) -> float:
        """Relative L2 noise of the whole image: ||stderr|| / ||coverage||."""
        norm = np.linalg.norm(self.coverage)
        return float(np.linalg.norm(self.stderr) / norm) if norm > 0 else 0.0


def _angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def _pixel_slopes(waves, local, t_local, phase0):
    if not len(waves):
        return np.zeros(local.shape)
    phase = local @ waves.k.T - waves.omega * np.asarray(t_local)[..., None] + phase0
    return (waves.amplitude * np.cos(phase)) @ waves.k


def candidate_pixels(waves: Waves, camera: Camera, light: Light, t0, t1, margin=1e-4):
    """Pixels whose reflection might reach the light at some sample: a conservative test.

    Across a pixel the hit point stays inside the quadrilateral of its corner
    hits (the pixel's image on the plane), within ``ext`` of the centre hit, and
    the view ray within the largest corner angle.  Wave i's slope changes by at
    most a|k| min(2, |k| ext + w dt) from its value at the centre and mid-time;
    an angle between normals is at most the slope change, and the reflection
    turns twice as much.  The light's direction moves with the light over the
    interval and, for a sphere, with the point across the pixel.
    """
    rays = pixel_rays(camera)
    origin = camera.position[:2]
    t_mid = 0.5 * (t0 + t1)
    phase0 = fold_phases(waves, origin, t_mid)
    incident = normalize(rays.direction)
    centre_r = reflect_dir(incident, surface_normal(
        _pixel_slopes(waves, rays.hit[..., :2] - origin, 0.0, phase0)))
    px, py = pixel_centres(camera)
    ext = np.zeros(px.shape)
    view_turn = np.zeros(px.shape)
    corners_valid = rays.valid.copy()
    for dx in (-0.5, 0.5):
        for dy in (-0.5, 0.5):
            corner = pixel_rays(camera, px + dx, py + dy)
            corners_valid &= corner.valid
            ext = np.maximum(ext, np.linalg.norm(corner.hit - rays.hit, axis=-1))
            view_turn = np.maximum(view_turn, _angle(incident, normalize(corner.direction)))
    kn = waves.wavenumber
    change = np.minimum(2.0, kn * ext[..., None] + waves.omega * 0.5 * (t1 - t0))
    tilt = 2.0 * np.sum(waves.amplitude * kn * change, axis=-1)
    l0, a0 = light_cone(light, rays.hit, 0.0)
    l1, a1 = light_cone(light, rays.hit, 1.0)
    lm, _ = light_cone(light, rays.hit, 0.5)
    light_turn = 0.5 * _angle(l0, l1)
    if light.kind == "POINT":
        centre = 0.5 * (np.asarray(light.at(0.0)) + np.asarray(light.at(1.0)))
        dist = np.maximum(np.linalg.norm(centre - rays.hit, axis=-1) - light.size, 1e-9)
        light_turn = light_turn + np.arctan(ext / dist)
    reach = tilt + view_turn + light_turn + np.maximum(a0, a1) + margin
    near = _angle(centre_r, lm) <= reach
    # A pixel that straddles the horizon has no bounded footprint: keep it.
    return rays.valid & (near | ~corners_valid)


def _jittered_samples(camera, ix, iy, spatial, temporal, rng, budget, n_waves):
    """Chunks of the listed pixels' stratified samples: (chunk slice, rays (P, S), shutter
    fractions s (P, S)).  Each pixel gets a spatial x spatial grid of jittered strata; each
    stratum a jittered time from one of ``temporal`` time strata, the strata shuffled
    across the pixel (a Latin-hypercube pairing)."""
    n_sub = spatial * spatial
    grid = np.arange(spatial) / spatial
    gx, gy = (g.reshape(-1) for g in np.meshgrid(grid, grid, indexing="xy"))
    per_chunk = max(1, budget // max(1, n_sub * max(n_waves, 1)))
    for lo in range(0, len(ix), per_chunk):
        cx, cy = ix[lo:lo + per_chunk], iy[lo:lo + per_chunk]
        jx = gx + rng.random((len(cx), n_sub)) / spatial
        jy = gy + rng.random((len(cx), n_sub)) / spatial
        strata = np.argsort(rng.random((len(cx), n_sub)), axis=1) % temporal
        s = (strata + rng.random((len(cx), n_sub))) / temporal
        yield slice(lo, lo + per_chunk), pixel_rays(camera, cx[:, None] + jx, cy[:, None] + jy), s


def _sample_pixels(waves, camera, light, t0, t1, ix, iy, spatial, temporal, rng, phase0,
                   budget):
    """Mean hit rate of each listed pixel over spatial^2 stratified samples."""
    origin = camera.position[:2]
    out = np.zeros(len(ix))
    for part, rays, s in _jittered_samples(camera, ix, iy, spatial, temporal, rng, budget,
                                           len(waves)):
        slopes = _pixel_slopes(waves, rays.hit[..., :2] - origin, (t1 - t0) * s - (t1 - t0),
                               phase0)
        r = reflect_dir(normalize(rays.direction), surface_normal(slopes))
        direction, alpha = light_cone(light, rays.hit, s)
        hit = (_angle(r, direction) <= alpha) & (r[..., 2] > 0) & rays.valid
        out[part] = hit.mean(axis=1)
    return out


def reference(waves: Waves, camera: Camera, light: Light, t0: float, t1: float,
              spatial=48, temporal=8, replicas=4, pilot=16, seed=0,
              budget=3_000_000, prune=True) -> Reference:
    """Stratified reference coverage of a frame.

    A pilot pass of ``pilot``^2 samples runs on every candidate pixel; pixels
    where it hits anything get ``replicas`` independent runs of ``spatial``^2
    samples (``temporal`` time strata), and their mean replaces the pilot's, so
    the decision never biases the estimate it feeds.  A pixel whose pilot found
    nothing keeps 0: its coverage is below 3 / pilot^2 with 95 % confidence.
    ``prune=False`` skips the conservative pass and pilots every pixel.
    """
    rng = np.random.default_rng(seed)
    keep = (candidate_pixels(waves, camera, light, t0, t1) if prune
            else pixel_rays(camera).valid)
    phase0 = fold_phases(waves, camera.position[:2], t1)
    iy, ix = np.nonzero(keep)
    coverage = np.zeros((camera.height, camera.width))
    stderr = np.zeros_like(coverage)
    first = _sample_pixels(waves, camera, light, t0, t1, ix, iy, pilot, temporal, rng, phase0,
                           budget)
    lit = first > 0
    ix, iy = ix[lit], iy[lit]
    runs = np.stack([_sample_pixels(waves, camera, light, t0, t1, ix, iy, spatial, temporal,
                                    rng, phase0, budget) for _ in range(replicas)])
    coverage[iy, ix] = runs.mean(axis=0)
    if replicas > 1:
        stderr[iy, ix] = runs.std(axis=0, ddof=1) / np.sqrt(replicas)
    refined = np.zeros_like(keep)
    refined[iy, ix] = True
    return Reference(coverage, stderr, refined, spatial * spatial * replicas)


def relative_l2(image, ref) -> float:
    """||image - ref|| / ||ref|| over the whole frame."""
    norm = np.linalg.norm(ref)
    return float(np.linalg.norm(np.asarray(image) - ref) / norm) if norm > 0 else float(
        np.linalg.norm(image))


def environment_reference(waves: Waves, camera: Camera, t0: float, t1: float, env,
                          spatial=16, seed=0, fresnel=True, budget=3_000_000) -> np.ndarray:
    """Brute-force environment pass (H, W, 3): the mean over spatial^2 stratified sub-pixel
    samples, each at a jittered time of its own stratum, of Fresnel x the map's level 0
    in the exact mirror direction (folded above the horizon, as the method does).

    The Fresnel factor is that of the reflection's half vector, as in the method: a facet
    facing away from the viewer (hidden in reality, seen by the plane model) counts as
    the facet that makes the same reflection."""
    from .environment import env_sample, reflection_fresnel
    rng = np.random.default_rng(seed)
    origin = camera.position[:2]
    phase0 = fold_phases(waves, origin, t1)
    iy, ix = (a.reshape(-1) for a in np.meshgrid(np.arange(camera.height),
                                                  np.arange(camera.width), indexing="ij"))
    out = np.zeros((len(ix), 3))
    # as many time strata as spatial ones: every sample its own time stratum
    for part, rays, s in _jittered_samples(camera, ix, iy, spatial, spatial * spatial, rng,
                                           budget, len(waves)):
        normal = surface_normal(_pixel_slopes(waves, rays.hit[..., :2] - origin,
                                              (t1 - t0) * (s - 1.0), phase0))
        incident = normalize(rays.direction)
        r = reflect_dir(incident, normal)
        weight = reflection_fresnel(incident, r)[..., None] if fresnel else 1.0
        r = np.concatenate([r[..., :2], np.abs(r[..., 2:])], -1)
        radiance = weight * env_sample(env, r, 0.0)
        out[part] = np.where(rays.valid[..., None], radiance, 0.0).mean(axis=1)
    return out.reshape(camera.height, camera.width, 3)
