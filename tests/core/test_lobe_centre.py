"""method.lobe_centre: the lobe linearised where it meets the light (#25).

Where the lobe is much wider than the light, the table's blurred disk is the lobe's
density at the light times the disk.  The Gaussian slopes' own density of mirrored
directions there is known independently: the slope s* that mirrors the view into the
light (chosen first here, the light then placed at its mirror direction), the slopes'
normal density at s*, over the area the mirror map r(s) stretches a slope's unit square
into (its Jacobian by central differences of reflect(v, n(s))).  The lobe from
``lobe_centre`` must give exactly that density; the paper's lobe, linearised at the
mean slope, does not (at a grazing view the map's stretch changes threefold between the
mean and s*).
"""
import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from addon.core import rdf
from addon.core.geometry import (
    light_cone,
    normalize,
    pixel_centres,
    pixel_rays_of,
    ray_frame,
    reflect_dir,
)
from addon.core.method import (
    CENTRE_FROM,
    CENTRE_REACH_FULL,
    CENTRE_REACH_NONE,
    Settings,
    Shot,
    lobe_centre,
    lobe_target,
    render,
    shade_cell,
    within_reach,
)
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES, sun
from addon.core.table import load_table
from addon.core.waves import surface_normal


def mirror(incident, slopes):
    return reflect_dir(incident, surface_normal(slopes))


def tangent_basis(l):
    e1 = normalize(np.cross(l, [0.0, 0.0, 1.0]))
    return np.stack([e1, np.cross(l, e1)])


def plane_of(point, l, basis):
    """``point``'s true angle from l, in the direction the tangent plane gives it."""
    side = point - np.dot(point, l) * l
    length = np.linalg.norm(side)
    if length == 0.0:
        return np.zeros(2)
    return basis @ (np.arctan2(length, np.dot(point, l)) * side / length)


def gaussian(x, cov):
    return np.exp(-0.5 * x @ np.linalg.solve(cov, x)) / (2 * np.pi * np.sqrt(np.linalg.det(cov)))


def mirrored_density(incident, mean, slope_cov, s_star, basis):
    """The slopes' density of mirrored directions at r(s*), per steradian."""
    eps = 1e-6
    cols = [(mirror(incident, s_star + eps * e) - mirror(incident, s_star - eps * e)) / (2 * eps)
            for e in np.eye(2)]
    stretch = abs(np.linalg.det(basis @ np.stack(cols, -1)))
    return gaussian(s_star - mean, slope_cov) / stretch


def lobe_density(centre, jac, slope_cov, l, basis):
    m = basis @ jac
    return gaussian(-plane_of(centre, l, basis), m @ slope_cov @ m.T)


def case(grazing, azimuth, mean, s_star, spread, tilt):
    incident = np.array([np.cos(grazing) * np.cos(azimuth), np.cos(grazing) * np.sin(azimuth),
                         -np.sin(grazing)])
    rot = np.array([[np.cos(tilt), -np.sin(tilt)], [np.sin(tilt), np.cos(tilt)]])
    slope_cov = rot @ np.diag([spread, 0.5 * spread]) ** 2 @ rot.T
    return incident, np.asarray(mean), np.asarray(s_star), slope_cov


@settings(max_examples=60, deadline=None)
@given(st.floats(0.02, 1.2), st.floats(-1.0, 1.0), st.floats(-0.2, 0.2), st.floats(-0.2, 0.2),
       st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(0.03, 0.3), st.floats(0.0, 3.0))
