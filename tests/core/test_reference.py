"""The brute-force reference against closed forms, and its own noise estimate."""

from dataclasses import replace

import numpy as np
import pytest

from addon.core import Camera, Light, Waves
from addon.core.geometry import light_cone, normalize, pixel_rays, reflect_dir
from addon.core.reference import _jitter, _pixels, _sample_pixels, candidate_pixels, reference
from addon.core.scenes import SCENES, sun
from addon.core.waves import fold_phases, wave_normal


def test_flat_mirror_matches_the_area_fraction_of_the_mirrored_cone():
    light = sun(12.0, diameter_deg=10.0)
    cam = Camera.looking_at((0, 0, 4), (30, 0, 0), np.radians(50), 48, 27)
    ref = reference(Waves.empty(), cam, light, 0.0, 0.04, spatial=32, temporal=2, replicas=2)
    # independent: a regular 64 x 64 grid of sub-pixel rays per pixel
    n = 64
    off = (np.arange(n) + 0.5) / n
    ox, oy = np.meshgrid(off, off)
    py, px = np.meshgrid(np.arange(cam.height), np.arange(cam.width), indexing="ij")
    rays = pixel_rays(cam, px[..., None, None] + ox, py[..., None, None] + oy)
    r = reflect_dir(normalize(rays.direction), np.array([0.0, 0.0, 1.0]))
    inside = (np.arccos(np.clip(r @ light.at(0.0), -1, 1)) <= np.radians(5.0)) & rays.valid
    exact = inside.mean(axis=(-1, -2))
    assert exact.sum() > 10
    np.testing.assert_allclose(ref.coverage, exact, atol=0.03)
    assert abs(ref.coverage.sum() - exact.sum()) < 0.01 * exact.sum() + 0.05


def test_moving_sun_on_a_flat_mirror_matches_the_time_averaged_area_fraction():
    """The time strata are unbiased: a 10-degree sun sweeping 12 degrees across the
    shutter lights each pixel for the shutter's mean of the mirrored cone's area."""
    start, end = sun(12.0, 90.0, diameter_deg=10.0), sun(12.0, 78.0, diameter_deg=10.0)
    light = Light("SUN", start.position, start.size, position_end=end.position)
    cam = Camera.looking_at((0, 0, 4), (0, 30, 0), np.radians(50), 48, 27)
    ref = reference(Waves.empty(), cam, light, 0.0, 0.04, spatial=32, temporal=8, replicas=2)
    n, times = 48, (np.arange(32) + 0.5) / 32
    off = (np.arange(n) + 0.5) / n
    ox, oy = np.meshgrid(off, off)
    py, px = np.meshgrid(np.arange(cam.height), np.arange(cam.width), indexing="ij")
    rays = pixel_rays(cam, px[..., None, None] + ox, py[..., None, None] + oy)
    r = reflect_dir(normalize(rays.direction), np.array([0.0, 0.0, 1.0]))
    exact = np.mean([((np.arccos(np.clip(r @ light.at(f), -1, 1)) <= np.radians(5.0))
                      & rays.valid).mean(axis=(-1, -2)) for f in times], axis=0)
    assert exact.sum() > 10 and ((exact > 0.05) & (exact < 0.95)).sum() > 20
    np.testing.assert_allclose(ref.coverage, exact, atol=0.03)
    assert abs(ref.coverage.sum() - exact.sum()) < 0.01 * exact.sum() + 0.05


