"""The environment and water passes: GLSL twin against numpy, offscreen on this GPU.

Documented tolerance (llvmpipe, float32 GLSL against float64 numpy): in the
antialiased modes the env and water passes agree to 2e-3 per pixel and 0.5e-4
on 99.5 % of pixels (measured: max 1.9e-3, a lobe whose major axis turns by a
float32 rounding when it is nearly round; 99.5 % within 7e-5).  Point-sampled
modes point-sample the reflection: where a wave aliases, float32 and float64
phases pick unrelated samples, so they are compared only where no wave aliases.
"""

import numpy as np
import pytest

from addon.core import Settings, rdf, render
from addon.core import environment as env_mod
from addon.core.geometry import pixel_rays
from addon.core.scenes import SCENES, sky
from addon.render import renderer

SIZE = (96, 54)
WATER = (0.02, 0.05, 0.06)
ENV = env_mod.prefilter(sky(env_mod.latlong_directions(64)))


def both(name, mode, env=ENV):
    scene = SCENES[name]()
    cam = scene.camera(*SIZE)
    frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(mode),
                           cam.view, cam.projection, *SIZE, env=env, water_color=WATER)
    cpu = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings(mode), env=env,
                 water_color=WATER)
    return renderer.render_offscreen(frame), cpu, scene, cam


@pytest.mark.parametrize("mode", ["SPATIAL", "FULL", "FULL_ELLIPTICAL"])
@pytest.mark.parametrize("name", sorted(SCENES))
def test_env_and_water_twins_agree(gpu_ready, name, mode):
    gpu_out, cpu, _, _ = both(name, mode)
    for what in ("env", "water", "combined"):
        diff = np.abs(gpu_out[what] - cpu[what])
        assert diff.max() <= 2e-3, (what, diff.max())
        assert np.quantile(diff, 0.995) <= 5e-4, what
    assert cpu["env"].mean() > 0.05 and cpu["water"].mean() > 1e-3


@pytest.mark.parametrize("mode", ["OFF", "TEMPORAL"])
@pytest.mark.parametrize("name", ["calm"])
def test_point_sampled_env_twins_agree_where_nothing_aliases(gpu_ready, name, mode):
    gpu_out, cpu, scene, cam = both(name, mode)
    rays = pixel_rays(cam)
    freq = rdf.screen_frequency(scene.waves.k, rays.dpdx.reshape(-1, 3),
                                rays.dpdy.reshape(-1, 3)).reshape(*rays.valid.shape, -1)
    resolved = rays.valid & (freq.max(-1) < 0.25)
    assert resolved.mean() > 0.2
    close = np.isclose(gpu_out["env"], cpu["env"], atol=1e-3).all(-1)
    assert close[resolved].mean() >= 0.995


def test_no_world_means_no_env_and_no_water(gpu_ready):
    scene = SCENES["calm"]()
    cam = scene.camera(*SIZE)
    frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(),
                           cam.view, cam.projection, *SIZE)
    out = renderer.render_offscreen(frame)
    assert "env" not in out and "combined" not in out
    lit = renderer.render_offscreen(
        renderer.Frame(**{**frame.__dict__, "env": ENV, "water_color": WATER}))
    np.testing.assert_array_equal(out["glint"], lit["glint"])  # the glint is untouched


def test_the_gpu_atlas_frames_every_level_with_its_wrap_columns():
    padded = renderer.padded_atlas(ENV)
    assert padded.shape == (ENV.atlas.shape[0], ENV.atlas.shape[1] + 2, 4)
    for level in range(ENV.levels):
        row, h = ENV.offset(level), ENV.height0 >> level
        block = padded[row:row + h, :2 * h + 2, :3]
        np.testing.assert_array_equal(block[:, 1:-1], ENV.level(level))
        np.testing.assert_array_equal(block[:, 0], ENV.level(level)[:, -1])
        np.testing.assert_array_equal(block[:, -1], ENV.level(level)[:, 0])


def test_the_env_twins_agree_across_the_maps_seam(gpu_ready):
    """Mirror directions straddling u = 0 / 1 (azimuth pi, the map's left and right
    edges): the GPU's wrap columns against the core's modular lookup."""
    from dataclasses import replace
    scene = SCENES["calm"]()
    seam = replace(scene, target=(-12.0, 0.0, 0.0))  # looking along -x: the seam ahead
    cam = seam.camera(*SIZE)
    frame = renderer.Frame(seam.waves, seam.light, seam.t0, seam.t1,
                           Settings("FULL_ELLIPTICAL"), cam.view, cam.projection, *SIZE,
                           env=ENV, water_color=WATER)
    gpu_out = renderer.render_offscreen(frame)
    cpu = render(seam.waves, cam, seam.light, seam.t0, seam.t1, Settings("FULL_ELLIPTICAL"),
                 env=ENV, water_color=WATER)
    u, _ = env_mod.env_uv(pixel_rays(cam).direction * np.array([1.0, 1.0, -1.0]))
    near_seam = (np.minimum(u % 1.0, 1.0 - u % 1.0) < 0.02) & (cpu["alpha"] > 0)
    assert near_seam.sum() > 50  # the test looks where it means to
    np.testing.assert_allclose(gpu_out["env"], cpu["env"], rtol=0, atol=2e-3)