def test_wide_lobe_has_the_mirrored_density_at_the_light(grazing, azimuth, mx, my, dx, dy,
                                                         spread, tilt):
    incident, mean, _s, slope_cov = case(grazing, azimuth, (mx, my), (0.0, 0.0), spread, tilt)
    s_star = mean + spread * np.array([dx, dy])  # within two of the lobe's widths
    light = mirror(incident, s_star)
    if light[2] < 0.02 or np.dot(normalize(light - incident), [0.0, 0.0, 1.0]) < 0.15:
        return  # a light below the horizon, or facets the centre hands back to the mean
    basis = tangent_basis(light)
    reflection = mirror(incident, mean)
    jacobian = rdf.rdf_jacobian(incident, mean)
    centre, jac = lobe_centre(incident, mean, reflection, jacobian, light, np.asarray(1e-6),
                              slope_cov)  # a light a millionth of the lobe
    exact = mirrored_density(incident, mean, slope_cov, s_star, basis)
    got = lobe_density(centre, jac, slope_cov, light, basis)
    assert got == pytest.approx(exact, rel=2e-4)


def test_the_paper_lobe_misses_that_density_at_a_grazing_view():
    """The same check on the mean's linearisation fails by tens of per cent: what the test
    above guards."""
    incident, mean, s_star, slope_cov = case(0.03, 0.1, (0.0, 0.02), (0.12, 0.05), 0.1, 0.4)
    light = mirror(incident, s_star)
    basis = tangent_basis(light)
    reflection, jacobian = mirror(incident, mean), rdf.rdf_jacobian(incident, mean)
    exact = mirrored_density(incident, mean, slope_cov, s_star, basis)
    paper = lobe_density(reflection, jacobian, slope_cov, light, basis)
    centre, jac = lobe_centre(incident, mean, reflection, jacobian, light, np.asarray(1e-6),
                              slope_cov)
    assert abs(paper / exact - 1.0) > 0.3
    assert lobe_density(centre, jac, slope_cov, light, basis) == pytest.approx(exact, rel=2e-4)


def test_narrow_lobe_keeps_the_mean():
    """A lobe much narrower than the light is linearised at its mean: the paper's."""
    rng = np.random.default_rng(4)
    incident = normalize(np.array([1.0, 0.2, -0.3]) + 0.05 * rng.normal(size=(50, 3)))
    slopes = 0.1 * rng.normal(size=(50, 2))
    reflection, jacobian = mirror(incident, slopes), rdf.rdf_jacobian(incident, slopes)
    light = normalize(reflection + 0.02 * rng.normal(size=(50, 3)))
    slope_cov = np.broadcast_to(1e-12 * np.eye(2), (50, 2, 2))
    centre, jac = lobe_centre(incident, slopes, reflection, jacobian, light, np.full(50, 0.01),
                              slope_cov)
    # the target moves by C (C + a2 I)^-1 d, a millionth of the light's offset here
    np.testing.assert_allclose(centre, reflection, atol=1e-9)
    np.testing.assert_allclose(jac, jacobian, atol=1e-7)


def test_steep_half_vector_hands_back_to_the_mean():
    """A light only facets steeper than acos(CENTRE_FROM) mirror the view into (here a
    light behind the viewer, low): the mean's linearisation, exactly."""
    incident = normalize(np.array([1.0, 0.0, -0.05]))
    slopes = np.array([0.05, 0.0])
    reflection, jacobian = mirror(incident, slopes), rdf.rdf_jacobian(incident, slopes)
    light = normalize(np.array([-1.0, 0.0, 0.02]))
    half = normalize(light - incident)
    assert half[2] < CENTRE_FROM
    centre, jac = lobe_centre(incident, slopes, reflection, jacobian, light, np.asarray(0.01),
                              0.01 * np.eye(2))
    np.testing.assert_array_equal(centre, reflection)
    np.testing.assert_array_equal(jac, jacobian)


@settings(max_examples=60, deadline=None)
@given(st.floats(0.0, 20.0), st.floats(0.0, 6.3), st.floats(1e-3, 1.0), st.floats(0.05, 1.0),
       st.floats(0.0, 3.0))
