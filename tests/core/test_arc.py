"""The analytic arc fraction against dense sampling of the same rotation."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from addon.core.arc import (
    arc_coordinates,
    arc_fraction,
    arc_from_endpoints,
    equidistant_ends,
    relative_to_light,
    rotate_about,
)

unit = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: 0.1 < np.linalg.norm(v)).map(lambda v: np.array(v) / np.linalg.norm(v))


def sampled_fraction(r0, axis, theta, light, alpha, n=200_001):
    s = (np.arange(n) + 0.5) / n
    r = rotate_about(np.broadcast_to(r0, (n, 3)), np.broadcast_to(axis, (n, 3)), s * theta)
    return np.mean(np.arccos(np.clip(r @ light, -1, 1)) <= alpha)


def perpendicular_axis(r0, v):
    a = np.cross(r0, v)
    return a / np.linalg.norm(a)


@settings(max_examples=150, deadline=None)
@given(unit, unit, unit, st.floats(0.001, 1.5), st.floats(0.0, 3.0 * np.pi))
def test_matches_dense_sampling_for_any_sweep(r0, v, light, alpha, theta):
    assume(np.linalg.norm(np.cross(r0, v)) > 1e-3)
    axis = perpendicular_axis(r0, v)
    got = arc_fraction(r0, axis, theta, light, alpha)
    if theta < 1e-6:
        assert got == float(r0 @ light >= np.cos(alpha))
        return
    assert got == pytest.approx(sampled_fraction(r0, axis, theta, light, alpha), abs=2e-5)


@settings(max_examples=80, deadline=None)
@given(unit, unit, unit, st.floats(0.001, 0.5))
def test_endpoints_give_the_shortest_arc(r0, r1, light, alpha):
    axis, theta = arc_from_endpoints(r0, r1)
    assert 0 <= theta <= np.pi
    np.testing.assert_allclose(rotate_about(r0, axis, theta), r1, atol=1e-9)
    got = arc_fraction(r0, axis, theta, light, alpha)
    assert 0.0 <= got <= 1.0


def test_equal_vectors_are_a_point_test():
    r = np.array([0.0, 0.6, 0.8])
    axis, theta = arc_from_endpoints(r, r)
    assert theta == 0.0
    assert np.isfinite(axis).all()
    assert arc_fraction(r, axis, theta, r, 0.01) == 1.0
    off = rotate_about(r, axis, 0.02)
    assert arc_fraction(r, axis, theta, off, 0.01) == 0.0


def test_antiparallel_vectors_sweep_a_half_circle():
    r0 = np.array([0.0, 0.0, 1.0])
    axis, theta = arc_from_endpoints(r0, -r0)
    assert theta == pytest.approx(np.pi)
    assert abs(axis @ r0) < 1e-12 and np.linalg.norm(axis) == pytest.approx(1.0)
    np.testing.assert_allclose(rotate_about(r0, axis, theta), -r0, atol=1e-12)
    light = rotate_about(r0, axis, 1.0)  # on the chosen half circle
    assert arc_fraction(r0, axis, theta, light, 0.1) == pytest.approx(0.2 / np.pi)


def test_tangent_cone_is_continuous_and_zero_at_tangency():
    r0, axis = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    alpha = 0.05
    def at(h):
        light = np.array([np.cos(0.3) * np.cos(h), np.sin(0.3) * np.cos(h), np.sin(h)])
        return arc_fraction(r0, axis, 0.6, light, alpha)
    assert at(alpha) == 0.0
    assert at(alpha + 1e-9) == 0.0
    assert 0 < at(alpha - 1e-6) < 2 * np.sqrt(2 * alpha * 1e-6) / 0.6 * 1.01  # sqrt onset
    half = np.sqrt(alpha**2 - (alpha * 0.6) ** 2)
    assert at(alpha * 0.6) == pytest.approx(2 * half / 0.6, rel=1e-3)


def test_zero_shutter_and_more_than_a_full_turn():
    r0, axis = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    light = np.array([0.0, 1.0, 0.0])
    assert arc_fraction(r0, axis, 0.0, light, 0.2) == 0.0
    # 2.5 turns: each turn spends 2 * 0.2 rad in the light
    theta = 5 * np.pi
    expected = (2 * 2 * 0.2 + 0.4) / theta
    assert arc_fraction(r0, axis, theta, light, 0.2) == pytest.approx(expected)


def test_lights_wider_than_a_hemisphere():
    r0, axis = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    assert arc_fraction(r0, axis, np.pi, np.array([0, 0, 1.0]), np.pi / 2 + 0.01) == 1.0
    light = np.array([-1.0, 0, 0])
    got = arc_fraction(r0, axis, np.pi, light, 2.0)
    assert got == pytest.approx(sampled_fraction(r0, axis, np.pi, light, 2.0), abs=1e-5)


def test_relative_frame_keeps_the_light_still():
    rng = np.random.default_rng(2)
    l0 = np.array([0.0, 0.8, 0.6])
    l1 = rotate_about(l0, np.array([1.0, 0, 0]), 0.05)
    r1 = rng.normal(size=3)
    r1 /= np.linalg.norm(r1)
    moved = relative_to_light(r1, l0, l1)
    assert moved @ l0 == pytest.approx(r1 @ l1)
    np.testing.assert_allclose(relative_to_light(l1, l0, l1), l0, atol=1e-12)


def test_arc_coordinates_locate_the_light():
    r0, axis = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    h0, phi = 0.01, 0.4
    light = np.array([np.cos(phi) * np.cos(h0), np.sin(phi) * np.cos(h0), np.sin(h0)])
    h, u0, u1 = arc_coordinates(r0, axis, 1.0, light)
    assert h == pytest.approx(h0)
    assert u0 == pytest.approx(-phi)
    assert u1 == pytest.approx(1.0 - phi)


def test_float32_inputs_stay_finite():
    rng = np.random.default_rng(0)
    r = rng.normal(size=(1000, 3)).astype(np.float32)
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    axis, theta = arc_from_endpoints(r, np.roll(r, 1, axis=0))
    got = arc_fraction(r, axis, theta, r[::-1], np.float32(1e-4))
    assert np.isfinite(got).all() and (got >= 0).all() and (got <= 1).all()


@settings(max_examples=150, deadline=None)
@given(unit, unit, unit, st.floats(0.0, 3.0))
def test_equidistant_ends_lie_at_the_arcs_true_distances(r0, v, light, theta):
    """Each end of the table's segment lies as far from the light's centre as the arc's
    end does on the sphere (its angle, from the end rotated there), in the direction the
    tangent plane gives it."""
    assume(np.linalg.norm(np.cross(r0, v)) > 1e-3)
    axis = perpendicular_axis(r0, v)
    h, u0, u1 = arc_coordinates(r0, axis, theta, light)
    p0, p1 = equidistant_ends(h, u0, u1)
    for p, r, u in ((p0, r0, u0), (p1, rotate_about(r0, axis, theta), u1)):
        angle = np.arctan2(np.linalg.norm(np.cross(r, light)), r @ light)
        assert np.linalg.norm(p) == pytest.approx(angle, abs=1e-9)
        planar = np.array([u, -h])
        if np.linalg.norm(planar) > 1e-6:
            np.testing.assert_allclose(p / np.linalg.norm(p), planar / np.linalg.norm(planar),
                                       atol=1e-9)


def test_equidistant_ends_keep_small_lights_planar_and_float32_exact():
    """A sun's width from the light the map is the plane's to a part in 1e5, and float32
    gives the float64 distance to its own precision (1 - cos h cos u would not)."""
    h, u = np.meshgrid(np.linspace(-5e-3, 5e-3, 21), np.linspace(-5e-3, 5e-3, 21))
    p, _ = equidistant_ends(h, u, u)
    np.testing.assert_allclose(p, np.stack([u, -h], -1), rtol=1e-5, atol=1e-12)
    p32, _ = equidistant_ends(h.astype(np.float32), u.astype(np.float32),
                              u.astype(np.float32))
    assert p32.dtype == np.float32
    np.testing.assert_allclose(p32, p, rtol=1e-6, atol=1e-12)
    assert np.all(equidistant_ends(np.zeros(1), np.zeros(1), np.zeros(1))[0] == 0.0)
