"""The line-integral table against direct numerical integration, and its cache.

Measured accuracy (this file's hypothesis sweep, 1e-3 < alpha < 0.2 rad, blur
sigma from 0.035 to 3 alpha, inputs out of range on both sides, and a scan of
the rim h in [0.8, 1.2] alpha): the table's fraction is within 4e-3 of direct
integration, about 2e-4 on average.

The hard-disk level (sigma = 0) is exact in u at an h node, but between two
nodes the chord's end, sqrt(1 - h^2), moves by up to dh h / sqrt(1 - h^2) (dh one
h cell, alpha / 64) and the interpolation blends the two ends: the covered
length is off by up to a quarter of that, and at the rim, h = alpha, the chord
is interpolated over one h cell.  The method never relies on that level alone:
below ``method.BLEND_SIGMA`` of blur it fades into the exact arc integral.
"""

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from addon.core import table as tbl
from addon.core.table import (
    blurred_disk,
    compute_table,
    erfc,
    line_integral,
    load_table,
    table_lookup,
)

TOL = 4e-3


def direct_blurred_disk(rho, sigma, n=500):
    """C by midpoint quadrature over the unit disk in polar coordinates."""
    r = (np.arange(n) + 0.5) / n
    phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2 * np.pi
    rr, pp = np.meshgrid(r, phi, indexing="ij")
    rho = np.atleast_1d(rho)[:, None, None]
    g = np.exp(-((rr * np.cos(pp) - rho) ** 2 + (rr * np.sin(pp)) ** 2) / (2 * sigma**2))
    return (g * rr).sum(axis=(1, 2)) / (2 * np.pi * sigma**2) * (1 / n) * (np.pi / n)


def direct_fraction(h, u0, u1, sigma, n=400):
    """Time fraction in the unit disk along the segment, with no table.

    The integrand is ``blurred_disk``, itself checked above against polar
    quadrature and the Rayleigh closed form.
    """
    if sigma == 0.0:
        half = math.sqrt(max(1.0 - h * h, 0.0))
        lo, hi = min(u0, u1), max(u0, u1)
        if hi - lo < 1e-12:
            return float(h * h + u0 * u0 < 1)
        return max(0.0, min(hi, half) - max(lo, -half)) / (hi - lo)
    u = u0 + (u1 - u0) * (np.arange(n) + 0.5) / n
    return float(blurred_disk(np.sqrt(h * h + u * u), sigma).mean())


@pytest.fixture(scope="module")
def values():
    return load_table().values


def test_erfc_matches_the_standard_library():
    xs = np.linspace(-6, 6, 2001)
    expected = np.array([math.erfc(x) for x in xs])
    np.testing.assert_allclose(erfc(xs), expected, rtol=1.2e-7, atol=1e-300)


@pytest.mark.parametrize("rho,sigma", [(0.0, 0.05), (0.9, 0.05), (1.1, 0.2), (0.5, 1.0),
                                       (3.0, 2.0)])
def test_blurred_disk_matches_polar_quadrature(rho, sigma):
    assert blurred_disk(rho, sigma) == pytest.approx(direct_blurred_disk(rho, sigma)[0],
                                                     abs=2e-4)


@pytest.mark.parametrize("sigma", [0.003, 0.01, 0.1, 0.7, 4.0])
def test_blurred_disk_at_the_centre_is_the_rayleigh_cdf(sigma):
    assert blurred_disk(0.0, sigma) == pytest.approx(1 - math.exp(-0.5 / sigma**2), abs=1e-7)


def test_large_blur_tends_to_disk_area_times_density():
    sigma = 50.0
    assert blurred_disk(0.0, sigma) == pytest.approx(1 / (2 * sigma**2), rel=1e-3)


@settings(max_examples=120, deadline=None)
@given(st.floats(0, 2.5), st.floats(-3.5, 3.5), st.floats(-3.5, 3.5),
       st.sampled_from([0.035, 0.1, 0.4, 1.0, 3.0]), st.floats(1e-3, 0.2))
def test_line_integral_matches_direct_integration(values, h, u0, u1, sigma, alpha):
    if abs(u1 - u0) < 0.05:  # the static limit is covered below
        u1 = u0 + 0.05
    got = float(line_integral(values, h * alpha, u0 * alpha, u1 * alpha,
                              (sigma * alpha) ** 2, alpha))
    assert got == pytest.approx(direct_fraction(h, u0, u1, sigma), abs=TOL)