def test_reach_is_the_mahalanobis_distance(m, angle, spread, ratio, tilt):
    """within_reach against the distance computed through the inverse covariance: 1 up to
    CENTRE_REACH_FULL standard deviations, 0 past CENTRE_REACH_NONE, falling between."""
    rot = np.array([[np.cos(tilt), -np.sin(tilt)], [np.sin(tilt), np.cos(tilt)]])
    cov = rot @ np.diag([spread, ratio * spread]) ** 2 @ rot.T
    # an offset at exactly m standard deviations, along any direction
    offset = np.linalg.cholesky(cov) @ (m * np.array([np.cos(angle), np.sin(angle)]))
    assert np.sqrt(offset @ np.linalg.solve(cov, offset)) == pytest.approx(m, rel=1e-6,
                                                                          abs=1e-9)
    got = float(within_reach(offset, cov))
    if m < CENTRE_REACH_FULL * (1 - 1e-3):  # REACH_EPS moves m by at most 2e-4 here
        assert got == 1.0
    elif m > CENTRE_REACH_NONE * (1 + 1e-3):
        assert got == 0.0
    else:
        assert 0.0 <= got <= 1.0


def test_reach_of_a_degenerate_gaussian():
    """No spread: the mean itself is in reach, a slope a thousandth from it is not; a
    swell's spread along one direction reaches along it only."""
    assert within_reach(np.zeros(2), np.zeros((2, 2))) == 1.0
    assert within_reach(np.array([1e-3, 0.0]), np.zeros((2, 2))) == 0.0
    swell = np.diag([0.01, 0.0])
    assert within_reach(np.array([0.5, 0.0]), swell) == 1.0
    assert within_reach(np.array([0.0, 1e-3]), swell) == 0.0


def test_a_light_met_at_the_horizon_leaves_no_glow_along_it():
    """A sun 2 degrees wide, 1 degree up over the calm sea, its lowest point on the
    horizon: seen there, it asks for slopes 3 to 11 where the mean's spread is a tenth,
    and the lobe linearised that far put a line of glow along the horizon's row.
    Measured at 160x90 against a seeded reference (16^2 x 8 samples a lit pixel): the
    frame's light 1.207 of the reference's and relative L2 0.206, the horizon's row
    1.58 against 0.263, without the reach; 0.986, 0.077 and 0.248 with it."""
    scene = SCENES["calm"]()
    light = sun(1.0, azimuth_deg=7.0, diameter_deg=2.0)
    camera = scene.camera(160, 90)
    ref = reference(scene.waves, camera, light, scene.t0, scene.t1, spatial=16, temporal=8,
                    seed=0).coverage
    got = render(scene.waves, camera, light, scene.t0, scene.t1,
                 Settings("FULL_ELLIPTICAL"))["coverage"]
    horizon = int(np.nonzero(ref.sum(1) > 0)[0].max())  # the lit row nearest the horizon
    assert got[horizon].sum() == pytest.approx(ref[horizon].sum(), rel=0.15)
    assert got.sum() / ref.sum() == pytest.approx(1.0, abs=0.03)
    assert relative_l2(got, ref) < 0.1


def random_lobe(rng):
    """A reflection, the mirror's Jacobian at a grazing to steep view, a slope covariance
    from round to 30 times longer than wide, the view's spread and a light beside it."""
    grazing, azimuth = rng.uniform(0.01, 1.0), rng.uniform(-1.0, 1.0)
    incident = np.array([np.cos(grazing) * np.cos(azimuth),
                         np.cos(grazing) * np.sin(azimuth), -np.sin(grazing)])
    slopes = rng.normal(0.0, 0.1, 2)
    spread, ratio, tilt = rng.uniform(0.005, 0.2), rng.uniform(1 / 30, 1.0), rng.uniform(0, 3)
    rot = np.array([[np.cos(tilt), -np.sin(tilt)], [np.sin(tilt), np.cos(tilt)]])
    slope_cov = rot @ np.diag([spread, ratio * spread]) ** 2 @ rot.T
    reflection = mirror(incident, slopes)
    jacobian = rdf.rdf_jacobian(incident, slopes)
    view = tuple(rng.normal(0.0, rng.uniform(0.0, 0.02), 3) for _ in range(2))
    light = normalize(reflection + rng.normal(0.0, rng.uniform(0.001, 0.3), 3))
    a2 = 0.25 * rng.uniform(0.002, 0.05) ** 2
    return reflection, jacobian, slope_cov, view, light, a2