@pytest.mark.parametrize("spatial, temporal", [(12, 8), (10, 8), (6, 16), (3, 4)])
def test_every_run_of_strata_takes_each_time_stratum_once(spatial, temporal):
    """Each sample lies in its own spatial stratum, and each run of ``temporal`` strata
    (the last one cut short) holds distinct time strata, all of them if it is whole."""
    rng = np.random.default_rng(0)
    (_, _, u, v, s), = _jitter(5, spatial, temporal, rng, 10 ** 9, 1)
    cells = np.arange(spatial * spatial)
    assert u.shape == v.shape == s.shape == (5, spatial ** 2)
    np.testing.assert_array_equal(np.floor(u * spatial), np.broadcast_to(cells % spatial, u.shape))
    np.testing.assert_array_equal(np.floor(v * spatial), np.broadcast_to(cells // spatial, v.shape))
    strata = np.floor(s * temporal).astype(int)
    assert ((s >= 0) & (s < 1)).all()
    for lo in range(0, spatial * spatial, temporal):
        run = np.sort(strata[:, lo:lo + temporal], axis=1)
        if run.shape[1] == temporal:
            assert (run == np.arange(temporal)).all()
        else:
            assert (np.diff(run, axis=1) > 0).all()
    # and the runs' orders differ: independent draws, not one pattern repeated
    assert len({tuple(r) for r in strata[:, :temporal]}) > 1


def test_candidate_pass_is_conservative():
    scene = SCENES["glitter"]()
    cam = scene.camera(48, 27)
    keep = candidate_pixels(scene.waves, cam, scene.light, scene.t0, scene.t1)
    assert keep.sum() < keep.size  # it does prune
    everywhere = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=12,
                           temporal=4, replicas=1, pilot=12)
    # Sample every valid pixel, bypassing the pass, and look for light it dropped.
    brute = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=12,
                      temporal=4, replicas=1, pilot=12, prune=False)
    assert not (brute.coverage[~keep] > 0).any()
    assert everywhere.coverage.sum() > 0


def test_noise_estimate_predicts_the_spread_between_seeds():
    scene = SCENES["moving_light"]()
    cam = scene.camera(32, 18)
    a = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=16, seed=1)
    b = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=16, seed=2)
    both = a.sampled & b.sampled
    diff = np.linalg.norm((a.coverage - b.coverage)[both])
    predicted = np.sqrt(np.sum(a.stderr[both] ** 2 + b.stderr[both] ** 2))
    assert 0.5 < diff / predicted < 2.0
    assert 0 < a.noise < 0.5


def test_reference_is_deterministic_per_seed():
    scene = SCENES["calm"]()
    cam = scene.camera(24, 14)
    a = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=8, seed=3)
    b = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=8, seed=3)
    np.testing.assert_array_equal(a.coverage, b.coverage)


@pytest.mark.parametrize("name", ["calm", "moving_light"])
def test_light_motion_and_size_are_respected(name):
    """A light twice the size reflects several times more (measured 5.5x calm, 4.8x
    moving); a light that moves over the shutter lights more pixels than the same light
    held at its start (39 against 14), and a static one exactly as many."""
    scene = SCENES[name]()
    cam = scene.camera(32, 18)

    def coverage(light):
        return reference(scene.waves, cam, light, scene.t0, scene.t1, spatial=8).coverage
    ref = coverage(scene.light)
    assert ((ref >= 0) & (ref <= 1)).all() and ref.sum() > 0
    assert coverage(replace(scene.light, size=2 * scene.light.size)).sum() > 3 * ref.sum()
    still = coverage(replace(scene.light, position_end=None))
    if scene.light.moves:
        assert (ref > 0).sum() > 2 * (still > 0).sum()
    else:
        np.testing.assert_array_equal(still, ref)


def _float64_hits(scene, light, cam, pixels, spatial, temporal, seed, budget):
    """The samples that ``_sample_pixels`` draws with this seed, each evaluated the plain
    way: its own ray, every wave in float64 at world coordinates, the light's cone and
    the angle to its axis from an arctangent."""
    rng = np.random.default_rng(seed)
    out = np.zeros(len(pixels.ix))
    for part, _cols, u, v, s in _jitter(len(pixels.ix), spatial, temporal, rng, budget,
                                        len(scene.waves)):
        rays = pixel_rays(cam, pixels.ix[part, None] + u, pixels.iy[part, None] + v)
        t = scene.t1 + (scene.t1 - scene.t0) * (s - 1.0)
        normal = wave_normal(scene.waves, rays.hit[..., 0], rays.hit[..., 1], t)
        r = reflect_dir(normalize(rays.direction), normal)
        axis, alpha = light_cone(light, rays.hit, s)
        angle = np.arctan2(np.linalg.norm(np.cross(r, axis), axis=-1), np.sum(r * axis, -1))
        out[part] += ((angle <= alpha) & (r[..., 2] > 0) & rays.valid).sum(axis=1)
    return out


