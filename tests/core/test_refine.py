"""Lit pixels cut into cells (method.refine_cells): the cut's geometry against closed
forms and an SVD, the blend's continuity, and the gain against the brute-force reference."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from addon.core import Settings, rdf, render
from addon.core.method import REFINE_FROM, REFINE_FULL, refine_weight
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES

finite = st.floats(-50.0, 50.0, allow_nan=False)


def footprint(values):
    """(dpdx, dpdy) with z components, from four numbers."""
    a, b, c, d = values
    return np.array([a, c, 0.3]), np.array([b, d, -0.2])


@settings(max_examples=200, deadline=None)
@given(st.tuples(finite, finite, finite, finite))
@example((0.0, 0.0, 0.0, 2.085327735393451e-81))  # J^T J's squares underflowed: |axis| 0.989
@example((3e-200, 1e-200, -2e-200, 5e-200))
def test_the_cut_axis_is_the_footprints_largest_singular_vector(values):
    dpdx, dpdy = footprint(values)
    jac = np.array([dpdx[:2], dpdy[:2]]).T  # columns dP/dx, dP/dy
    _u, s, vt = np.linalg.svd(jac)
    axis = rdf.refine_axis(dpdx, dpdy)
    assert np.linalg.norm(axis) == pytest.approx(1.0)
    if s[0] - s[1] > 1e-3 * s[0] and s[0] > 1e-6:
        assert abs(axis @ vt[0]) == pytest.approx(1.0, abs=1e-6)
        # the stretch along it is the largest singular value
        assert np.linalg.norm(jac @ axis) == pytest.approx(s[0], rel=1e-6)


@pytest.mark.parametrize("scale", [1e-150, 1e-30, 1e30, 1e170])
def test_the_cut_axis_does_not_depend_on_the_footprints_scale(scale):
    """Squared, a footprint this small or large under- or overflows (1e170 squared is
    inf); scaled to its largest entry first, it gives the axis of the unit-sized one."""
    dpdx, dpdy = np.array([0.3, -0.1, 0.2]), np.array([0.05, 0.4, -0.1])
    np.testing.assert_allclose(rdf.refine_axis(scale * dpdx, scale * dpdy),
                               rdf.refine_axis(dpdx, dpdy), rtol=1e-12, atol=1e-15)


def test_a_round_footprint_is_cut_along_the_screens_y_axis():
    """Looking straight down no axis stands out; float32 and float64 rounding would pick
    different ones (the GLSL twin then disagreed by 0.7 in coverage)."""
    axis = rdf.refine_axis(np.array([0.02, 0.0, 0.0]), np.array([0.0, 0.02 * (1 + 1e-5), 0.0]))
    np.testing.assert_array_equal(axis, [0.0, 1.0])


@pytest.mark.parametrize("cells", [1, 2, 3, 4, 8])
def test_cells_keep_the_pixels_second_moments(cells):
    """Cell q is the pixel's box squeezed by 1/n along the axis e and centred at o_q e:
    the mixture of the n cells has the box's covariance I/12 (in pixels), and the cell's
    footprint is J times that squeeze."""
    rng = np.random.default_rng(cells)
    theta = rng.uniform(0, 2 * np.pi)
    e = np.array([np.cos(theta), np.sin(theta)])
    squeeze = np.eye(2) - (1.0 - 1.0 / cells) * np.outer(e, e)
    offsets = rdf.cell_offset(np.arange(cells), cells)
    mixture = np.mean([np.outer(o * e, o * e) + squeeze @ squeeze.T / 12.0 for o in offsets],
                      axis=0)
    np.testing.assert_allclose(mixture, np.eye(2) / 12.0, atol=1e-15)
    assert offsets.mean() == pytest.approx(0.0, abs=1e-15)
    dpdx, dpdy = rng.normal(size=3), rng.normal(size=3)
    jac = np.stack([dpdx, dpdy], -1)  # (3, 2)
    sx, sy = rdf.cell_footprint(dpdx, dpdy, e, cells)
    np.testing.assert_allclose(np.stack([sx, sy], -1), jac @ squeeze, atol=1e-14)


def test_axis_aligned_cells_tile_the_pixel():
    cells = 4
    offsets = rdf.cell_offset(np.arange(cells), cells)
    edges = np.concatenate([offsets - 0.5 / cells, offsets[-1:] + 0.5 / cells])
    np.testing.assert_allclose(np.diff(edges[:-1]), 1.0 / cells)
    np.testing.assert_allclose(offsets + 0.5 / cells, (np.arange(cells) + 1) / cells - 0.5)
    assert edges[0] == -0.5 and edges[-1] == pytest.approx(0.5)


def test_the_blend_is_continuous_and_bounded():
    c = np.linspace(0.0, 2.0 * REFINE_FULL, 2001)
    w = refine_weight(c)
    assert w[c <= REFINE_FROM].max() == 0.0 and w[c >= REFINE_FULL].min() == 1.0
    assert np.all(np.diff(w) >= 0.0)
    assert np.abs(np.diff(w)).max() <= (c[1] - c[0]) / (REFINE_FULL - REFINE_FROM) + 1e-12


@pytest.mark.parametrize("name, most", [("calm", 0.6), ("moving_light", 0.55)])
def test_cells_bring_the_few_wave_seas_closer_to_the_reference(name, most):
    """Where a pixel holds part of one period of a few waves, their slope distribution is
    no Gaussian; cut into cells, those waves go back to the point-sampled band (measured
    at 160x90: calm 0.53 -> 0.29, moving light 0.61 -> 0.29; at 320x180 in the bench)."""
    scene = SCENES[name]()
    cam = scene.camera(160, 90)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=32, temporal=8,
                    floor=12)
    errors = {cells: relative_l2(render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                                        Settings("FULL_ELLIPTICAL", refine=cells))["coverage"],
                                 ref.coverage) for cells in (1, 4)}
    assert errors[4] <= most * errors[1], errors
    assert ref.noise < 0.1


def test_only_lit_pixels_are_cut():
    """A pixel the whole pixel's lobe leaves dark keeps its coverage, bit for bit."""
    scene = SCENES["glitter"]()
    cam = scene.camera(96, 54)
    uncut = render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                   Settings("FULL_ELLIPTICAL", refine=1))
    one = uncut["coverage"]
    four = render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                  Settings("FULL_ELLIPTICAL"))["coverage"]
    # the coverage is premultiplied by the ocean's share of the pixel (the horizon's)
    dark = one <= REFINE_FROM * uncut["alpha"]
    np.testing.assert_array_equal(four[dark], one[dark])
    assert (four[~dark] != one[~dark]).mean() > 0.9
    assert np.all((four >= 0.0) & (four <= 1.0))


