"""The stress grid on the GLSL: finite, bounded, and agreeing with numpy.

0.12.3 (the cells held within llvmpipe's loop budget, rdf.passes_within_budget): the
third that ``make test`` runs, 93.6 % within 1e-3 and the worst 0.015 (0.025 before),
on breaking/down/POINT:grazing/half_sky/zero/origin.  The old worst,
thousand/down/SUN:low/half_sky/frame/origin, parts by 0.0011 now: its 4.5 % of missing
light, put down below to float32's phase, was llvmpipe stopping the pixel's loops after
65,535 iterations (16 x 4 cells and coarse runs, 69 passes of 1,000 waves each).

Measured on llvmpipe over every 11th case (840 draws, in three parts of every 33rd: 0.12.1,
93.2 %, 95.4 % and 95.7 % within 1e-3, the worst 0.025, 0.0096 and 0.0095): no NaN or
Inf, every coverage in [0, 1]; 94.8 % of cases within 1e-3 of numpy, all within 2.5e-2
and asserted within 3e-2 (0.12.0: the cells across past rdf.WIDE_SWEEP, the worst 0.015
-> 0.025, on a thousand waves seen straight down,
thousand/down/SUN:low/half_sky/frame/origin, where 16 x 4 cells, not 16 x 2, resolve
waves whose float32 phase the GLSL loses: the GLSL is 4.5 %
darker there in the mean, while 600 of the same waves agree within 6e-3; that case at
32 x 32 pixels with 0.11.0's cells parts by 0.048, so it is float32's reach on fine
footprints of dense seas, not the cells' logic; 0.10.0: a sharp lobe's floor of cells,
rdf.SHARP_LOBE, the worst 0.010 -> 0.015; 0.9.0: the cells' coarse runs, lit from the
pixel's own threshold, method.refine_weight; lit from a tenth of it, 1e-6, this test
failed, the coarse cell's float32 coverage as
uncertain there as below.  0.8.0, 95.4 %: the lobe linearised where it meets the light,
method.lobe_centre, 93.7 % with llvmpipe's asin, 95.4 % with precise_asin; 0.7.0, 94.3 %
within 1e-3: the shutter in three arcs, the table's plane at the arcs' true distances
from the light, arc.equidistant_ends; in the tangent plane, three arcs parted by 0.12 on
a sphere light 80 degrees in radius, where only the exact arc's step at its rim lit the pixel and
float32 and float64 crossed it apart). Before, with two arcs: 93.2 % within 1e-3, all
within 3e-2. The worst were FULL_ELLIPTICAL's two arcs over the shutter: without the
split 96.2 % within 1e-3, worst 5.4e-3 (a sphere light covering half the sky, moving for
5 s, where float32 accumulates in the moving-light frame); with it 88.8 %, worst 0.025,
on suns that cover half the sky or more (SUN:grazing/half_sky, SUN:low/wide) over a
still or a wave-less sea, where each half-arc is the light's own motion over half the
shutter in float32. A camera looking straight down has a round footprint, cut along the
screen's y axis in both twins (rdf.refine_axis), else float32 and float64 would pick
different axes. With the cells capped at 8 x 2 and cut from a coverage of 1e-5: 93.5 %
within 1e-3, max 0.025, in 74 s; at 16 x 2 (``grid.STRESS_CELLS``), 93.7 %, max 0.023,
in 70 s. Cut from 1e-6 the worst was 0.055 (breaking waves under a sun half the sky
wide, looking down): there the whole pixel's float32 coverage is as uncertain as the
threshold (method.refine_weight)."""

import bpy  # noqa: F401  (pinned: its absence fails, it never skips)
import numpy as np
import pytest

from addon.core import render
from addon.render import renderer
from tests.stress.grid import cases, stress_settings

# every 11th case in three parts of every 33rd: ``make test`` runs the one that holds
# the worst case above (case 2,200), ``make test-slow`` the other two
WORST_PART = 22


@pytest.mark.heavy(100)  # seconds under make test (tests/conftest.py)
def test_glsl_grid(gpu_ready):
    glsl_grid(WORST_PART)


@pytest.mark.slow
@pytest.mark.parametrize("offset", [0, 11])
def test_glsl_grid_other_parts(gpu_ready, offset):
    glsl_grid(offset)


def glsl_grid(offset):
    """Every 33rd case from ``offset``, in FULL and FULL_ELLIPTICAL: finite, in [0, 1], at
    least 90 % of them within 1e-3 of numpy and all within 3e-2."""
    diffs = []
    for i, case in enumerate(cases()):
        if i % 33 != offset:
            continue
        for mode in ("FULL", "FULL_ELLIPTICAL"):
            settings = stress_settings(mode)
            frame = renderer.Frame(case.waves, case.light, case.t0, case.t1, settings,
                                   case.camera.view, case.camera.projection, 8, 8)
            gpu_out = renderer.render_offscreen(frame)
            cov = gpu_out["coverage"]
            assert np.isfinite(cov).all() and np.isfinite(gpu_out["variance"]).all(), case.name
            assert cov.min() >= 0.0 and cov.max() <= 1.0, case.name
            cpu = render(case.waves, case.camera, case.light, case.t0, case.t1, settings)
            diffs.append(float(np.abs(cov - cpu["coverage"]).max()))
    diffs = np.array(diffs)
    print(f"\nGLSL stress grid: {len(diffs)} cases, 0 non-finite or out of range; "
          f"{np.mean(diffs <= 1e-3):.1%} within 1e-3 of numpy, max {diffs.max():.2g}")
    assert len(diffs) == 2 * len(range(offset, 4612, 33))
    assert np.mean(diffs <= 1e-3) >= 0.9 and diffs.max() <= 3e-2
