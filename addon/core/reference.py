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
time strata, every run of M strata taking each time stratum once.  Only pixels
that a conservative coarse pass cannot rule out are sampled, and a pilot pass
only decides how many samples each gets (never what it estimates: see
:func:`reference`).
``replicas`` independent runs give the reference's own noise: the standard
error of their mean.

Speed.  The waves are summed about each pixel's centre, where the phases fit
float32 (numpy's float32 cosine runs 20x faster than its float64 one here),
and so is the geometry of every pixel whose rays all meet the sea (its hits
as offsets from the centre's, in float32), component by component: 5-8 million
samples a second with 12-32 waves on this machine's one core (the lit pixels of
the benchmark's scenes at 320x180), 1.3-1.6x the float64 geometry before and
over 3x the plain float64 version, which a test evaluates on the same samples
and which decides the same hits.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import permutations

import numpy as np

from .geometry import (
    Camera,
    Light,
    light_cone,
    normalize,
    pixel_centres,
    pixel_rays,
    plane_hit,
    ray_frame,
    reflect_dir,
)
from .waves import TWO_PI, Waves, fold_phases, surface_normal


@dataclass
class Reference:
    coverage: np.ndarray   # (H, W) mean over replicas
    stderr: np.ndarray     # (H, W) standard error of that mean
    sampled: np.ndarray    # (H, W) bool: pixels sampled in full (the pilot saw light)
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


def _corners(camera, px, py):
    """The rays through the four corners of the pixels centred at (px, py)."""
    return [pixel_rays(camera, px + dx, py + dy) for dx in (-0.5, 0.5) for dy in (-0.5, 0.5)]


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
    for corner in _corners(camera, px, py):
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


@lru_cache(maxsize=8)
def _permutation_table(m):
    """Every permutation of range(m), (m!, m) float32: drawing a row index is 8x faster
    than numpy's ``permuted`` for the short blocks the samplers use."""
    return np.array(list(permutations(range(m))), dtype=np.float32)


def _block_permutations(rng, count, length, m):
    """(count, length) float32: each row's consecutive blocks of ``m`` entries an
    independent uniform permutation of 0..m-1 (the last block cut short)."""
    blocks = -(-length // m)
    if m <= 8:
        table = _permutation_table(m)
        out = table[rng.integers(0, len(table), (count, blocks))]
    else:
        out = np.argsort(rng.random((count, blocks, m), dtype=np.float32), axis=-1)
    return out.reshape(count, -1)[:, :length].astype(np.float32, copy=False)


def _jitter(count, spatial, temporal, rng, budget, n_waves):
    """Chunks of the listed pixels' stratified samples: (rows, cols, sub-pixel offsets u, v
    in [0, 1) and shutter fractions s, each (P, S) float32).  Each pixel gets a spatial x
    spatial grid of jittered strata, and each stratum a jittered time in one of
    ``temporal`` time strata: every run of ``temporal`` strata (row-major, so mostly
    neighbours along a row) takes the time strata in a random order of its own.

    Every sample is uniform in its stratum, so the mean is unbiased.  The runs give
    every patch of neighbours the whole shutter, which a shuffle across the pixel
    (the Latin-hypercube pairing this replaced) did not: on the lit pixels of the
    benchmark's scenes at 48^2 strata, the variance fell 5x on the calm sea, 2.2x
    under the moving light, 1.2x on the grazing sun and 1.04x on the open sea, whose
    sub-stratum glints leave it at plain Monte Carlo's rate.  A fixed pattern (time
    stratum (x + 3y) mod 8, one random shift a pixel) did as well on the smooth scenes
    but cost the open sea 1.1x, and finer ones ((x + 7y) mod 32) 1.8x: a periodic
    pattern beats with the waves'.
    float32 places a sample to 6e-8 of a pixel and of the shutter.

    Chunks hold about ``budget`` sample-waves: several whole pixels, or equal pieces of
    one pixel's strata (whole runs each), so that a chunk's (N, S) phases stay in the
    cache: on the open sea's lit pixels, one BLAS thread, 262,144 sample-waves sampled
    8.9 / 8.3 / 7.5 M samples/s at 220 / 110 / 18 strata, against 8.2 / 7.6 / 6.5 for
    1,000,000 and 3.3 for whole pixels of 220^2.  (rows, cols) name the chunk's pixels
    and strata; a pixel's estimate is its chunks' sum over spatial^2."""
    f32 = np.float32
    n_sub = spatial * spatial
    grid = (np.arange(spatial) / spatial).astype(f32)
    gx, gy = (g.reshape(-1) for g in np.meshgrid(grid, grid, indexing="xy"))
    per_chunk = max(1, budget // max(1, n_sub * max(n_waves, 1)))
    pieces = 1 if per_chunk > 1 else -(-n_sub * max(n_waves, 1) // budget)
    piece = -(-n_sub // pieces // temporal) * temporal  # equal pieces, whole runs
    for lo in range(0, count, per_chunk):
        n = min(per_chunk, count - lo)
        for c0 in range(0, n_sub, piece):
            cols = slice(c0, min(c0 + piece, n_sub))
            m = cols.stop - c0
            u = gx[cols] + rng.random((n, m), dtype=f32) / f32(spatial)
            v = gy[cols] + rng.random((n, m), dtype=f32) / f32(spatial)
            s = _block_permutations(rng, n, m, temporal)
            s += rng.random((n, m), dtype=f32)
            s /= f32(temporal)
            yield slice(lo, lo + n), cols, u, v, s


def _jittered_samples(camera, ix, iy, spatial, temporal, rng, budget, n_waves):
    """As :func:`_jitter`, with the samples' rays (P, S) in place of their offsets."""
    for rows, cols, u, v, s in _jitter(len(ix), spatial, temporal, rng, budget, n_waves):
        yield rows, cols, pixel_rays(camera, ix[rows, None] + u, iy[rows, None] + v), s


def _light_hits(light, r, hit, s, valid):
    """Which samples' reflections r reach the light, component by component: r and hit are
    (x, y, z) tuples of (P, S) arrays (hit on z = 0), s their shutter fractions."""
    p0 = np.asarray(light.position, np.float64)
    step = np.zeros(3) if light.position_end is None else np.asarray(light.position_end) - p0
    if light.kind == "SUN":
        if light.moves:
            axis = [p0[i] + step[i] * s for i in range(3)]
            norm = np.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
            axis = [a / norm for a in axis]
        else:
            axis = [float(a) for a in p0 / np.linalg.norm(p0)]  # float32 r stays float32
        sin_a = np.sin(min(0.5 * light.size, 0.5 * np.pi))
    else:
        delta = [p0[i] + step[i] * s - (hit[i] if i < 2 else 0.0) for i in range(3)]
        dist = np.sqrt(delta[0] ** 2 + delta[1] ** 2 + delta[2] ** 2)
        axis = [a / np.maximum(dist, 1e-300) for a in delta]
        sin_a = light.size / np.maximum(dist, 1e-300)  # sin of the tangent cone's half-angle
    # angle(r, axis) <= alpha without an arctangent: below a right angle, compare sines
    # (|r - (r.axis) axis| is the sine, exact to rounding even for a 1e-3 rad cone, where
    # a cosine would lose half its digits); inside a sphere (sin_a >= 1) every r hits.
    cos_t = r[0] * axis[0] + r[1] * axis[1] + r[2] * axis[2]
    sin2_t = sum((r[i] - cos_t * axis[i]) ** 2 for i in range(3))
    inside = (cos_t > 0) & (sin2_t <= sin_a ** 2) | (sin_a >= 1.0)
    if light.kind == "SUN" and light.size >= np.pi:  # a hemisphere or wider
        inside = cos_t >= np.cos(0.5 * light.size)
    return inside & (r[2] > 0) & valid


def _mirror(d, sx, sy):
    """The mirror reflection (x, y, z) of directions d = (x, y, z) (unnormalised) about
    the normals of slopes (sx, sy): ``reflect_dir(normalize(d), surface_normal(...))``."""
    inv = 1.0 / np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    i = [c * inv for c in d]
    scale = 2.0 * (i[2] - i[0] * sx - i[1] * sy) / (1.0 + sx * sx + sy * sy)
    return i[0] + scale * sx, i[1] + scale * sy, i[2] - scale


# Each pixel's phases are taken about its centre's hit.  Where they all stay within
# this many radians of the centre's (across the footprint and the shutter), float32
# holds them to 1.5e-5 rad and the offsets are multiplied out in float32; elsewhere in
# float64 and reduced modulo 2 pi first.  The cosines are float32 (20x faster here).
LOCAL_PHASE = 256.0


@dataclass
class _Pixels:
    """Listed pixels and what sampling them needs: their rays' frame (:func:`ray_frame`
    at the centre, six (P, 3) arrays), the origin of their phases (the centre's hit, or
    the camera's foot where the centre misses the sea), the phases there (P, N), and
    whether every phase across the pixel and the shutter stays within ``LOCAL_PHASE``."""

    ix: np.ndarray
    iy: np.ndarray
    frame: tuple
    origin: np.ndarray
    base: np.ndarray
    local: np.ndarray

    def take(self, index) -> _Pixels:
        return _Pixels(self.ix[index], self.iy[index], tuple(a[index] for a in self.frame),
                       self.origin[index], self.base[index], self.local[index])


def _pixels(waves, camera, ix, iy, t0, t1, phase0) -> _Pixels:
    frame = ray_frame(camera, ix + 0.5, iy + 0.5)
    tau, valid = plane_hit(frame[0], frame[1])
    foot = camera.position[:2]
    origin = np.where(valid[:, None], (frame[0] + tau[:, None] * frame[1])[:, :2], foot)
    base = np.mod(phase0 + (origin - foot) @ waves.k.T, TWO_PI)
    ext = np.where(valid, 0.0, np.inf)
    for corner in _corners(camera, ix + 0.5, iy + 0.5):
        reach = np.linalg.norm(corner.hit[:, :2] - origin, axis=-1)
        ext = np.where(corner.valid, np.maximum(ext, reach), np.inf)
    k_max = waves.wavenumber.max() if len(waves) else 0.0
    w_max = waves.omega.max() if len(waves) else 0.0
    local = k_max * ext + w_max * (t1 - t0) <= LOCAL_PHASE
    order = np.argsort(~local, kind="stable")  # float32 ones first: chunks of one kind
    return _Pixels(ix, iy, frame, origin, base, local).take(order)


def _sample_rays(near0, d0, o_x, o_y, d_x, d_y, u, v, dtype):
    """The samples' view directions (x, y, z), near points' heights and validity (the ray
    meets the sea), from the pixels' ray frames and the offsets u, v, in ``dtype``."""
    def col(a, i):
        return a[:, i:i + 1].astype(dtype, copy=False)

    d = [col(d0, i) + u * col(d_x, i) + v * col(d_y, i) for i in range(3)]
    near_z = col(near0, 2) + u * col(o_x, 2) + v * col(o_y, 2)
    return d, near_z, (d[2] < 0) & (near_z > 0)


def _centre_offsets(near0, d0, o_x, o_y, d_x, d_y, u, v):
    """Samples (u, v: offsets from the centre, in pixels) of pixels whose every ray meets
    the sea: their directions (x, y, z), validity, and hits' offsets (x, y) from the centre
    ray's hit, in float32.  Taken about the centre (the plane parameter as tau0 plus a
    difference formed without cancelling two large numbers), float32 holds the offsets to
    rounding of their own size, the pixel's; the hits themselves, hundreds of metres out,
    would lose the millimetres that the short waves' phases need."""
    f32 = np.float32

    def col(a, i):
        return a[:, i:i + 1].astype(f32)

    d, _near_z, valid = _sample_rays(near0, d0, o_x, o_y, d_x, d_y, u, v, f32)
    # tau - tau0 = (u A + v B) / (d_z d0_z) for tau = -near_z / d_z
    a = (near0[:, 2:3] * d_x[:, 2:3] - o_x[:, 2:3] * d0[:, 2:3]).astype(f32)
    b = (near0[:, 2:3] * d_y[:, 2:3] - o_y[:, 2:3] * d0[:, 2:3]).astype(f32)
    dtau = (u * a + v * b) / (np.where(valid, d[2], f32(-1.0)) * col(d0, 2))
    tau = (-near0[:, 2:3] / d0[:, 2:3]).astype(f32) + dtau
    off = [u * col(o_x, i) + v * col(o_y, i) + dtau * col(d0, i)
           + tau * (u * col(d_x, i) + v * col(d_y, i)) for i in range(2)]
    return d, valid, off


def _absolute_hits(near0, d0, o_x, o_y, d_x, d_y, u, v):
    """The samples' directions, validity and hits (x, y) on the plane, in float64."""
    d, near_z, valid = _sample_rays(near0, d0, o_x, o_y, d_x, d_y, u, v, np.float64)
    tau = np.where(valid, -near_z / np.where(valid, d[2], -1.0), 0.0)
    hit = [near0[:, i:i + 1] + u * o_x[:, i:i + 1] + v * o_y[:, i:i + 1] + tau * d[i]
           for i in range(2)]
    return d, valid, hit


def _sample_pixels(waves, light, t0, t1, pixels: _Pixels, spatial, temporal, rng, budget):
    """Mean hit rate of each pixel over spatial^2 stratified samples.  The per-sample
    geometry runs component by component on (P, S) arrays, which numpy streams far
    faster than (P, S, 3) ones."""
    frame, origin, base, local = pixels.frame, pixels.origin, pixels.base, pixels.local
    # (N, 3) wave rows times (3, samples) offset columns, and the slope sums over
    # contiguous rows: 1.16x faster than the (samples, 3) @ (3, N) orientation on one
    # BLAS thread, 2.6x on two.
    kt = np.concatenate([waves.k, -waves.omega[:, None]], axis=1)
    kt32, base32 = kt.astype(np.float32), base.T.astype(np.float32)[:, :, None]
    kt_cycles, base_cycles = kt / TWO_PI, (base / TWO_PI).T[:, :, None]
    akt = (waves.amplitude[:, None] * waves.k).T.astype(np.float32)
    out = np.zeros(len(local))
    for part, _cols, u, v, s in _jitter(len(local), spatial, temporal, rng, budget,
                                        len(waves)):
        u, v = u - 0.5, v - 0.5
        chunk = [a[part] for a in frame]
        if local[part].all():
            d, valid, off = _centre_offsets(*chunk, u, v)
            offset = np.stack([off[0], off[1], ((t1 - t0) * (s - 1.0)).astype(np.float32)])
            phase = (kt32 @ offset.reshape(3, -1)).reshape(-1, *s.shape)
            phase += base32[:, part]
            hit = None if light.kind == "SUN" else [origin[part, i:i + 1] + off[i]
                                                    for i in range(2)]
        else:  # in float64 about the origin, the cycles reduced to [-1/2, 1/2]
            d, valid, hit = _absolute_hits(*chunk, u, v)
            offset = np.stack([hit[0] - origin[part, :1], hit[1] - origin[part, 1:],
                               (t1 - t0) * (s - 1.0)])
            cycles = (kt_cycles @ offset.reshape(3, -1)).reshape(-1, *s.shape)
            cycles += base_cycles[:, part]
            cycles -= np.rint(cycles)
            phase = cycles.astype(np.float32)
            phase *= np.float32(TWO_PI)
        slopes = (akt @ np.cos(phase, out=phase).reshape(len(waves), s.size)).reshape(
            2, *s.shape)
        r = _mirror(d, slopes[0], slopes[1])
        out[part] += _light_hits(light, r, hit, s, valid).sum(axis=1)
    return out / (spatial * spatial)


def _dilate(mask, reach):
    """Pixels within ``reach`` pixels (a square) of a True pixel of the (H, W) mask."""
    padded = np.pad(mask, reach)
    out = np.zeros_like(mask)
    for dy in range(2 * reach + 1):
        for dx in range(2 * reach + 1):
            out |= padded[dy:dy + mask.shape[0], dx:dx + mask.shape[1]]
    return out


def reference(waves: Waves, camera: Camera, light: Light, t0: float, t1: float,
              spatial=48, temporal=8, replicas=4, pilot=16, near=None, floor=None,
              reach=2, seed=0, budget=262_144, prune=True) -> Reference:
    """Stratified reference coverage of a frame, unbiased in every pixel.

    A pilot pass of ``pilot``^2 samples on every candidate pixel only decides how
    many samples the pixel gets next: ``replicas`` independent runs of ``spatial``^2
    samples (``temporal`` time strata) where the pilot saw light, of ``near``^2
    within ``reach`` pixels of such a pixel, of ``floor``^2 elsewhere.  The estimate
    uses those runs alone, never the pilot's samples, so whatever the pilot saw it
    is unbiased; a pilot that misses a faint pixel only spends fewer samples on it.
    (Setting such pixels to 0 instead, as this did before, lost a fifth of the open
    sea's light: a pixel lit 0.5 % of the time escapes 16^2 pilot samples one time
    in four, and the glitter path is made of such pixels.)

    The tiers follow where the light is.  On the benchmark's scenes at 320x180 the
    pixels the pilot saw dark hold 2-17 % of the light, and 99 % of that lies within
    2 pixels of one it saw lit: the glitter path's faint fringe (1,855 of the open
    sea's 35,700 dark candidates).  The optimal split gives each tier samples in
    proportion to the square root of its light over its pixel count, which there
    asked for about a half and a twelfth of the lit pixels' strata: the defaults.
    ``floor=0`` keeps the old, biased rule (no samples for pixels the pilot saw
    dark), for comparison.  ``prune=False`` skips the conservative pass and pilots
    every pixel.
    """
    near = max(1, spatial // 2) if near is None else near
    floor = max(1, spatial // 12) if floor is None else floor
    rng = np.random.default_rng(seed)
    keep = (candidate_pixels(waves, camera, light, t0, t1) if prune
            else pixel_rays(camera).valid)
    phase0 = fold_phases(waves, camera.position[:2], t1)
    iy, ix = np.nonzero(keep)
    pixels = _pixels(waves, camera, ix, iy, t0, t1, phase0)
    coverage = np.zeros((camera.height, camera.width))
    stderr = np.zeros_like(coverage)
    lit = _sample_pixels(waves, light, t0, t1, pixels, pilot, temporal, rng, budget) > 0
    seen = np.zeros_like(keep)
    seen[pixels.iy[lit], pixels.ix[lit]] = True
    fringe = _dilate(seen, reach)[pixels.iy, pixels.ix] & ~lit
    tiers = ((lit, spatial), (fringe, near if floor else 0), (~lit & ~fringe, floor))
    for group, strata in tiers:
        if strata < 1 or not group.any():
            continue
        part = pixels.take(group)
        runs = np.stack([_sample_pixels(waves, light, t0, t1, part, strata,
                                        min(temporal, strata * strata), rng, budget)
                         for _ in range(replicas)])
        coverage[part.iy, part.ix] = runs.mean(axis=0)
        if replicas > 1:
            stderr[part.iy, part.ix] = runs.std(axis=0, ddof=1) / np.sqrt(replicas)
    return Reference(coverage, stderr, seen, spatial * spatial * replicas)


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
    for part, _cols, rays, s in _jittered_samples(camera, ix, iy, spatial, spatial * spatial,
                                                  rng, budget, len(waves)):
        normal = surface_normal(_pixel_slopes(waves, rays.hit[..., :2] - origin,
                                              (t1 - t0) * (s - 1.0), phase0))
        incident = normalize(rays.direction)
        r = reflect_dir(incident, normal)
        weight = reflection_fresnel(incident, r)[..., None] if fresnel else 1.0
        r = np.concatenate([r[..., :2], np.abs(r[..., 2:])], -1)
        radiance = weight * env_sample(env, r, 0.0)
        out[part] += np.where(rays.valid[..., None], radiance, 0.0).sum(axis=1)
    return (out / (spatial * spatial)).reshape(camera.height, camera.width, 3)
