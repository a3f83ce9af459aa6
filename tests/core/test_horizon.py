"""method.horizon_share: only the part of a light above the horizon lights the sea.

A reflection leaves the sea upwards, so where a light's disk reaches below the horizon
(a setting sun, a sphere light that dips under the sea plane) the reference, the
supersampler and Cycles see none of that part.  ``horizon_share`` gives the share of a
lobe's mass on the disk that lies above the horizon; here it is checked against the
closed forms of its two limits and against Monte Carlo between them, and the whole
frame against the brute-force reference.
"""
import dataclasses

import numpy as np
import pytest

from addon.core import arc
from addon.core.geometry import Light
from addon.core.method import (
    Settings,
    _disk_band,
    _horizon_frame,
    horizon_share,
    render,
    swept_share,
    visible_share,
)
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES, sun
from addon.core.table import normal_cdf


def segment_share(horizon, radius=1.0):
    """The share of a disk's area above the line y = horizon (a circular segment)."""
    h = np.clip(horizon / radius, -1.0, 1.0)
    return (np.arccos(h) - h * np.sqrt(1.0 - h * h)) / np.pi


def monte_carlo_share(x0, y0, sx, sy, horizon, radius, n=400_000, seed=0):
    rng = np.random.default_rng(seed)
    x = x0 + sx * rng.standard_normal(n)
    y = y0 + sy * rng.standard_normal(n)
    on_disk = x * x + y * y <= radius * radius
    return (on_disk & (y > horizon)).sum() / on_disk.sum(), on_disk.mean()


@pytest.mark.parametrize("horizon", [-0.9, -0.5, 0.0, 0.3, 0.7, 0.95])
def test_a_lobe_much_wider_than_the_light_sees_the_visible_segment(horizon):
    got = horizon_share(0.1, -0.2, 300.0, 200.0, horizon, 1.0)
    assert got == pytest.approx(segment_share(horizon), abs=2e-3)


@pytest.mark.parametrize("y0, sy", [(0.3, 0.01), (0.02, 0.05), (-0.4, 0.1), (0.5, 0.002)])
def test_a_lobe_much_narrower_than_the_light_keeps_its_own_mass_above(y0, sy):
    horizon = 0.0
    got = horizon_share(0.2, y0, 0.01, sy, horizon, 1.0)
    assert got == pytest.approx(float(normal_cdf((y0 - horizon) / sy)), abs=2e-3)


# between the limits, and off the disk's centre: lobes a tenth of the light to twice
# it, round and long, each with at least a percent of its mass on the disk.  The chords'
# 8 Gauss-Legendre nodes on either side of the horizon were measured within 0.0056 of 2
# million samples over the 300 random lobes of a hundredth to 30 light radii with that
# much on the disk (within 0.024 with 8 nodes over the whole band instead)
BETWEEN = [(0.0, 0.0, 0.5, 0.5, 0.0), (0.3, -0.2, 0.3, 0.8, -0.4), (-0.6, 0.4, 1.0, 0.3, 0.2),
           (0.2, -0.9, 0.2, 0.2, -0.5), (1.2, 0.0, 0.6, 1.5, 0.1), (0.0, 0.5, 2.0, 0.1, 0.6),
           (0.5, -0.5, 0.1, 1.0, -0.7), (-0.3, 1.1, 0.8, 0.8, 0.5)]


@pytest.mark.parametrize("x0, y0, sx, sy, horizon", BETWEEN)
def test_the_share_matches_monte_carlo_between_the_limits(x0, y0, sx, sy, horizon):
    expected, on_disk = monte_carlo_share(x0, y0, sx, sy, horizon, 1.0)
    assert on_disk > 0.01
    assert horizon_share(x0, y0, sx, sy, horizon, 1.0) == pytest.approx(expected, abs=0.01)


def test_no_spread_is_the_side_of_the_centre():
    assert horizon_share(0.1, 0.2, 0.0, 0.0, 0.0, 1.0) == 1.0
    assert horizon_share(0.1, -0.2, 0.0, 0.0, 0.0, 1.0) == 0.0
    # a lobe whose reach misses the disk keeps the side of its centre too
    assert horizon_share(5.0, -0.2, 0.1, 0.1, 0.0, 1.0) == 0.0


