"""The camera geometry that the bake's passes take from the core."""

import numpy as np
import pytest

from addon.core.geometry import (
    Camera,
    box_coverage,
    in_extent,
    ocean_coverage,
    pixel_centres,
    pixel_rays,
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


@pytest.mark.parametrize("angle", [0.0, 0.3, np.pi / 4, 1.2, 2.0])
def test_box_coverage_is_the_pixels_area_inside_an_edge(angle):
    n = np.array([np.cos(angle), np.sin(angle)])
    q = (np.stack(np.meshgrid(np.arange(400), np.arange(400)), -1) + 0.5) / 400 - 0.5
    for s in (-0.8, -0.6, -0.3, -0.05, 0.0, 0.1, 0.4, 0.65):
        area = float(np.mean(q @ n >= -s))  # a 400 x 400 grid of the pixel
        assert box_coverage(s, *n) == pytest.approx(area, abs=3e-3), s


def test_ocean_coverage_is_the_share_of_each_pixel_on_the_ocean():
    """Against 32 x 32 rays a pixel: the horizon and a rectangle's four sides, at grazing
    view (the far side runs along the horizon) and from above."""
    for cam, extent in ((CAMERAS["grazing"], (-10.0, -20.0, 10.0, 60.0)),
                        (CAMERAS["tilted"], (-12.0, 0.0, 4.0, 25.0)),
                        (CAMERAS["orthographic"], (-3.0, -4.0, 2.0, 3.0))):
        px, py = pixel_centres(cam)
        share, shift = ocean_coverage(*ray_frame(cam, px, py), extent)
        n = 32
        rays = 0.0
        for i in range(n):
            for j in range(n):
                r = pixel_rays(cam, px + (i + 0.5) / n - 0.5, py + (j + 0.5) / n - 0.5)
                rays = rays + (r.valid & in_extent(r.hit, extent))
        rays = rays / n**2
        edges = (rays > 0) & (rays < 1)
        assert edges.sum() > 40
        error = np.abs(share - rays)
        # one edge through a pixel: exact, to the grid's own 1/32; at the rectangle's
        # corners the edges' product approximates the area (0.17 seen at an acute one)
        assert np.percentile(error[edges], 90) < 1.0 / 32 and error.max() < 0.2
        assert error[edges].mean() < 0.015
        assert (share[~edges] == rays[~edges]).mean() > 0.995
        # a pixel covered in part but not at its centre is shaded at a point on the ocean
        centre = pixel_rays(cam, px, py)
        outside = (share > 0) & ~(centre.valid & in_extent(centre.hit, extent))
        assert outside.sum() > 5
        moved = pixel_rays(cam, px[outside] + shift[outside][:, 0],
                           py[outside] + shift[outside][:, 1])
        assert (moved.valid & in_extent(moved.hit, extent)).mean() > 0.95
