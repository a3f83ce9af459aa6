"""The environment's reflection (core.environment) against independent computations:
closed forms, Monte-Carlo integrals over the sphere and the brute-force reference."""

import numpy as np
import pytest

from addon.core import environment as env_mod
from addon.core import render, scenes
from addon.core.arc import perpendicular, rotate_about
from addon.core.method import Settings
from addon.core.optics import fresnel_dielectric, reflection_fresnel
from addon.core.reference import environment_reference, relative_l2
from addon.core.scenes import SCENES, sky, sun


def sky_map(height=256):
    return scenes.sky_map(height)


def tangent_frame(d):
    e1 = perpendicular(d)
    return e1, np.cross(d, e1)


def gaussian_mc(fn, mean, e1, e2, cov, n=200_000, seed=0):
    """E[fn(exp_map(mean, x))] for x ~ N(0, cov) in the tangent basis (e1, e2)."""
    x = np.random.default_rng(seed).multivariate_normal(np.zeros(2), cov, n)
    step = x[:, :1] * e1 + x[:, 1:] * e2
    angle = np.linalg.norm(step, axis=-1, keepdims=True)
    axis = step / np.maximum(angle, 1e-30)
    d = np.cos(angle) * mean + np.sin(angle) * axis
    return fn(d).mean(axis=0)


def test_uv_convention_is_blenders_equirectangular():
    d = env_mod.latlong_directions(8)
    u, v = env_mod.env_uv(d)
    np.testing.assert_allclose(u * 16 - 0.5, np.arange(16)[None, :].repeat(8, 0), atol=1e-9)
    np.testing.assert_allclose(v * 8 - 0.5, np.arange(8)[:, None].repeat(16, 1), atol=1e-9)
    # -x is the image's left edge, +x its centre, +y a quarter in, +z the top row
    np.testing.assert_allclose(env_mod.env_uv(np.array([1.0, 0.0, 0.0])), (0.5, 0.5))
    np.testing.assert_allclose(env_mod.env_uv(np.array([0.0, 1.0, 0.0])), (0.25, 0.5))


def test_level_zero_lookup_returns_the_pixels():
    image = np.random.default_rng(1).random((16, 32, 3))
    env = env_mod.prefilter(image)
    got = env_mod.env_sample(env, env_mod.latlong_directions(16), 0.0)
    np.testing.assert_allclose(got, image, atol=1e-5)


def test_a_constant_world_is_exact_at_every_blur():
    env = env_mod.constant((0.5, 1.0, 2.0))
    rng = np.random.default_rng(2)
    d = rng.normal(size=(100, 3))
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    e1, e2 = tangent_frame(d)
    a = rng.normal(size=(100, 2, 2)) * 0.3
    cov = a @ np.swapaxes(a, -1, -2)
    np.testing.assert_allclose(env_mod.env_lobe(env, d, e1, e2, cov), [[0.5, 1.0, 2.0]] * 100,
                               rtol=1e-6)
    np.testing.assert_allclose(env.irradiance, np.pi * np.array([0.5, 1.0, 2.0]), rtol=1e-12)


def test_horizontal_irradiance_closed_form():
    # f = 1 + x + 2 z^2 over the upper hemisphere, cosine-weighted: pi + 0 + 2 (pi / 2)
    d = env_mod.latlong_directions(512)
    f = 1.0 + d[..., 0] + 2.0 * d[..., 2] ** 2
    e = env_mod.horizontal_irradiance(np.repeat(f[..., None], 3, -1))
    np.testing.assert_allclose(e, 2.0 * np.pi, rtol=1e-4)


@pytest.mark.parametrize("elevation", [0.0, 0.3, 0.7, 1.0])
@pytest.mark.parametrize("level", [2, 4])
def test_prefiltered_level_is_a_spherical_gaussian_blur(elevation, level):
    """A level against the Monte-Carlo spherical convolution of the analytic sky with a
    Gaussian of the level's width: within 3.5 % away from the poles.  The separable blur
    itself is within 2 %; bilinear reconstruction between texels one sigma apart adds
    up to 1.5 % on a peak (the horizon band here, at level 4)."""
    env = sky_map()
    azimuth = 0.4
    d = np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                  np.sin(elevation)])
    sigma = env.sigma0 * 2.0 ** level
    e1, e2 = tangent_frame(d)
    expected = gaussian_mc(sky, d, e1, e2, sigma**2 * np.eye(2))
    got = env_mod.env_sample(env, d, sigma)
    np.testing.assert_allclose(got, expected, rtol=0.035)


