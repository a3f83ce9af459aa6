"""Water's Fresnel factor (core.optics) against Fresnel's equations through Snell's law."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from addon.core.optics import WATER_INDEX, fresnel_dielectric


def snell_fresnel(cos_i, n):
    """The mean of the s and p reflectances, with the transmitted angle from Snell's law."""
    sin_t = np.sqrt(1.0 - cos_i * cos_i) / n
    cos_t = np.sqrt(1.0 - sin_t * sin_t)
    r_s = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    r_p = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return 0.5 * (r_s * r_s + r_p * r_p)


@given(st.floats(0.0, 1.0), st.floats(1.01, 3.0))
def test_the_closed_form_is_the_mean_of_fresnels_s_and_p(cos_i, n):
    assert fresnel_dielectric(cos_i, n) == pytest.approx(snell_fresnel(cos_i, n), rel=1e-9,
                                                          abs=1e-12)


def test_water_reflects_two_percent_head_on_all_at_grazing_and_is_monotone():
    assert fresnel_dielectric(1.0) == pytest.approx(((WATER_INDEX - 1) / (WATER_INDEX + 1)) ** 2)
    assert fresnel_dielectric(0.0) == pytest.approx(1.0)
    c = np.linspace(0.0, 1.0, 1001)
    assert (np.diff(fresnel_dielectric(c)) < 0).all()
    # out of range cosines are clamped, as a facet facing away is handled by its caller
    assert fresnel_dielectric(-0.5) == fresnel_dielectric(0.0)
    assert fresnel_dielectric(1.5) == fresnel_dielectric(1.0)


def test_brewsters_angle_zeroes_the_p_reflectance():
    """At tan(theta) = n the p part vanishes: F is half the s reflectance there."""
    theta = np.arctan(WATER_INDEX)
    cos_i, cos_t = np.cos(theta), np.cos(np.pi / 2 - theta)
    r_s = (cos_i - WATER_INDEX * cos_t) / (cos_i + WATER_INDEX * cos_t)
    assert fresnel_dielectric(cos_i) == pytest.approx(0.5 * r_s * r_s, rel=1e-9)
