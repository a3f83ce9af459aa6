"""Lit pixels cut into cells (method.refine_cells): the cut's geometry against closed
forms and an SVD, the blend's continuity, and the gain against the brute-force reference."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from addon.core import Camera, Settings, Waves, rdf, render
from addon.core.geometry import normalize, pixel_rays, reflect_dir
from addon.core.method import REFINE_FROM, REFINE_FULL, refine_weight
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES
from addon.core.waves import surface_normal, wave_slopes

finite = st.floats(-50.0, 50.0, allow_nan=False)

WIDE = np.array([np.inf])  # a lobe wider than any light: the sweep alone counts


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
    with pytest.raises(ValueError, match="between 1 and 32"):
        Settings("FULL_ELLIPTICAL", refine=0).validate()
    with pytest.raises(ValueError, match="between 1 and 32"):
        Settings("FULL_ELLIPTICAL", refine=33).validate()
    Settings("FULL_ELLIPTICAL", refine=32).validate()
    assert Settings("FULL_ELLIPTICAL").refine_across == 4
    assert Settings("FULL_ELLIPTICAL", refine=4).refine_across == 1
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


def _traced(waves, cam, px, py, e, view):
    """Over the waves' phases, the largest rate at which the mirror reflection turns per
    pixel step along the screen direction e (central differences of reflections traced
    through the pixel: the view's own turn with ``view``, else the centre's ray held),
    and half the largest angle between two of the centre's reflections (the swing)."""
    h = 1e-4
    rate, centres = 0.0, []
    centre = pixel_rays(cam, np.array([px]), np.array([py]))
    for shift in np.linspace(0.0, 2 * np.pi, 64, endpoint=False):
        moved = Waves.from_lists(waves.amplitude, waves.wavelength, waves.direction,
                                 waves.phase + shift)
        ends = []
        for sign in (-1.0, 0.0, 1.0):
            ray = pixel_rays(cam, np.array([px + sign * h * e[0]]),
                             np.array([py + sign * h * e[1]]))
            direction = ray.direction if view else centre.direction
            normal = surface_normal(wave_slopes(moved, ray.hit[..., 0], ray.hit[..., 1], 0.0))
            ends.append(reflect_dir(normalize(direction), normal)[0])
        rate = max(rate, float(np.linalg.norm(ends[2] - ends[0]) / (2 * h)))
        centres.append(ends[1])
    centres = np.array(centres)
    swing = 0.5 * np.arccos(np.clip(centres @ centres.T, -1.0, 1.0)).max()
    return rate, swing


@pytest.mark.parametrize("wavelength, direction", [(1.2, 0.7), (0.4, 0.3)])
def test_the_cell_count_follows_the_reflections_sweep_across_the_pixel(wavelength, direction):
    """``rdf.cell_counts`` against reflections traced through the pixel: a wave asks for
    the cells that bring its largest sweep across one cell (its rate per pixel step,
    from central differences over its phases) within the sweep allowed of the light,
    along the cut axis and across it; a wave whose whole swing stays within the sweep
    allowed asks for none."""
    cam = Camera.looking_at((0.0, 0.0, 4.0), (30.0, 2.0, 0.0), np.radians(40), 96, 54)
    px, py = 40.5, 14.5
    ray = pixel_rays(cam, np.array([px]), np.array([py]))
    zero = np.zeros((1, 3))
    axis = rdf.refine_axis(ray.dpdx, ray.dpdy)
    across = np.stack([-axis[:, 1], axis[:, 0]], -1)
    waves = Waves.from_lists([2e-3], [wavelength], [direction])
    slopes = wave_slopes(waves, ray.hit[..., 0], ray.hit[..., 1], 0.0)
    jac_r = rdf.rdf_jacobian(normalize(ray.direction), slopes)
    (rate_e, swing), (rate_p, _) = (_traced(waves, cam, px, py, e[0], view=False)
                                    for e in (axis, across))

    def counts(alpha):
        n, m = rdf.cell_counts(waves.k, waves.amplitude, jac_r, ray.dpdx, ray.dpdy, zero, zero,
                               axis, np.array([alpha]), 1000, 1000, WIDE)
        return int(n[0]), int(m[0])

    def traced_count(rate, alpha):
        need = rate / (rdf.REFINE_SWEEP * alpha)
        return {int(np.ceil(need * (1 - 2e-3))), int(np.ceil(need * (1 + 2e-3)))}

    # a light whose radius makes the count along the axis 37.4: away from an integer
    alpha = rate_e / (37.4 * rdf.REFINE_SWEEP)
    assert counts(alpha)[0] == 38 and counts(alpha)[1] in traced_count(rate_p, alpha)
    # the whole swing (twice the swing) just past the sweep allowed: it still asks
    alpha = 1.9 * swing / rdf.REFINE_SWEEP
    n, m = counts(alpha)
    assert n in traced_count(rate_e, alpha) and m in traced_count(rate_p, alpha)
    assert n > 1  # these waves' phase turns by more than 1.9 radians a pixel step
    # within it: none
    assert counts(2.1 * swing / rdf.REFINE_SWEEP) == (1, 1)