@pytest.mark.parametrize("angle", [0.0, 0.7, 2.0])
def test_anisotropic_lobe_matches_monte_carlo(angle):
    env = sky_map()
    d = np.array([0.6, 0.3, 0.4]) / np.linalg.norm([0.6, 0.3, 0.4])
    e1, e2 = tangent_frame(d)
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    cov = rot @ np.diag([0.12**2, 0.02**2]) @ rot.T
    expected = gaussian_mc(sky, d, e1, e2, cov)
    got = env_mod.env_lobe(env, d, e1, e2, cov)
    np.testing.assert_allclose(got, expected, rtol=0.03)
    # and the isotropic filter of the same trace would be visibly wrong here
    iso = env_mod.env_lobe(env, d, e1, e2, np.trace(cov) / 2 * np.eye(2))
    assert np.abs(iso - expected).max() > 2 * np.abs(got - expected).max()


def test_a_sweeping_reflection_averages_its_arc():
    """No RDF, an arc of 0.5 rad within the shutter: the mean of the sky along the arc."""
    env = sky_map()
    r_a = np.array([0.7, -0.2, 0.5]) / np.linalg.norm([0.7, -0.2, 0.5])
    axis = np.cross(r_a, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    r_b = rotate_about(r_a, axis, 0.5)
    s = (np.arange(4000) + 0.5) / 4000
    expected = sky(rotate_about(np.broadcast_to(r_a, (4000, 3)), axis, 0.5 * s)).mean(0)
    got = env_mod.environment_segment(env, r_a, r_b, None, None, circular=False)
    np.testing.assert_allclose(got, expected, rtol=0.02)


def test_fresnel_of_a_reflection_is_that_of_its_facet():
    v = np.array([0.8, 0.0, -0.6])
    n = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])
    r = v - 2 * np.dot(v, n) * n
    assert reflection_fresnel(v, r) == pytest.approx(fresnel_dielectric(-np.dot(v, n)))


def test_water_radiance_closed_form():
    env = env_mod.constant((0.2, 0.3, 0.4))
    light = sun(30.0, diameter_deg=0.53, radiance=1000.0)
    f, rho = 0.1, np.array([0.02, 0.05, 0.06])
    got = env_mod.water_radiance(env, rho, np.array(f), np.asarray(light.at(1.0)),
                                 np.array(light.size / 2), light.radiance)
    e_sun = 1000.0 * np.pi * np.sin(light.size / 2) ** 2 * 0.5
    np.testing.assert_allclose(got, (1 - f) * rho * (np.pi * np.array([0.2, 0.3, 0.4]) + e_sun)
                               / np.pi, rtol=1e-9)


def test_bad_maps_are_refused_clearly():
    with pytest.raises(ValueError, match="power of two"):
        env_mod.prefilter(np.zeros((12, 24, 3)))
    with pytest.raises(ValueError, match="H x 2H"):
        env_mod.prefilter(np.zeros((16, 16, 3)))
    with pytest.raises(ValueError, match="NaN"):
        env_mod.prefilter(np.full((4, 8, 3), np.nan))


def env_errors(name, size, spatial, modes=("OFF", "FULL_ELLIPTICAL")):
    scene = SCENES[name]()
    cam = scene.camera(*size)
    env = sky_map(128)
    ref = environment_reference(scene.waves, cam, scene.t0, scene.t1, env, spatial=spatial)
    return {m: relative_l2(render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                                  Settings(m), env=env)["env"], ref) for m in modes}


def test_environment_pass_against_the_brute_force_reference():
    """Glitter, 64x36, reference 16^2 samples a pixel (its noise ~2 %)."""
    errors = env_errors("glitter", (64, 36), 16)
    assert errors["FULL_ELLIPTICAL"] <= 0.2, errors
    assert errors["FULL_ELLIPTICAL"] * 2.5 <= errors["OFF"], errors


# Measured (96x54, reference 32^2 a pixel, noise about 1 %): point sampling /
# full elliptical = calm 0.29 / 0.16, glitter 0.51 / 0.15, moving light 0.40 /
# 0.10, grazing 0.45 / 0.11, dusk 0.36 / 0.097, calm lake 0.033 / 0.0093.  What is
# left is the whole pixel's Gaussian slope model far out and, in the light, the lobe's
# linearisation at the mean (docs/accuracy.md, the environment pass).
BOUNDS = {"calm": 0.2, "glitter": 0.2, "moving_light": 0.15, "grazing": 0.15, "dusk": 0.15,
          "calm_lake": 0.03}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SCENES))
def test_environment_pass_converged(name):
    errors = env_errors(name, (96, 54), 32)
    assert errors["FULL_ELLIPTICAL"] <= BOUNDS[name], errors
    assert errors["FULL_ELLIPTICAL"] * 1.6 <= errors["OFF"], errors