@pytest.mark.parametrize("name, light, spatial, budget", [
    ("glitter", None, 12, 400_000), ("moving_light", None, 12, 400_000),
    ("grazing", None, 12, 400_000), ("grazing", None, 40, 16_000),
    ("glitter", Light("SUN", (0.99, 0.0, 0.12), 0.03, position_end=(0.99, 0.05, 0.1)),
     12, 400_000)])
def test_fast_sampler_matches_a_float64_evaluation_of_the_same_samples(name, light, spatial,
                                                                       budget):
    """The sampler's float32 waves about each pixel's centre, its component-wise geometry
    and its sine test for the cone decide the same hits as the plain float64 evaluation,
    on pixels of both its kinds (the phases within ``LOCAL_PHASE`` and beyond, up to the
    horizon), for a static and a moving sun and a moving sphere; and with a budget that
    splits each pixel's 1,600 strata into three chunks (536, 536, 528)."""
    scene = SCENES[name]()
    light = light or scene.light
    cam = scene.camera(96, 54)
    iy, ix = np.nonzero(candidate_pixels(scene.waves, cam, light, scene.t0, scene.t1))
    pixels = _pixels(scene.waves, cam, ix, iy, scene.t0, scene.t1,
                     fold_phases(scene.waves, cam.position[:2], scene.t1))
    if spatial > 12:
        pixels = pixels.take(np.arange(0, len(pixels.ix), 6))
    assert pixels.local.any() and (~pixels.local).any()  # both kinds are exercised
    seed = 4
    fast = _sample_pixels(scene.waves, light, scene.t0, scene.t1, pixels, spatial, 8,
                          np.random.default_rng(seed), budget) * spatial ** 2
    plain = _float64_hits(scene, light, cam, pixels, spatial, 8, seed, budget)
    assert plain.sum() > 20
    # a sample may flip only where its angle lies within rounding of the cone's edge
    assert np.abs(fast - plain).sum() <= 1e-5 * fast.size * spatial ** 2 + 1


def test_pilot_misses_cost_samples_not_light():
    """The open sea's glitter path is made of pixels lit so rarely that the pilot often
    sees nothing.  The reference stays unbiased: its light agrees with sampling every
    candidate pixel alike, while the old rule (a pixel the pilot saw dark stays 0,
    ``floor=0``) loses about a quarter of it (measured: 0.39 +- 0.01 and 0.29 +- 0.01
    against 0.41 +- 0.01)."""
    scene = SCENES["glitter"]()
    cam = scene.camera(64, 36)
    iy, ix = np.nonzero(candidate_pixels(scene.waves, cam, scene.light, scene.t0, scene.t1))
    pixels = _pixels(scene.waves, cam, ix, iy, scene.t0, scene.t1,
                     fold_phases(scene.waves, cam.position[:2], scene.t1))
    rng = np.random.default_rng(7)
    runs = np.stack([_sample_pixels(scene.waves, scene.light, scene.t0, scene.t1, pixels, 32,
                                    8, rng, 1_000_000) for _ in range(4)])
    alike, alike_err = runs.mean(0).sum(), np.sqrt(np.sum(runs.var(0, ddof=1) / 4))

    def total(ref):
        return ref.coverage.sum(), np.sqrt(np.sum(ref.stderr ** 2))

    # three seeds pooled: one run's error estimate, from 4 replicas of a rare event,
    # runs about a fifth below the spread between seeds (measured over 10 seeds)
    news = np.array([total(reference(scene.waves, cam, scene.light, scene.t0, scene.t1,
                                     spatial=24, seed=seed)) for seed in (3, 4, 5)])
    new, new_err = news[:, 0].mean(), np.sqrt(np.sum(news[:, 1] ** 2)) / 3
    old, old_err = total(reference(scene.waves, cam, scene.light, scene.t0, scene.t1,
                                   spatial=24, seed=3, floor=0))
    assert abs(new - alike) < 3.0 * np.hypot(new_err, alike_err)
    assert alike - old > 4.0 * np.hypot(old_err, alike_err)