FLAT_MIRROR_PIXEL = (160.5, 60.5)  # the pixel centre of flat_mirror_pixel


def flat_mirror_pixel():
    """(camera, ray, g_x, g_y, axis) of one pixel 2 m above a flat mirror at 320x180: its
    ray, the view's spread (``rdf.view_spread``) and the cut axis."""
    cam = Camera.looking_at((0.0, 0.0, 2.0), (40.0, 0.0, 0.0), np.radians(30), 320, 180)
    px, py = FLAT_MIRROR_PIXEL
    ray = pixel_rays(cam, np.array([px]), np.array([py]))
    normal = np.array([[0.0, 0.0, 1.0]])
    distance = np.linalg.norm(ray.hit - ray.origin, axis=-1, keepdims=True)
    g_x, g_y = rdf.view_spread(normalize(ray.direction), normal, ray.dpdx, ray.dpdy, distance)
    return cam, ray, g_x, g_y, rdf.refine_axis(ray.dpdx, ray.dpdy)


def test_the_cell_count_follows_the_views_own_turn():
    """On a flat mirror only the view ray turns across the pixel: the count is its rate
    per pixel step (central differences of the reflected rays) over the sweep allowed,
    within the most asked for."""
    cam, ray, g_x, g_y, axis = flat_mirror_pixel()
    px, py = FLAT_MIRROR_PIXEL
    across = np.stack([-axis[:, 1], axis[:, 0]], -1)
    flat = Waves.empty()
    rates = [_traced(Waves.from_lists([0.0], [1.0], [0.0]), cam, px, py, e[0], view=True)[0]
             for e in (axis, across)]
    alpha = np.radians(1.1)
    jac_r = np.zeros((1, 3, 2))
    n, m = rdf.cell_counts(flat.k, flat.amplitude, jac_r, ray.dpdx, ray.dpdy, g_x, g_y, axis,
                           np.array([alpha]), 1000, 1000, WIDE)
    for count, rate in zip((n[0], m[0]), rates, strict=True):
        need = rate / (rdf.REFINE_SWEEP * alpha)
        assert count == int(np.ceil(need)) or abs(need - round(need)) < 1e-3
    n, m = rdf.cell_counts(flat.k, flat.amplitude, jac_r, ray.dpdx, ray.dpdy, g_x, g_y, axis,
                           np.array([alpha * 1e-3]), 5, 2, WIDE)
    assert (n[0], m[0]) == (5, 4)  # capped: across, twice the most (the sweep stays wide)
    n, m = rdf.cell_counts(flat.k, flat.amplitude, jac_r, ray.dpdx, ray.dpdy, g_x, g_y, axis,
                           np.array([alpha * 1e-3]), 5, 2, WIDE, wide=False)
    assert (n[0], m[0]) == (5, 2)  # the ablation's switch: the cap itself
    # where each of the most cells across would still sweep past WIDE_SWEEP light radii,
    # as many as bring it there, up to twice as many: the traced rate across over the
    # radius, against WIDE_SWEEP x 2 cells
    edge = rates[1] / (rdf.WIDE_SWEEP * 2)
    for radius, most in ((1.01 * edge, 2), (0.99 * edge, 3), (0.6 * edge, 4), (0.3 * edge, 4)):
        _n, m = rdf.cell_counts(flat.k, flat.amplitude, jac_r, ray.dpdx, ray.dpdy, g_x, g_y,
                                axis, np.array([radius]), 5, 2, WIDE)
        assert m[0] == most


