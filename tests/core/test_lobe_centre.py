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
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from addon.core import rdf
from addon.core.geometry import normalize, reflect_dir
from addon.core.method import (
    CENTRE_FROM,
    CENTRE_REACH_FULL,
    CENTRE_REACH_NONE,
    Settings,
    lobe_centre,
    render,
    within_reach,
)
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES, sun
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
    sigma2 = 0.5 * np.trace(jacobian @ slope_cov @ jacobian.T)
    centre, jac = lobe_centre(incident, mean, reflection, jacobian, np.asarray(sigma2), light,
                              np.asarray(1e-6), slope_cov)  # a light a millionth of the lobe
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
    sigma2 = np.asarray(0.5 * np.trace(jacobian @ slope_cov @ jacobian.T))
    exact = mirrored_density(incident, mean, slope_cov, s_star, basis)
    paper = lobe_density(reflection, jacobian, slope_cov, light, basis)
    centre, jac = lobe_centre(incident, mean, reflection, jacobian, sigma2, light,
                              np.asarray(1e-6), slope_cov)
    assert abs(paper / exact - 1.0) > 0.3
    assert lobe_density(centre, jac, slope_cov, light, basis) == pytest.approx(exact, rel=2e-4)


def test_narrow_lobe_keeps_the_mean():
    """A lobe much narrower than the light is linearised at its mean: the paper's."""
    rng = np.random.default_rng(4)
    incident = normalize(np.array([1.0, 0.2, -0.3]) + 0.05 * rng.normal(size=(50, 3)))
    slopes = 0.1 * rng.normal(size=(50, 2))
    reflection, jacobian = mirror(incident, slopes), rdf.rdf_jacobian(incident, slopes)
    light = normalize(reflection + 0.02 * rng.normal(size=(50, 3)))
    centre, jac = lobe_centre(incident, slopes, reflection, jacobian, np.full(50, 1e-16),
                              light, np.full(50, 0.01),
                              np.broadcast_to(0.01 * np.eye(2), (50, 2, 2)))
    np.testing.assert_allclose(centre, reflection, atol=1e-9)
    np.testing.assert_allclose(jac, jacobian, atol=1e-9)


def test_steep_half_vector_hands_back_to_the_mean():
    """A light only facets steeper than acos(CENTRE_FROM) mirror the view into (here a
    light behind the viewer, low): the mean's linearisation, exactly."""
    incident = normalize(np.array([1.0, 0.0, -0.05]))
    slopes = np.array([0.05, 0.0])
    reflection, jacobian = mirror(incident, slopes), rdf.rdf_jacobian(incident, slopes)
    light = normalize(np.array([-1.0, 0.0, 0.02]))
    half = normalize(light - incident)
    assert half[2] < CENTRE_FROM
    centre, jac = lobe_centre(incident, slopes, reflection, jacobian, np.asarray(0.1), light,
                              np.asarray(0.01), 0.01 * np.eye(2))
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
