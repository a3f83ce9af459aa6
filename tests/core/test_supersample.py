"""The benchmark's baseline, the Halton supersampler (``core.supersample``), against
closed forms, the brute-force reference it must converge to, and the regular grid it
must beat."""

import numpy as np
import pytest

from addon.core import Settings, render
from addon.core.geometry import Light
from addon.core.reference import _light_hits, reference, relative_l2
from addon.core.scenes import SCENES
from addon.core.supersample import (
    jittered_coverage,
    jittered_sample,
    light_hit,
    pass_point,
    pcg3d,
    pixel_shift,
    radical_inverse,
    supersample,
)


def test_radical_inverse_mirrors_the_digits():
    # base 2 is the bit reversal; 5 = 12 in base 3 -> 0.21 in base 3 = 2/3 + 1/9
    for i in range(1, 64):
        bits = format(i, "b")
        assert radical_inverse(i, 2) == int(bits[::-1], 2) / 2 ** len(bits)
    assert radical_inverse(5, 3) == pytest.approx(7 / 9, abs=1e-15)
    assert radical_inverse(0, 5) == 0.0
    with pytest.raises(ValueError):
        radical_inverse(-1, 2)


def test_the_first_halton_points_fill_every_stratum_once():
    """The first 2^a 3^b 5^c points put one point in each cell of a 2^a x 3^b x 5^c grid:
    every sample a position and a time of its own, jointly stratified."""
    n = 8 * 9 * 5
    points = np.array([pass_point(i) for i in range(n)], np.float64)
    cells = (np.floor(points * (8, 9, 5)).astype(int) @ (45, 5, 1))
    assert sorted(cells) == list(range(n))


def test_pcg3d_matches_its_32_bit_definition():
    """The hash word by word in Python integers, modulo 2^32 (independent of numpy's
    uint32 wrap-around)."""
    rng = np.random.default_rng(3)
    v = rng.integers(0, 2 ** 32, size=(50, 3), dtype=np.uint64)
    out = pcg3d(v.astype(np.uint32))
    m = 2 ** 32
    for row, got in zip(v.tolist(), out.tolist(), strict=True):
        x, y, z = ((c * 1664525 + 1013904223) % m for c in row)
        for shift in (True, False):
            x = (x + y * z) % m
            y = (y + z * x) % m
            z = (z + x * y) % m
            if shift:
                x, y, z = x ^ (x >> 16), y ^ (y >> 16), z ^ (z >> 16)
        assert got == [x, y, z]


def test_pixel_shifts_are_uniform_and_uncorrelated():
    iy, ix = np.mgrid[0:256, 0:256]
    u = pixel_shift(ix, iy).astype(np.float64)
    assert u.dtype == np.float64 and u.min() >= 0.0 and u.max() < 1.0
    n = u.shape[0] * u.shape[1]
    for axis in range(3):
        counts = np.histogram(u[..., axis], bins=16, range=(0, 1))[0]
        chi2 = float(np.sum((counts - n / 16) ** 2 / (n / 16)))
        assert chi2 < 40.0, (axis, chi2)  # 15 degrees of freedom: p < 1e-3 past 37.7
    flat = u.reshape(-1, 3)
    assert abs(np.corrcoef(flat.T)[0, 1]) < 0.02
    assert abs(np.corrcoef(u[:, :-1, 0].ravel(), u[:, 1:, 0].ravel())[0, 1]) < 0.02


def test_a_sample_stays_in_its_pixel_and_its_shutter():
    u = jittered_sample(np.float32([0.9, 0.5, 0.999]), np.float32([[0.2, 0.7, 0.5]]))
    assert np.all((u >= 0) & (u < 1))
    np.testing.assert_allclose(u, [[0.1, 0.2, 0.499]], atol=1e-6)


