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
from addon.core.method import CENTRE_FROM, lobe_centre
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
                              np.asarray(1e-6))  # a light a millionth of the lobe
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
                              np.asarray(1e-6))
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
                              light, np.full(50, 0.01))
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
                              np.asarray(0.01))
    np.testing.assert_array_equal(centre, reflection)
    np.testing.assert_array_equal(jac, jacobian)
