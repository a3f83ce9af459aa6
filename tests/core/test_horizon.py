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

from addon.core.geometry import Light
from addon.core.method import Settings, horizon_share, render, visible_share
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
            assert visible_share(q, light, alpha, None) == share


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
