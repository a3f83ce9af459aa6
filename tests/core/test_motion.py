"""A view that moves within the shutter (a camera's pan, the ocean's own motion): each
pixel's reflection arc runs between its rays at the shutter's two ends."""

import numpy as np
import pytest

from addon.core import Camera, Settings, render
from addon.core.geometry import Light, pixel_centres, pixel_rays, reflect_dir
from addon.core.reference import relative_l2
from addon.core.scenes import SCENES
from addon.core.waves import Waves

SIZE = (64, 36)
EYE = np.array([0.0, 0.0, 8.0])
SUN = Light("SUN", (np.cos(np.radians(5.0)), 0.0, np.sin(np.radians(5.0))),
            np.radians(2.0), (1.0, 1.0, 1.0))


def panned(yaw_deg, pitch_deg=-5.0, size=SIZE):
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    ahead = np.array([np.cos(yaw) * np.cos(pitch), np.sin(yaw) * np.cos(pitch), np.sin(pitch)])
    return Camera.looking_at(EYE, EYE + ahead, np.radians(40.0), *size)


def pan_by_brute_force(yaw0, yaw1, times=1024, spatial=1):
    """A flat mirror's coverage of the sun while the camera turns from yaw0 to yaw1: the
    mean over ``times`` instants, the camera turned at each, of ``spatial`` x ``spatial``
    point samples a pixel (1: its centre, what the method samples of a flat mirror; its
    spread over the pixel is #25's)."""
    total = np.zeros(SIZE[::-1])
    for j in range(times):
        cam = panned(yaw0 + (yaw1 - yaw0) * (j + 0.5) / times)
        px, py = pixel_centres(cam)
        for a in range(spatial):
            for b in range(spatial):
                rays = pixel_rays(cam, px + (a + 0.5) / spatial - 0.5,
                                  py + (b + 0.5) / spatial - 0.5)
                d = rays.direction / np.linalg.norm(rays.direction, axis=-1, keepdims=True)
                r = reflect_dir(d, np.array([0.0, 0.0, 1.0]))
                lit = np.sum(r * np.asarray(SUN.position), -1) >= np.cos(0.5 * SUN.size)
                total += lit & rays.valid
    return total / (times * spatial * spatial)


def test_a_pan_within_the_shutter_streaks_the_glint_as_a_brute_force_pan_does():
    ref = pan_by_brute_force(-10.0, 10.0)
    assert (ref > 0.01).sum() > 30  # a streak 20 pixels long, not a spot
    start, end = panned(-10.0), panned(10.0)
    flat = Waves.empty()
    # the paper's flat mirror, sampled at the centre as the brute force is (no view spread)
    point = Settings("FULL", view_spread=False)
    moving = render(flat, end, SUN, 0.0, 1 / 48, point, camera_start=start)
    still = render(flat, end, SUN, 0.0, 1 / 48, point)
    err = relative_l2(moving["coverage"], ref)
    err_still = relative_l2(still["coverage"], ref)
    print(f"\npan of 20 degrees: rel L2 {err:.3f} (the still view's {err_still:.3f}); sums "
          f"{moving['coverage'].sum() / ref.sum():.4f}")
    # the arc runs along a great circle, the turning view along a cone (a 0.08 degree
    # bulge across a 2 degree sun): measured 0.050 and 0.992
    assert err < 0.08 and moving["coverage"].sum() == pytest.approx(ref.sum(), rel=0.02)
    assert err_still > 0.8
    np.testing.assert_array_equal(moving["alpha"], still["alpha"])  # the end's view


def test_a_still_start_is_the_still_view():
    scene = SCENES["glitter"]()
    cam = scene.camera(*SIZE)
    settings = Settings("FULL_ELLIPTICAL")
    one = render(scene.waves, cam, scene.light, scene.t0, scene.t1, settings)
    two = render(scene.waves, cam, scene.light, scene.t0, scene.t1, settings, camera_start=cam)
    # the moving path renormalises each end's view ray between its two rays: the
    # reflections part by an ulp or two, and the lobe's centre by 6e-15, which moved one
    # pixel's coverage by 2.1e-12 (0.12.6)
    for name in ("coverage", "variance", "alpha"):
        np.testing.assert_allclose(two[name], one[name], rtol=0, atol=1e-10, err_msg=name)
