"""The camera geometry that the bake's passes take from the core."""

import numpy as np
import pytest

from addon.core.geometry import (
    Camera,
    pixel_centres,
    plane_depth,
    plane_hit,
    ray_frame,
    window_projection,
)

CAMERAS = {
    "grazing": Camera.looking_at((0.0, -30.0, 4.0), (0.0, 0.0, 0.0), 0.7, 64, 36),
    "tilted": Camera.looking_at((5.0, 2.0, 20.0), (-3.0, 9.0, 0.0), 1.1, 48, 48),
    "orthographic": Camera.looking_at((1.0, -8.0, 6.0), (0.0, 0.0, 0.0), 0.7, 40, 30,
                                      ortho_height=12.0),
}


def depth_by_ray(cam):
    """The same depth by marching each pixel's ray to the plane: the hit point's distance
    along the camera's -Z axis."""
    near, d = ray_frame(cam, *pixel_centres(cam))[:2]
    tau, valid = plane_hit(near, d)
    hit = np.concatenate([near + tau[..., None] * d, np.ones((*tau.shape, 1))], -1)
    return -(hit @ cam.view.T)[..., 2], valid


@pytest.mark.parametrize("name", CAMERAS)
def test_plane_depth_is_the_rays_hit_depth(name):
    cam = CAMERAS[name]
    expected, valid = depth_by_ray(cam)
    assert valid.sum() > 0.3 * valid.size
    got = plane_depth(cam)
    assert got.shape == (cam.height, cam.width)
    np.testing.assert_allclose(got[valid], expected[valid], rtol=1e-9)


def test_plane_depth_looking_straight_down_is_the_height():
    cam = Camera.looking_at((2.0, 3.0, 7.5), (2.0, 3.0, 0.0), 0.9, 32, 20, up=(0.0, 1.0, 0.0))
    # every point of the plane is 7.5 m down the camera's axis
    np.testing.assert_allclose(plane_depth(cam), 7.5, rtol=1e-12)


@pytest.mark.parametrize("name", CAMERAS)
def test_a_window_projection_shows_the_same_rays_through_the_same_pixels(name):
    cam = CAMERAS[name]
    x0, y0, x1, y1 = 5, 3, 29, 17
    window = Camera(cam.view, window_projection(cam.projection, cam.width, cam.height, x0, y0,
                                                x1, y1), x1 - x0, y1 - y0)
    full = ray_frame(cam, *pixel_centres(cam))
    part = ray_frame(window, *pixel_centres(window))
    for whole, piece in zip(full, part, strict=True):
        # positions, directions and their change per pixel step: the same pixels
        np.testing.assert_allclose(piece, whole[y0:y1, x0:x1], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(plane_depth(window), plane_depth(cam)[y0:y1, x0:x1],
                               rtol=1e-9)