def test_the_cell_count_is_validated():
    with pytest.raises(ValueError, match="between 1 and 16"):
        Settings("FULL_ELLIPTICAL", refine=0).validate()
    assert Settings("FULL").refine_cells == 1 and Settings("OFF", refine=4).refine_cells == 1


def test_a_cells_ray_is_the_ray_through_its_centre_with_the_footprint_given():
    """geometry.pixel_ray (a cell's ray: 2 unprojections) against pixel_rays' 6: the same
    origin, direction, hit and validity, and the footprint passed in."""
    from addon.core.geometry import pixel_ray, pixel_rays
    cam = SCENES["grazing"]().camera(64, 36)
    rng = np.random.default_rng(7)
    px, py = rng.uniform(0, 64, 200), rng.uniform(0, 36, 200)
    shift = rng.uniform(-0.5, 0.5, (2, 200))
    whole = pixel_rays(cam, px, py)
    cell = pixel_rays(cam, px + shift[0], py + shift[1])
    ray = pixel_ray(cam, px + shift[0], py + shift[1], whole.dpdx, whole.dpdy)
    for name in ("origin", "direction", "hit"):
        np.testing.assert_allclose(getattr(ray, name), getattr(cell, name), rtol=1e-12,
                                   atol=1e-12)
    np.testing.assert_array_equal(ray.valid, cell.valid)
    assert ray.dpdx is whole.dpdx and ray.dpdy is whole.dpdy
