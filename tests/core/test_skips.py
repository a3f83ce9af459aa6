"""Every skip of the method keeps the image: toggled one at a time on every scene."""

from dataclasses import replace

import numpy as np
import pytest

from addon.core import Settings, rdf, render
from addon.core.geometry import Light
from addon.core.reference import reference
from addon.core.scenes import SCENES, sun

SIZE = (96, 54)


@pytest.mark.parametrize("mode", ["FULL", "FULL_ELLIPTICAL"])
@pytest.mark.parametrize("name", sorted(SCENES))
def test_each_skip_keeps_the_image(name, mode):
    """The image with every skip on, against each skip off in turn."""
    scene = SCENES[name]()
    cam = scene.camera(*SIZE)
    on = Settings(mode)
    a = render(scene.waves, cam, scene.light, scene.t0, scene.t1, on)
    for skip in ("early_out", "cull"):
        b = render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                   replace(on, **{skip: False}))
        # the early-out drops the table's tail beyond 5 sigma (exp(-12.5) = 4e-6)
        np.testing.assert_allclose(a["coverage"], b["coverage"], rtol=0, atol=1e-5,
                                   err_msg=skip)
        np.testing.assert_allclose(a["glint"], b["glint"], rtol=0, atol=1e-5, err_msg=skip)


@pytest.mark.parametrize("name", ["calm", "glitter"])
def test_the_early_out_fires_where_the_light_is_out_of_reach(name):
    """What the early-out leaves out (``skipped``) is where the full evaluation finds no
    light: the whole lobe on most of the calm sea's blurred pixels, the table lookup on
    most of the open sea (its lobes, a third of a radian wide, rarely clear the first
    bound: README, skips)."""
    from addon.core.method import SKIPPED_LOBE, SKIPPED_LOOKUP, SKIPPED_NONE
    scene = SCENES[name]()
    cam = scene.camera(*SIZE)
    out = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings("FULL_ELLIPTICAL"))
    lit = render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                 Settings("FULL_ELLIPTICAL", early_out=False))
    sea = out["alpha"] > 0
    assert np.all(lit["skipped"][sea] == SKIPPED_NONE)
    for stage in (SKIPPED_LOOKUP, SKIPPED_LOBE):
        where = sea & (out["skipped"] == stage)
        assert lit["coverage"][where].max(initial=0.0) <= 1e-5, stage
        assert np.all(out["coverage"][where] == 0.0)
    blurred = sea & (lit["variance"] > 0)
    if name == "calm":
        assert (out["skipped"][blurred] == SKIPPED_LOBE).mean() > 0.5
        assert np.all(out["variance"][out["skipped"] == SKIPPED_LOBE] == 0.0)
    else:
        assert (out["skipped"][sea] >= SKIPPED_LOOKUP).mean() > 0.8


@pytest.mark.parametrize("edge", ["cut", "sharp"])
def test_the_band_edges_bound_every_waves_frequency(edge):
    """Past the cut every wave aliases fully (weight 0), up to the sharp edge every wave
    is wholly point-sampled (weight 1), in any direction: the edges are 2 pi hi over the
    footprint's smallest singular value and 2 pi lo over its largest (checked against an
    SVD)."""
    scene = SCENES["glitter"]()
    from addon.core.geometry import pixel_rays
    rays = pixel_rays(scene.camera(*SIZE))
    v = rays.valid
    jac = np.stack([rays.dpdx[v][:, :2], rays.dpdy[v][:, :2]], -1)  # columns dP/dx, dP/dy
    singular = np.linalg.svd(jac, compute_uv=False)
    if edge == "cut":
        k_edge = rdf.cut_wavenumber(rays.dpdx[v], rays.dpdy[v])
        np.testing.assert_allclose(k_edge, 2 * np.pi * rdf.NYQUIST_HI / singular[:, -1],
                                   rtol=1e-6)
    else:
        k_edge = rdf.sharp_wavenumber(rays.dpdx[v], rays.dpdy[v])
        np.testing.assert_allclose(k_edge, 2 * np.pi * rdf.NYQUIST_LO / singular[:, 0],
                                   rtol=1e-6)
    theta = np.random.default_rng(0).uniform(0, 2 * np.pi, 64)
    k = np.stack([np.cos(theta), np.sin(theta)], -1)  # unit wavevectors
    freq = rdf.screen_frequency(k, rays.dpdx[v], rays.dpdy[v]) * k_edge[:, None]  # (P, 64)
    if edge == "cut":
        assert freq.min() >= rdf.NYQUIST_HI * (1 - 1e-6)
    else:
        assert freq.max() <= rdf.NYQUIST_LO * (1 + 1e-6)
        assert np.all(rdf.nyquist_weight(freq * (1 - 1e-9)) == 1.0)