@pytest.mark.parametrize("sigma", [0.035, 0.05, 0.1, 0.2, 0.5])
@pytest.mark.parametrize("half_length", [0.0, 0.3])
def test_rim_scan(values, sigma, half_length):
    """The worst place for a table: across the rim of a barely blurred disk."""
    hs = np.linspace(0.8, 1.2, 81)
    got = line_integral(values, hs * 0.01, -half_length * 0.01 + 0 * hs,
                        half_length * 0.01 + 0 * hs, (sigma * 0.01) ** 2, 0.01)
    want = [direct_fraction(h, -half_length, half_length, sigma) if half_length else
            blurred_disk(h, sigma) for h in hs]
    np.testing.assert_allclose(got, want, atol=TOL + 1e-3 * (half_length == 0))


@settings(max_examples=80, deadline=None)
@given(st.floats(0, 2.5), st.floats(-3.5, 3.5), st.floats(0.05, 3.0), st.floats(1e-3, 0.2))
@example(0.09375, 0.0, 0.99609375, 0.125)  # an end half a u cell past the chord's end
def test_hard_disk_level_away_from_its_rim(values, h, u0, length, alpha):
    """Exact at the h nodes; between them the two nodes' chord ends are blended, which
    misplaces the end by at most a quarter of their spread (module docstring).  A
    segment's end within one u cell of the chord's end is interpolated across the kink
    there (F's slope falls from 1 to 0): off by at most a quarter of that cell."""
    if 0.9 < h <= 1.0:
        h = 0.9
    got = float(line_integral(values, h * alpha, u0 * alpha, (u0 + length) * alpha, 0.0, alpha))
    dh = 2.0 / (values.shape[1] - 1)  # one h cell, in light radii
    du = 2.0 / (values.shape[2] - 1)  # one u cell inside the disk, in light radii
    slope = h / math.sqrt(1.0 - h * h) if h < 1.0 else 0.0
    tol = 1e-3 + 0.25 * dh * slope / length  # the chord's end, blended over one cell
    # the two h nodes' chord ends lie within dh * slope of this h's
    chord = math.sqrt(1.0 - h * h) if h < 1.0 else 0.0
    kinks = sum(abs(abs(u) - chord) < du + dh * slope for u in (u0, u0 + length)) if h < 1.0 else 0
    tol += kinks * 0.25 * du / length
    assert got == pytest.approx(direct_fraction(h, u0, u0 + length, 0.0), abs=tol)


def test_static_limit_is_the_blurred_disk(values):
    for rho, sigma in [(0.3, 0.1), (1.0, 0.3), (2.0, 1.0)]:
        got = float(line_integral(values, rho * 0.01, 0.0, 0.0, (sigma * 0.01) ** 2, 0.01))
        assert got == pytest.approx(blurred_disk(rho, sigma), abs=TOL)


def test_out_of_range_inputs_clamp_to_the_right_limits(values):
    far = line_integral(values, 1e3, -1e4, 1e4, 1e-8, 1e-3)
    assert float(far) < 1e-12
    # sigma -> infinity: the light's share of an infinitely wide lobe is zero
    assert float(line_integral(values, 0.0, -1e-3, 1e-3, 1e30, 1e-3)) < 1e-6
    # alpha -> 0 with no blur: a zero-area light is never hit
    assert float(line_integral(values, 0.0, -1.0, 1.0, 0.0, 0.0)) < 1e-8
    # huge segment through the centre: the disk takes 2 alpha of its length
    got = float(line_integral(values, 0.0, -1.0, 1.0, 0.0, 1e-3))
    assert got == pytest.approx(2e-3 / 2.0, rel=0.02)
    arr = line_integral(values, np.array([np.inf, -1e9]), np.array([-np.inf, 0]),
                        np.array([np.inf, 1e9]), np.array([np.inf, 0]), np.array([1e-3, 1e-3]))
    assert np.isfinite(arr).all() and (arr >= 0).all() and (arr <= 1).all()


def test_lookup_is_exact_at_nodes_and_trilinear_between():
    rng = np.random.default_rng(0)
    vals = rng.random((3, 4, 5)).astype(np.float32)
    assert table_lookup(vals, 1 / 3, 0.5, 0.5) == pytest.approx(vals[1, 1, 2], abs=1e-6)
    # halfway between two nodes along each axis: the mean of the 8 corners
    got = table_lookup(vals, 0.5, 0.125, 0.25)
    assert got == pytest.approx(vals[0:2, 1:3, 0:2].mean(), abs=1e-6)
    assert table_lookup(vals, 0.5, -0.125, 0.25) == pytest.approx(-got)  # odd in x_u
    assert table_lookup(vals, 7.0, -9.0, -3.0) == pytest.approx(-vals[0, -1, -1])