def lobe_in_plane(reflection, jacobian, slope_cov, view):
    """(basis, covariance): the lobe's covariance in the plane tangent at the reflection,
    in ``tangent_basis``'s frame, the view's spread a box pixel's (variance 1/12 a step),
    each by plain matrix products."""
    basis = tangent_basis(reflection)
    m = basis @ jacobian
    return basis, m @ slope_cov @ m.T + sum(np.outer(basis @ g, basis @ g) / 12.0 for g in view)


def test_the_target_is_the_mean_of_the_lobe_times_the_disk():
    """``lobe_target`` against the product of two Gaussians in the plane tangent at the
    reflection, in a basis of its own (``tangent_basis``, not the light's offset's) and
    by ``np.linalg.solve``: C (C + a2 I)^-1 d.  The part of the offset along the
    reflection keeps the trace's weight, as the isotropic target did."""
    rng = np.random.default_rng(7)
    for _ in range(300):
        reflection, jacobian, slope_cov, view, light, a2 = random_lobe(rng)
        basis, cov = lobe_in_plane(reflection, jacobian, slope_cov, view)
        sigma2 = 0.5 * np.trace(cov)
        d = light - reflection
        step = basis.T @ (cov @ np.linalg.solve(cov + a2 * np.eye(2), basis @ d))
        want = normalize(reflection + step + sigma2 / (sigma2 + a2) * np.dot(d, reflection)
                         * reflection)
        got = lobe_target(reflection, jacobian, slope_cov, view, light, a2)
        np.testing.assert_allclose(got, want, atol=1e-12)


def test_the_targets_plane_part_is_the_weighted_mean_of_the_lobe():
    """Monte Carlo, independently of any inverse: the lobe's points in the tangent plane
    (N(0, C) about the reflection), each weighted by the disk's Gaussian about the light,
    average to the target's offset in the plane, 5 x 10^5 points a lobe: within five of
    the weighted mean's own standard errors (the product's spread over the effective
    count of points)."""
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(40):
        reflection, jacobian, slope_cov, view, light, a2 = random_lobe(rng)
        basis, cov = lobe_in_plane(reflection, jacobian, slope_cov, view)
        offset = basis @ (light - reflection)
        x = rng.multivariate_normal(np.zeros(2), cov, 500_000)
        log_w = -0.5 * np.sum((x - offset) ** 2, -1) / a2
        w = np.exp(log_w - log_w.max())
        effective = w.sum() ** 2 / np.sum(w * w)
        if effective < 2000:
            continue  # too few effective points to say anything
        mc = (w[:, None] * x).sum(0) / w.sum()
        sigma2 = 0.5 * np.trace(cov)
        got = lobe_target(reflection, jacobian, slope_cov, view, light, a2)
        # the target is r (1 + w (d . r)) + the plane's part, normalised
        radial = 1.0 + sigma2 / (sigma2 + a2) * np.dot(light - reflection, reflection)
        plane = basis @ got * radial / np.dot(got, reflection)
        # the weighted mean's own error: the product's spread over the effective count
        product = cov @ np.linalg.solve(cov + a2 * np.eye(2), a2 * np.eye(2))
        assert np.linalg.norm(plane - mc) < 5.0 * np.sqrt(np.trace(product) / effective)
        checked += 1
    assert checked >= 8


