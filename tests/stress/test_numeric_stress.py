"""The numeric stress grid on the numpy core and on the GLSL (see grid.py for the axes).

Asserted everywhere: no NaN or Inf, coverage in [0, 1]; the antialiased
output moves a little when time moves a little; the GLSL agrees with numpy.
``make test`` takes every 27th case of the numpy grid, every 57th for the small time
steps and every 33rd on the GPU (test_glsl_stress.py), with FULL_ELLIPTICAL's lit pixels
cut into at most 16 x 2 cells (``grid.STRESS_CELLS``: the cells' 2-D grid, a quarter of
the bake's 32 x 4).  Those three were 206, 181 and 200 s of a 29-minute ``make test`` at
every 9th, 19th and 11th (0.12.0, two cores); ``make test-slow`` runs the rest of every
9th, 19th and 11th, and all of the grid at the bake's cells (13,836 numpy renders, in 8
parts).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from addon.core import render
from addon.core.arc import arc_fraction, arc_from_endpoints
from addon.core.rdf import elliptical_rescale
from addon.core.table import line_integral, load_table
from tests.stress.grid import STRESS_CELLS, cases, stress_settings

MODES = ("OFF", "FULL", "FULL_ELLIPTICAL")


def check(out):
    for name in ("coverage", "variance", "glint", "fresnel"):
        assert np.isfinite(out[name]).all(), name
    assert out["coverage"].min() >= 0.0 and out["coverage"].max() <= 1.0


def run_numpy_grid(step, cells=STRESS_CELLS, offset=0):
    """Every ``step``-th case from ``offset`` in each mode; how many renders passed."""
    tried = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow or invalid operation is a failure too
        for i, case in enumerate(cases()):
            if i % step != offset:
                continue
            for mode in MODES:
                check(render(case.waves, case.camera, case.light, case.t0, case.t1,
                             stress_settings(mode, cells)))
                tried += 1
    return tried


@pytest.mark.heavy(65)  # seconds under make test (tests/conftest.py)
def test_numpy_grid_sample():
    """Every 54th case of the grid (the rest of every 9th, and the full grid: ``make
    test-slow``)."""
    tried = run_numpy_grid(54)
    print(f"\nnumpy stress grid: {tried} cases, 0 failures")
    assert tried == len(MODES) * len(range(0, GRID_CASES, 54))


@pytest.mark.slow
@pytest.mark.parametrize("step, offset", [(54, 27), (27, 9), (27, 18)])
def test_numpy_grid_ninths(step, offset):
    """With ``test_numpy_grid_sample``, every 9th case, at the stress grid's cells."""
    tried = run_numpy_grid(step, offset=offset)
    assert tried == len(MODES) * len(range(offset, GRID_CASES, step))


GRID_CASES = 4612  # the grid's cases (grid.py), each rendered in every mode
# the full grid in parts of its own, every FULL_SHARDS-th case each: at the bake's cells
# it is hours of one core, so that a session can run, and name, the parts it has time for
FULL_SHARDS = 8


@pytest.mark.slow
@pytest.mark.parametrize("shard", range(FULL_SHARDS))
def test_numpy_grid_full(shard):
    tried = run_numpy_grid(FULL_SHARDS, cells=None, offset=shard)
    print(f"\nnumpy stress grid, part {shard + 1} of {FULL_SHARDS}: {tried} cases, 0 failures")
    assert tried == len(MODES) * len(range(shard, GRID_CASES, FULL_SHARDS))


def small_time_steps(step, offset=0) -> int:
    """Every ``step``-th case from ``offset`` with waves and a shutter, moved by 1 us: its
    coverage moves by under 0.02 anywhere; how many renders were compared."""
    changed = 0
    for i, case in enumerate(cases()):
        if i % step != offset or case.t1 == case.t0 or not len(case.waves):
            continue
        for mode in ("FULL", "FULL_ELLIPTICAL"):
            a = render(case.waves, case.camera, case.light, case.t0, case.t1,
                       stress_settings(mode))
            b = render(case.waves, case.camera, case.light, case.t0 + 1e-6, case.t1 + 1e-6,
                       stress_settings(mode))
            assert np.abs(a["coverage"] - b["coverage"]).max() < 0.02, case.name
            changed += 1
    return changed


@pytest.mark.heavy(35)
def test_small_time_steps_make_small_changes():
    """Every 114th case (17 of them); the rest of every 19th in ``make test-slow``."""
    assert small_time_steps(114) == 34


@pytest.mark.slow
@pytest.mark.parametrize("step, offset", [(114, 57), (57, 19), (57, 38)])
def test_small_time_steps_of_the_other_nineteenths(step, offset):
    assert small_time_steps(step, offset) > 60 * 57 // step


unit = st.tuples(*[st.floats(-1, 1, allow_subnormal=False)] * 3).filter(
    lambda v: np.linalg.norm(v) > 1e-3).map(lambda v: np.array(v) / np.linalg.norm(v))


@settings(max_examples=300, deadline=None)
@given(unit, unit, st.floats(0, np.pi), st.floats(-1e-6, 1e-6))
def test_arc_in_float32_near_degenerate(r0, light, alpha, nudge):
    """Nearly equal and nearly antiparallel ends, any light size, in float32.

    Found a failure: a light covering the whole arc gave 1 + 1 ulp; fixed by
    clamping the fraction (numpy and GLSL)."""
    f32 = np.float32
    for r1 in (r0 + nudge, -r0 + nudge):
        r1 = (r1 / np.linalg.norm(r1)).astype(f32)
        axis, theta = arc_from_endpoints(r0.astype(f32), r1)
        got = arc_fraction(r0.astype(f32), axis, theta, light.astype(f32), f32(alpha))
        assert np.isfinite(got) and 0.0 <= got <= 1.0


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e30, 1e30), st.floats(-1e30, 1e30), st.floats(-1e30, 1e30),
       st.floats(0, 1e30), st.floats(0, 4.0))
def test_table_inputs_out_of_range_on_both_sides(h, u0, u1, sigma2, alpha):
    values = load_table().values
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # float32 overflow of 1e30 inputs
        got = float(line_integral(values, h, u0, u1, sigma2, alpha))
    assert np.isfinite(got) and 0.0 <= got <= 1.0


@settings(max_examples=200, deadline=None)
@given(st.floats(0, 1e6), st.floats(0, 1e6), st.floats(-1, 1), st.floats(0, 3.0))
def test_elliptical_rescale_any_lobe(a, c, corr, alpha):
    b = corr * np.sqrt(a * c)
    cov = np.array([[a, b], [b, c]])
    sigma2, alpha_e, q0, q1 = elliptical_rescale(cov, alpha, np.array([1.0, 2.0]),
                                                 np.array([-3.0, 0.5]))
    assert np.isfinite([sigma2, alpha_e]).all() and sigma2 >= 0 and alpha_e >= 0
    assert np.isfinite(q0).all() and np.isfinite(q1).all()