def test_cache_round_trip_and_recovery(tmp_path, monkeypatch):
    monkeypatch.setattr(tbl, "_MEMO", {})
    shape = (5, 6, 9)
    first = load_table(shape, tmp_path)
    files = list(tmp_path.glob("line_table_v*"))
    assert len(files) == 1 and "5x6x9" in files[0].name
    assert not list(tmp_path.glob("*.tmp"))
    monkeypatch.setattr(tbl, "_MEMO", {})
    np.testing.assert_array_equal(load_table(shape, tmp_path).values, first.values)
    files[0].write_bytes(b"not a numpy file")
    monkeypatch.setattr(tbl, "_MEMO", {})
    np.testing.assert_array_equal(load_table(shape, tmp_path).values, compute_table(shape).values)


def test_the_cache_is_keyed_on_the_code_that_computes_it(monkeypatch):
    key = tbl.cache_key((5, 6, 9))
    assert tbl.code_digest() in key
    original = tbl._level
    changed = lambda *args, **kwargs: original(*args, **kwargs)  # noqa: E731  (new source)
    monkeypatch.setattr(tbl, "_level", changed)
    tbl.code_digest.cache_clear()
    try:
        assert tbl.cache_key((5, 6, 9)) != key
    finally:
        monkeypatch.setattr(tbl, "_level", original)
        tbl.code_digest.cache_clear()
    assert tbl.cache_key((5, 6, 9)) == key


def test_the_cached_default_table_is_what_the_code_computes(values):
    """Slices of the table in use (loaded from the cache when one exists) against the
    same levels computed afresh: a stale cache would show here."""
    n_s, n_h, n_u = tbl.DEFAULT_SHAPE
    x_h, x_u = np.linspace(0.0, 1.0, n_h), np.linspace(0.0, 1.0, n_u)
    for i in (0, n_s // 3, n_s - 1):
        fresh = tbl._level(i / (n_s - 1), x_h, x_u).astype(np.float32)
        np.testing.assert_array_equal(values[i], fresh)


def test_table_is_float32_and_finite(values):
    assert values.dtype == np.float32 and values.shape == tbl.DEFAULT_SHAPE
    assert np.isfinite(values).all()
    assert (np.diff(values, axis=2) >= -1e-6).all()  # F grows along the line


@pytest.mark.heavy(65)  # seconds under make test (tests/conftest.py)
def test_eight_bit_filter_weights_leave_the_image_alone(monkeypatch):
    """The GLSL's table lookup is the sampler's trilinear filter; a GPU rounds its
    sub-texel weights to 8 bits (llvmpipe does not).  Emulated here on every benchmark
    scene, that moves a pixel's coverage by at most 1.3e-4 (measured at 320x180)."""
    from addon.core import Settings, render
    from addon.core.scenes import SCENES

    def eight_bit(values, x_h, x_u, s):
        n_s, n_h, n_u = values.shape
        f32 = np.float32
        coords = []
        for x, n in ((s, n_s), (x_h, n_h), (np.abs(x_u), n_u)):
            f = np.clip(np.asarray(x, f32), f32(0), f32(1)) * f32(n - 1)
            i = np.minimum(np.floor(f), f32(n - 2)).astype(np.int32)
            coords.append((i, (np.round((f - i) * 256) / 256).astype(f32)))
        (i_s, w_s), (i_h, w_h), (i_u, w_u) = coords
        result = 0.0
        for ds, dh, du in np.ndindex(2, 2, 2):
            w = ((w_s if ds else 1 - w_s) * (w_h if dh else 1 - w_h)
                 * (w_u if du else 1 - w_u))
            result = result + w * values[i_s + ds, i_h + dh, i_u + du]
        return np.where(np.asarray(x_u) < 0, -1.0, 1.0) * result

    for name in sorted(SCENES):
        scene = SCENES[name]()
        cam = scene.camera(96, 54)
        args = (scene.waves, cam, scene.light, scene.t0, scene.t1, Settings("FULL_ELLIPTICAL"))
        a = render(*args)["coverage"]
        with monkeypatch.context() as m:
            m.setattr(tbl, "table_lookup", eight_bit)
            b = render(*args)["coverage"]
        assert np.abs(a - b).max() <= 5e-4, name
        assert 0 < np.abs(a - b).max()  # the emulation did change the lookups