def test_a_round_lobe_keeps_the_trace_target():
    """For C = sigma2 I the target is 0.12.5's, (sigma2 l + a2 r) normalised."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        reflection, jacobian, _cov, _view, light, a2 = random_lobe(rng)
        basis = tangent_basis(reflection)
        m = basis @ jacobian
        sigma2 = rng.uniform(1e-6, 1e-2)
        round_cov = sigma2 * np.linalg.inv(m.T @ m)  # m round_cov m^T = sigma2 I
        got = lobe_target(reflection, jacobian, round_cov, None, light, a2)
        np.testing.assert_allclose(got, normalize(sigma2 * light + a2 * reflection),
                                   atol=1e-10)


def low_dusk():
    """The dusk's sphere light lowered to z = 4 m, its disk on the horizon: its far
    reflection, 80 to 240 m out, is seen as grazing as the light comes in."""
    scene = SCENES["dusk"]()
    return dataclasses.replace(scene, light=dataclasses.replace(
        scene.light, position=(300.0, -20.0, 4.0)))


def test_a_long_lobe_beside_the_light_takes_its_own_gaussians_light():
    """Seen grazing, the lobe is long in elevation and tens of times narrower in azimuth,
    and the low light beside it is met by the facets across it.  Each of the low dusk's
    far rows (one instant, one cell a pixel, no view spread) against that pixel's own
    slope Gaussian mirrored exactly (10^5 draws a pixel): measured 0.997 to 1.017 with
    the product's target; 1.11 to 1.20 with the trace's (0.12.5), which moved the
    target across the lobe's narrow side all the way to the light's centre."""
    scene = low_dusk()
    camera = scene.camera(240, 135)
    px, py = pixel_centres(camera)
    rays = pixel_rays_of(ray_frame(camera, px, py))
    waves = scene.waves.subset(np.argsort(scene.waves.wavenumber, kind="stable"))
    settings = Settings("FULL_ELLIPTICAL", refine=1, view_spread=False, early_out=False)
    shot = Shot(waves, scene.light, scene.t1, scene.t1, settings,
                load_table(settings.table_shape), None, tuple(camera.position[:2]))
    rng = np.random.default_rng(0)
    cols = np.arange(116, 131)
    for row in (72, 73, 74, 75):
        sub = type(rays)(**{n: getattr(rays, n)[row, cols]
                            for n in ("origin", "direction", "hit", "dpdx", "dpdy")},
                         valid=rays.valid[row, cols])
        out = shade_cell(shot, sub)
        lobe = out["lobe"]
        normal = normalize(lobe.reflections[-1] - lobe.incident)
        mean = -normal[:, :2] / normal[:, 2:]
        light, alpha = light_cone(scene.light, sub.hit, 1.0)
        exact = 0.0
        for p in range(len(cols)):
            s = rng.multivariate_normal(mean[p], lobe.slope_cov[p], 100_000)
            r = mirror(np.broadcast_to(lobe.incident[p], (len(s), 3)), s)
            exact += np.mean((np.arccos(np.clip(r @ light[p], -1.0, 1.0)) < alpha[p])
                             & (r[:, 2] > 0.0))
        assert exact > 0.3  # lit: several pixels of the row
        assert out["coverage"].sum() / exact == pytest.approx(1.0, abs=0.03)


def test_the_low_dusk_lights_what_the_reference_does():
    """The same frame whole, at the bake's defaults, against a seeded reference of 64^2 x
    8 samples a lit pixel: measured the frame's light 1.006 of the reference's and
    relative L2 0.152 (0.12.5: 1.051 and 0.163; two seeds of the reference agree to
    0.0002 in light)."""
    scene = low_dusk()
    camera = scene.camera(240, 135)
    args = (scene.waves, camera, scene.light, scene.t0, scene.t1)
    ref = reference(*args, spatial=64, temporal=8, seed=0).coverage
    got = render(*args, Settings("FULL_ELLIPTICAL"))["coverage"]
    assert (ref > 0.01).sum() >= 200
    assert got.sum() / ref.sum() == pytest.approx(1.0, abs=0.02)
    assert relative_l2(got, ref) < 0.158