def test_most_of_the_open_seas_waves_take_the_loops_cheap_run_at_720p():
    scene = SCENES["glitter"]()
    from addon.core.geometry import pixel_rays
    rays = pixel_rays(scene.camera(1280, 720))
    v = rays.valid
    n_sharp = np.searchsorted(np.sort(scene.waves.wavenumber),
                              rdf.sharp_wavenumber(rays.dpdx[v], rays.dpdy[v]))
    assert n_sharp.mean() > 0.5 * len(scene.waves)


def test_the_suffix_is_the_covariance_of_the_waves_past_the_cut():
    scene = SCENES["glitter"]()
    w = scene.waves
    suffix = rdf.aliasing_suffix(w.k, w.amplitude)
    i = 20
    expect = sum(0.5 * a * a * np.outer(k, k) for k, a in zip(w.k[i:], w.amplitude[i:],
                                                            strict=True))
    np.testing.assert_allclose(rdf.sym2(*suffix[i]), expect, rtol=1e-12)
    assert not suffix[-1].any()


def test_culling_stops_the_loop_early_on_the_open_sea():
    scene = SCENES["glitter"]()
    from addon.core.geometry import pixel_rays
    rays = pixel_rays(scene.camera(*SIZE))
    v = rays.valid
    cut = rdf.cut_wavenumber(rays.dpdx[v], rays.dpdy[v])
    live = np.searchsorted(np.sort(scene.waves.wavenumber), cut)
    assert live.mean() < 0.6 * len(scene.waves)  # well under two thirds of the waves a pixel


@pytest.mark.parametrize("light", [
    sun(-3.0, diameter_deg=1.2),
    Light("POINT", (50.0, 0.0, -5.0), 2.0, (1.0, 1.0, 1.0)),
])
def test_a_light_below_the_horizon_gives_no_glint(light):
    scene = replace(SCENES["glitter"](), light=light)
    cam = scene.camera(*SIZE)
    assert light.below_horizon
    out = render(scene.waves, cam, light, scene.t0, scene.t1, Settings("FULL_ELLIPTICAL"))
    assert out["coverage"].max() == 0.0
    ref = reference(scene.waves, cam, light, scene.t0, scene.t1, spatial=8, temporal=2,
                    replicas=1, pilot=4)
    assert ref.coverage.max() == 0.0  # the brute force agrees: the skip is exact
    # without the skip the horizon's cut (method.horizon_share) leaves the frame all but
    # dark (measured peaks: 0 for the sun, 2.7e-5 for the point light); without either
    # the method's wide lobes leak light from under the sea (0.022 and 0.14)
    cut = render(scene.waves, cam, light, scene.t0, scene.t1,
                 Settings("FULL_ELLIPTICAL", hidden_light=False))
    assert cut["coverage"].max() < 1e-4
    leak = render(scene.waves, cam, light, scene.t0, scene.t1,
                  Settings("FULL_ELLIPTICAL", hidden_light=False, horizon=False))
    assert leak["coverage"].max() > 0.01


def test_a_sun_just_touching_the_horizon_still_glints():
    assert not sun(-0.2, diameter_deg=1.2).below_horizon  # its upper rim is above
    assert not Light("POINT", (50.0, 0.0, -1.0), 2.0).below_horizon