def test_the_shares_plane_is_the_lights_gnomonic_one():
    """A light 0.5 degrees up and 1 degree in radius: a point reflection just above the
    horizon counts and one just below it does not, wherever across the disk it lies."""
    e, alpha = np.radians(0.5), np.radians(1.0)
    light = np.array([np.cos(e), 0.0, np.sin(e)])
    for side in (-0.6, 0.0, 0.6):
        for z, share in ((1e-4, 1.0), (-1e-4, 0.0)):
            q = np.array([np.cos(side * alpha), np.sin(side * alpha), z])
            q /= np.linalg.norm(q)
            point = (np.zeros((2, 2)), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
            assert visible_share(q, light, alpha, point) == share


def test_which_lights_cross_the_horizon():
    assert sun(0.2, diameter_deg=0.53).crosses_horizon
    assert not sun(0.3, diameter_deg=0.53).crosses_horizon
    below = sun(-0.3, diameter_deg=0.53)  # wholly below: no glint at all (below_horizon)
    assert below.crosses_horizon and below.below_horizon
    assert Light("POINT", (300.0, 0.0, 3.0), 4.0).crosses_horizon
    assert not Light("POINT", (300.0, 0.0, 5.0), 4.0).crosses_horizon
    # a light that sets within the shutter
    assert Light("POINT", (300.0, 0.0, 5.0), 4.0, position_end=(300.0, 0.0, 3.0)).crosses_horizon


@pytest.mark.parametrize("elevation, light, error", [(0.5, 0.02, 0.10), (0.0, 0.02, 0.11)])
def test_a_sun_across_the_horizon_lights_what_the_reference_does(elevation, light, error):
    """A sun 2 degrees wide half a degree up and on the horizon, over the calm sea at
    160x90, against a seeded reference (16^2 x 8 samples a lit pixel). Measured: the
    frame's light 0.999 and 0.996 of the reference's, relative L2 0.082 and 0.096;
    without the cut 1.202 and 1.871, 0.257 and 0.907 (and 2.56 and 5.20, 1.34 and 3.03,
    before the lobe centre's reach)."""
    scene = dataclasses.replace(SCENES["calm"](), light=sun(elevation, azimuth_deg=7.0,
                                                            diameter_deg=2.0))
    camera = scene.camera(160, 90)
    ref = reference(scene.waves, camera, scene.light, scene.t0, scene.t1, spatial=16,
                    temporal=8, seed=0).coverage
    got = render(scene.waves, camera, scene.light, scene.t0, scene.t1,
                 Settings("FULL_ELLIPTICAL"))["coverage"]
    whole = render(scene.waves, camera, scene.light, scene.t0, scene.t1,
                   Settings("FULL_ELLIPTICAL", horizon=False))["coverage"]
    assert (ref > 0.01).sum() > 40
    assert got.sum() / ref.sum() == pytest.approx(1.0, abs=light)
    assert relative_l2(got, ref) < error
    assert whole.sum() / ref.sum() > 1.15  # what the cut is for


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_the_visible_arc_is_the_arc_above_the_horizon():
    """``arc.visible_arc_fraction`` against 20,001 points along each arc: the share of
    them in the light's cone and above z = 0, over arcs up to a half turn that cross the
    horizon, lie above or below it, and lights across it."""
    rng = np.random.default_rng(3)
    n = 400
    r0 = unit(rng.normal(size=(n, 3)) * [1.0, 1.0, 0.2])
    r1 = unit(rng.normal(size=(n, 3)) * [1.0, 1.0, 0.2])
    axis, theta = arc.arc_from_endpoints(r0, r1)
    # the light near each arc's middle, a little off it, 1 to 30 degrees wide
    mid = arc.rotate_about(r0, axis, theta * rng.uniform(0.2, 0.8, n))
    light = unit(mid + rng.normal(scale=0.1, size=(n, 3)))
    alpha = np.radians(rng.uniform(0.5, 15.0, n))
    got = arc.visible_arc_fraction(r0, axis, theta, light, alpha)
    s = np.linspace(0.0, 1.0, 20_001)
    points = arc.rotate_about(r0[:, None], axis[:, None], theta[:, None] * s)
    inside = np.sum(points * light[:, None], -1) >= np.cos(alpha)[:, None]
    want = (inside & (points[..., 2] > 0)).mean(-1)
    assert np.abs(got - want).max() < 2e-4
    # the cases are there: arcs cut by the horizon where they meet the light, wholly
    # above it, and wholly below it
    whole = arc.arc_fraction(r0, axis, theta, light, alpha)
    assert ((want > 0.01) & (want < whole - 0.01)).sum() > 20
    assert ((np.abs(want - whole) < 2e-4) & (whole > 0.01)).sum() > 20
    assert ((want == 0) & (whole > 0.01)).sum() > 20
    # a point arc: its side
    point = arc.visible_arc_fraction(light * [1, 1, -1], axis, 0.0, light * [1, 1, -1], alpha)
    assert np.all(point == (light[:, 2] < 0))


def swept_by_quadrature(q_a, axis_q, theta_q, light, alpha, cov, nodes=256):
    """The swept lobe's share the long way: the lobe's masses on the disk above the
    horizon and on all of it (``_disk_band``), summed over points all along the arc."""
    above = whole = 0.0
    for f in (np.arange(nodes) + 0.5) / nodes:
        q = arc.rotate_about(q_a, axis_q, f * theta_q)
        _, x0, y0, horizon, radius, across, up = _horizon_frame(q, light, alpha)
        basis = np.stack([np.cross(axis_q, q), axis_q], -1)  # (..., 3, 2)
        sx, sy = (np.sqrt(np.einsum("...i,...ij,...j->...", w, cov, w))
                  for w in (np.einsum("...k,...ki->...i", v, basis) for v in (across, up)))
        top = radius + 8 * sy
        cut = np.clip(horizon, -top, top)
        up_mass = _disk_band(cut, top, x0, y0, sx, sy, radius) / sy  # the Gaussian's scale
        above = above + up_mass
        whole = whole + up_mass + _disk_band(-top, cut, x0, y0, sx, sy, radius) / sy
    return above / whole


def test_a_lobe_swept_along_a_long_arc_takes_the_share_of_its_whole_sweep():
    """``method.swept_share``: a lobe a third to twice the light's radius, swept up
    through a light on the horizon along arcs of 1 to 8 light radii.  Against the same
    lobe's masses summed over 256 points of the arc, measured: off by 0.058 on average
    and 0.18 at most, where the share at the arc's midpoint alone (0.12.4's) is off by
    0.102 and 0.45.  The box's Gaussian is an approximation; Gauss-Legendre over the
    reach (each node a share) is off by 0.048, 0.019 and 0.010 on average with 2, 3 and
    4 nodes, but by 0.71, 0.29 and 0.33 at most.  A zero arc is the lobe's own share."""
    rng = np.random.default_rng(5)
    n = 200
    alpha = np.full(n, np.radians(0.5))
    light = unit(np.stack([np.ones(n), np.zeros(n), np.tan(alpha * rng.uniform(-0.6, 0.6, n))], -1))
    # arcs through the light's disk, mostly up and down, starting 1 to 4 radii below it
    tilt = rng.uniform(-0.5, 0.5, n)
    direction = unit(np.stack([np.zeros(n), np.sin(tilt), np.cos(tilt)], -1))
    length = alpha * rng.uniform(1.0, 8.0, n)
    start = rng.uniform(0.2, 0.8, n) * length
    q_a = unit(light - start[:, None] * direction + alpha[:, None] * rng.uniform(-0.5, 0.5, (n, 1))
               * np.cross(direction, light))
    q_b = unit(q_a + length[:, None] * direction)
    axis_q, theta_q = arc.arc_from_endpoints(q_a, q_b)
    h, u0, _ = arc.arc_coordinates(q_a, axis_q, theta_q, light)
    s = alpha[:, None] * rng.uniform(0.3, 2.0, (n, 2))
    cov = np.zeros((n, 2, 2))
    cov[:, 0, 0], cov[:, 1, 1] = s[:, 0] ** 2, s[:, 1] ** 2
    got = swept_share(q_a, axis_q, theta_q, h, u0, light, alpha, cov)
    want = swept_by_quadrature(q_a, axis_q, theta_q, light, alpha, cov)
    midpoint = visible_share(unit(q_a + q_b), light, alpha, (cov, np.cross(axis_q, unit(q_a + q_b)),
                                                             axis_q))
    assert np.abs(got - want).mean() < 0.07 and np.abs(got - want).max() < 0.2
    assert np.abs(midpoint - want).mean() > 0.09  # what the sweep is for
    zero = swept_share(q_a, axis_q, np.zeros(n), h, u0, light, alpha, cov)
    own = visible_share(q_a, light, alpha, (cov, np.cross(axis_q, q_a), axis_q))
    np.testing.assert_allclose(zero, own, atol=1e-12)


@pytest.mark.parametrize("elevation, error", [(0.2, 0.055), (0.1, 0.07)])
def test_the_suns_own_disk_on_the_horizon_lights_what_the_reference_does(elevation, error):
    """The sun's 0.53 degrees 0.2 and 0.1 degrees up over the calm sea at 320x180, where
    the shutter sweeps each reflection over several of the disk's widths, against a seeded
    reference of 64^2 x 8 samples a lit pixel (seed 0).  Measured: the frame's light 0.984
    and 0.988 of the reference's, relative L2 0.049 and 0.062; with the share at each
    arc's midpoint (0.12.4) at 0.2 degrees 0.957 and 0.067."""
    scene = dataclasses.replace(SCENES["calm"](), light=sun(elevation, azimuth_deg=7.0))
    camera = scene.camera(320, 180)
    args = (scene.waves, camera, scene.light, scene.t0, scene.t1)
    ref = reference(*args, spatial=64, temporal=8, seed=0).coverage
    got = render(*args, Settings("FULL_ELLIPTICAL"))["coverage"]
    assert scene.light.crosses_horizon and (ref > 0.01).sum() >= 20
    assert got.sum() / ref.sum() == pytest.approx(1.0, abs=0.025)
    assert relative_l2(got, ref) < error