@pytest.mark.parametrize("kind,size", [("SUN", 0.0093), ("POINT", 2.0), ("SUN", 3.5)])
def test_light_hit_is_the_references_test(kind, size):
    """The cone test against the brute force's own implementation, on reflections
    scattered around the light (a sun 0.53 degrees wide, a sphere, a sun wider than a
    hemisphere)."""
    rng = np.random.default_rng(1)
    position = (0.0, 10.0, 3.0) if kind == "POINT" else (0.0, 0.95, 0.31)
    light = Light(kind, position, size, (1.0, 1.0, 1.0))
    hit = np.zeros((4000, 3))
    hit[:, :2] = rng.normal(0.0, 2.0, (4000, 2))
    l_dir = np.asarray(position) - (hit if kind == "POINT" else 0.0)
    l_dir /= np.linalg.norm(l_dir, axis=-1, keepdims=True)
    spread = 0.02 if kind == "SUN" and size < 1 else 0.5
    r = l_dir + rng.normal(0.0, spread, (4000, 3))
    r /= np.linalg.norm(r, axis=-1, keepdims=True)
    from addon.core.geometry import light_cone
    direction, alpha = light_cone(light, hit, np.zeros(4000))
    ours = light_hit(r, direction, alpha)
    theirs = _light_hits(light, tuple(r.T), tuple(hit.T), np.zeros(4000), np.ones(4000, bool))
    assert 100 < ours.sum() < 3900
    np.testing.assert_array_equal(ours, theirs)


def test_every_sample_of_a_pixel_has_its_own_position_and_time():
    """Passes move a pixel's sample; pixels of one pass differ (not one offset for all)."""
    shifts = pixel_shift(np.arange(6), np.zeros(6))
    samples = np.array([jittered_sample(pass_point(i), shifts) for i in range(16)])
    for axis in range(3):
        assert len(np.unique(samples[:, 0, axis])) == 16  # one pixel, 16 passes
        assert len(np.unique(samples[0, :, axis])) == 6   # one pass, 6 pixels


def test_supersampling_converges_to_the_reference_and_beats_the_grid():
    """On the calm sea (96 x 54): at 64 samples the Halton supersampler is within the
    reference's noise plus its own of the brute force, and below the regular 4 x 4 x 4
    grid's error at the same 64 passes (the numpy core's OFF renders at the grid's
    offsets and times; measured 0.32 against 0.91)."""
    scene = SCENES["calm"]()
    cam = scene.camera(96, 54)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=32, temporal=8)
    ss = supersample(scene.waves, cam, scene.light, scene.t0, scene.t1, 64)
    err = relative_l2(ss["coverage"], ref.coverage)
    grid = np.zeros_like(ref.coverage)
    from addon.core.geometry import Camera
    from addon.render.frame import jitter_projection
    for b in range(4):
        time = scene.t0 + (scene.t1 - scene.t0) * (b + 0.5) / 4
        for j in range(4):
            for i in range(4):
                dx, dy = (i + 0.5) / 4 - 0.5, (j + 0.5) / 4 - 0.5
                shifted = Camera(cam.view, jitter_projection(cam.projection, -dx, -dy, 96, 54),
                                 96, 54)
                grid += render(scene.waves, shifted, scene.light, scene.t0, scene.t1,
                               Settings("OFF"), time)["coverage"]
    grid_err = relative_l2(grid / 64, ref.coverage)
    print(f"calm, 64 samples: Halton {err:.3f}, grid 4x4x4 {grid_err:.3f}, "
          f"reference noise {ref.noise:.3f}")
    assert err < 0.5 * grid_err
    # each sample's own noise, at most a Bernoulli's over 64 samples, plus the reference's
    lit = ref.coverage > 0
    bound = np.sqrt(np.sum(ref.coverage[lit] * (1 - ref.coverage[lit]) / 64)) / np.linalg.norm(
        ref.coverage)
    assert err <= np.hypot(bound, ref.noise) * 1.2


def test_a_pass_is_black_off_the_sea_and_its_glint_is_coverage_times_fresnel():
    scene = SCENES["moving_light"]()
    cam = scene.camera(96, 54)
    out = jittered_coverage(scene.waves, cam, scene.light, scene.t0, scene.t1, 3)
    assert set(np.unique(out["coverage"])) <= {0.0, 1.0}
    assert out["coverage"].sum() >= 1
    assert np.all(out["coverage"][out["alpha"] == 0] == 0)
    np.testing.assert_allclose(out["glint"][..., 0], out["coverage"] * out["fresnel"]
                               * scene.light.radiance[0])
    with pytest.raises(ValueError, match="at least one sample"):
        supersample(scene.waves, cam, scene.light, scene.t0, scene.t1, 0)