def test_a_sharp_lobe_asks_for_its_floor_of_cells_each_way():
    """Where the whole pixel's lobe is narrower than the light (its variance under
    ``SHARP_LOBE`` radii squared), the rim is an edge the cells' Gaussians round off:
    at least the most along over ``SHARP_SHARES`` each way, across beyond its own most;
    a lobe just wider asks only for the sweep's counts, and a sweep that asks for more
    keeps them."""
    _cam, ray, g_x, g_y, axis = flat_mirror_pixel()
    flat, jac_r = Waves.empty(), np.zeros((1, 3, 2))
    alpha = np.radians(1.1)

    def counts(trace, radius=alpha, most=(32, 4)):
        n, m = rdf.cell_counts(flat.k, flat.amplitude, jac_r, ray.dpdx, ray.dpdy, g_x, g_y,
                               axis, np.array([radius]), *most, np.array([trace]))
        return int(n[0]), int(m[0])

    swept = counts(np.inf)
    assert max(swept) < 8  # the sweep alone asks for few here
    edge = (rdf.SHARP_LOBE * alpha) ** 2
    least = tuple(int(32 // share) for share in rdf.SHARP_SHARES)
    assert least == (16, 8)
    assert counts(rdf.view_trace(g_x, g_y)[0]) == least  # across beyond its most, 4
    assert counts(0.99 * edge) == least and counts(1.01 * edge) == swept
    # a 3D view's 4 cells: 2 x 1 under a light the sweep asks for no cut of
    assert counts(np.inf, radius=10.0 * alpha, most=(4, 1)) == (1, 1)
    assert counts(0.0, radius=10.0 * alpha, most=(4, 1)) == (2, 1)
    # a light far smaller: the sweep asks for more than the floor, and gets it
    n, m = counts(0.0, radius=alpha / 20.0)
    assert n > 16 and m == 8


def test_the_cells_keep_within_llvmpipes_loop_budget():
    """rdf.passes_within_budget against a search of every grid: the counts it keeps run
    within the budget (the whole pixel, a coarse run a cell at most, the cells, each pass
    with its waves), are left alone wherever they already fit, and lose cells across
    before any along."""
    for waves in (1, 32, 209, 210, 256, 388, 389, 512, 1024):
        passes = rdf.most_passes(waves)
        steps = passes * (waves + rdf.PASS_STEPS) + waves + rdf.FIXED_STEPS
        assert steps <= rdf.LOOP_BUDGET < steps + waves + rdf.PASS_STEPS
        n, m = np.meshgrid(np.arange(1, 65), np.arange(1, 17), indexing="ij")
        kept_n, kept_m = rdf.passes_within_budget(n, m, waves)
        assert (1 + kept_n * (kept_m + 1) <= passes).all()
        fits = 1 + n * (m + 1) <= passes
        assert np.array_equal(kept_n[fits], n[fits]) and np.array_equal(kept_m[fits], m[fits])
        assert (kept_m <= m).all() and (kept_n <= n).all() and (kept_m >= 1).all()
        # along is cut only where even one cell across would not fit
        cut = kept_n < n
        assert (kept_m[cut] == 1).all() and (1 + n[cut] * 2 > passes).all()
    # the bake's 32 x 4 up to 388 waves, every count up to 209 (the docstring's figures)
    assert rdf.passes_within_budget(np.array(32), np.array(4), 388) == (32, 4)
    assert rdf.passes_within_budget(np.array(32), np.array(8), 209) == (32, 8)
    assert rdf.passes_within_budget(np.array(32), np.array(8), 210) != (32, 8)
