"""The brute-force reference against closed forms, and its own noise estimate."""

import numpy as np
import pytest

from addon.core import Camera, Waves, reference
from addon.core.geometry import normalize, pixel_rays, reflect_dir
from addon.core.reference import candidate_pixels
from addon.core.scenes import SCENES, sun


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
    scene = SCENES[name]()
    cam = scene.camera(32, 18)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=8)
    assert ((ref.coverage >= 0) & (ref.coverage <= 1)).all()
    assert ref.coverage.sum() > 0
