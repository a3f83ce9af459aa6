"""The bake's beauty is in Cycles' units: checked against Cycles on the CPU.

What agreement to expect, and why (measured here, 64x36):
- a flat mirror under a sun or a sphere light: the lit pixels equal Cycles'
  to 1e-6 (1.4e-7 and 1.8e-7 measured: float32); the radiance formulas
  (``core.geometry.sun_radiance`` and ``point_light_radiance``) are Cycles' own.
- a wavy sea (8 waves, sun 30 degrees up), exact coverage (the brute-force
  reference) x radiance against a Cycles mirror with the node-graph normal,
  256 samples x 16 subframes: sums within 5 % (1.6 % measured), per pixel a
  relative L2 under 0.3 (0.09 measured), which is the two renders' own noise
  (the reference's alone is 0.05) and Cycles' 16 discrete subframes.  At
  grazing views they part: Cycles bends a shading normal whose mirror ray
  would dive under the geometric surface, where the reference and Glint see a
  miss (a 1.6-pixel shift of the glint's centroid at a 6 degree sun), so the
  test looks from 30 degrees.
- the bake itself (Glint's method at the bake's defaults: up to 32 x 4 cells per lit
  pixel, the shutter in three arcs) against Cycles with its Fresnel node: the sum is
  0.988x Cycles' here.  Both take the exact dielectric reflectance of water (n = 1.333),
  and Glint at the facet that mirrors the view into the light, as a mirror ray that
  reaches the light does.  Up to 0.8.0 Glint took Schlick's polynomial at the pixel's
  mean normal: 0.941x, two errors partly cancelling (here Schlick's factor at the
  mirroring facet is 0.86 of the exact one, and the mean normal's factor higher again:
  docs/accuracy.md, against Cycles).  What is left is the method's coverage: against a
  96^2 x 8 reference, 32 x 4 cells hold the sum to 0.97 of the reference's, the error
  0.115, the Gaussian model of few aliasing waves over a cell (README, accuracy).  So
  the bound is 3 %."""

import bpy
import numpy as np
import pytest

from addon import bake
from addon.core import Camera
from addon.core.geometry import point_light_radiance, sun_radiance
from addon.core.reference import reference, relative_l2
from tests.bake.cycles_ref import render_cycles
from tests.support.blender import make_ocean_scene


@pytest.fixture
def sea(registered):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean, light, cam = make_ocean_scene(scene, resolution=(64, 36), render_cells=None)
    return scene, ocean, light, cam


def test_flat_mirror_sun_in_cycles_units(sea):
    scene, ocean, sun, _ = sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    sun.data.angle, sun.data.energy = np.radians(20.0), 3.0
    frame = bake.frame_inputs(scene, 240)[0]
    cyc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1, samples=16,
                        fresnel=False)
    expected = sun_radiance(3.0, np.radians(20.0))
    assert frame.light.radiance[0] == pytest.approx(expected)
    plateau = cyc[..., 0][cyc[..., 0] > 0.99 * cyc[..., 0].max()]
    assert plateau.size > 10
    print(f"\nflat mirror, sun: Cycles / Glint {np.median(plateau) / expected - 1:+.2e}")
    assert np.median(plateau) == pytest.approx(expected, rel=1e-6)


def test_flat_mirror_sphere_light_in_cycles_units(sea):
    scene, ocean, light, _ = sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    light.data.type = "POINT"
    data = bpy.data.lights[light.data.name]
    data.shadow_soft_size, data.energy = 12.0, 1e6
    light.location = (60.0, 0.0, 8.0)  # a large, near sphere: a plateau of lit pixels
    frame = bake.frame_inputs(scene, 240)[0]
    cyc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1, samples=16,
                        fresnel=False)
    expected = point_light_radiance(1e6, 12.0)
    plateau = cyc[..., 0][cyc[..., 0] > 0.99 * cyc[..., 0].max()]
    assert plateau.size > 10
    print(f"\nflat mirror, sphere: Cycles / Glint {np.median(plateau) / expected - 1:+.2e}")
    assert np.median(plateau) == pytest.approx(expected, rel=1e-6)


def test_wavy_sea_against_cycles(sea):
    scene, ocean, sun, cam = sea
    # A sun 30 degrees up, seen at the same depression: Cycles bends shading
    # normals whose mirror ray would dive under the geometric surface, which
    # the reference (and Glint) count as a miss; away from grazing both agree.
    sun.rotation_euler = (0.0, float(np.radians(60.0)), 0.0)
    cam.rotation_euler = (float(np.radians(60.0)), 0.0, float(-np.pi / 2))
    ocean.glint.spectrum.count, ocean.glint.spectrum.wave_scale_min = 8, 0.5
    bpy.ops.glint.generate_waves()
    frame = bake.frame_inputs(scene, 240)[0]
    cam = Camera(frame.view, frame.projection, frame.width, frame.height)
    radiance = frame.light.radiance[0]
    ref = reference(frame.waves, cam, frame.light, frame.t0, frame.t1, spatial=48, temporal=4)
    exact = ref.coverage * radiance
    mirror = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, samples=256, subframes=16,
                           fresnel=False)[..., 0]
    assert mirror.sum() == pytest.approx(exact.sum(), rel=0.05)
    assert relative_l2(mirror, exact) < 0.3
    with_fresnel = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, samples=128,
                                 fresnel=True)[..., 0]
    baked = bake.render_frame([frame], "gpu")["glint"][..., 0]
    ratio = baked.sum() / with_fresnel.sum()
    print(f"\nCycles: mirror sum {mirror.sum():.0f} vs exact {exact.sum():.0f} "
          f"(rel L2 {relative_l2(mirror, exact):.3f}, reference noise {ref.noise:.3f}); "
          f"bake / Cycles with Fresnel {ratio:.3f}")
    assert 0.97 < ratio < 1.03  # 0.988 (0.8.0, Schlick at the mean normal: 0.941)
