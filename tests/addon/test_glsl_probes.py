"""rdf.cell_counts against its GLSL twin, count for count, and so llvmpipe's loop budget
(rdf.most_passes, passes_within_budget), the view's spread (rdf.view_spread,
view_covariance, view_trace) and the table's plane about a light (arc.equidistant_ends),
the lobe's centre (method.lobe_centre) and its share above the horizon
(method.visible_share) against theirs.

The frame's own shader compares only the cut pixels' coverage; here a probe shader (the
data variant with ``glint_frag.glsl``'s main replaced by ``PROBE``) writes each pixel's
(n, m) as ``shade_refined``'s pass 0 computes them, from the whole pixel's lobe, and
numpy computes them as ``method.refine_cells`` does, on every pixel that sees the sea.
A count is a ceiling, so where the estimate sits within float32's rounding of an
integer the twins may part by one.  The busy scenes ask for more than the most cells
everywhere (32 x 4 on every pixel: the dusk and the grazing sun even at 640x360, the
open sea at 96x54), so the counts are compared where they vary: the calm sea and the
calm lake at 96x54 (9 and 17 counts along; the lake's lobe is sharp everywhere, so 8
across, its floor, rdf.SHARP_LOBE), and the lake's ripples turned across the view at
320x180 with that floor off (30 counts along, 3 across).  Measured on llvmpipe: every
count equal but one in 10^4 of the ripples'.
"""

from dataclasses import replace

import bpy  # noqa: F401  (pinned: its absence fails, it never skips)
import numpy as np
import pytest

from addon.core import Settings, Waves, rdf
from addon.core.arc import (
    arc_coordinates,
    arc_fraction,
    arc_from_endpoints,
    equidistant_ends,
    visible_arc_fraction,
)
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
    Shot,
    angle_between,
    lobe_centre,
    lobe_target,
    rim_weight,
    shade_cell,
    swept_share,
    visible_share,
    within_reach,
)
from addon.core.scenes import SCENES
from addon.core.table import load_table
from addon.core.waves import surface_normal
from addon.render import renderer, shader
from addon.render import source as glsl_source
from tests.bench.ir_profile import patched_sources


def crossed_ripples():
    """The calm lake with its ripples running across the view (k along the screen's x):
    cut across as well as along."""
    lake = SCENES["calm_lake"]()
    return replace(lake, waves=Waves.from_lists([2e-3, 1.2e-3, 0.8e-3], [2.6, 1.5, 0.85],
                                                [np.pi / 2, np.pi / 2 + 0.4, 0.3]))


# scene, size, least distinct counts along and across, the sharp lobe's edge in radii
# (the lake's lobe is sharp everywhere: its floor of 8 across; the ripples with it off,
# so that the sweep's own counts across are compared)
CASES = {"calm": (lambda: SCENES["calm"](), (96, 54), 3, 1, rdf.SHARP_LOBE, False),
         "calm_lake": (lambda: SCENES["calm_lake"](), (96, 54), 3, 1, rdf.SHARP_LOBE, False),
         "crossed_ripples": (crossed_ripples, (320, 180), 3, 3, 0.0, False),
         # pixels past the wide sweep (rdf.WIDE_SWEEP): twice the cells across
         "glitter": (lambda: SCENES["glitter"](), (160, 90), 1, 1, rdf.SHARP_LOBE, True)}

HEAD = """
void main()
{
  vec2 pixel = gl_FragCoord.xy;
  PixelRay ray = pixel_rays(pixel);
  out_glint = vec4(0.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
  if (!ray.valid) {
    out_data = vec4(0.0);
    return;
  }
  with_start(ray, pixel);
  Lobe lobe;
  shade_cell(ray, lobe);
"""
# n and m where coverage and variance are; 1 where Fresnel is: a pixel that sees the sea
COUNTS = HEAD + """
  vec2 counts = cell_counts(lobe.b.j0, lobe.b.j1, ray.dpdx, ray.dpdy, lobe.g_x, lobe.g_y,
                            refine_axis(ray.dpdx, ray.dpdy), lobe.b.alpha, u_grid.y,
                            u_grid.z, lobe.b.trace);
  out_data = vec4(counts, 1.0, 1.0);
}
"""
# the view's spread in a fixed frame (world x and y) and its trace
SPREAD = HEAD + """
  mat2 cov = view_covariance(lobe.g_x, lobe.g_y, vec3(1.0, 0.0, 0.0),
                             vec3(0.0, 1.0, 0.0));
  out_data = vec4(cov[0][0], cov[1][0], 1.0, 1.0);
  out_glint = vec4(cov[1][1], view_trace(lobe.g_x, lobe.g_y), 0.0, 1.0);
}
"""
# method.rim_weight where coverage is; 1 where Fresnel is
RIM = HEAD + """
  out_data = vec4(rim_weight(lobe), 0.0, 1.0, 1.0);
}
"""
SIZE = (96, 54)
# arc.equidistant_ends on a grid of arcs from each pixel's centre: the light's distance
# from the great circle h to +-1.5 rad and the ends u0, u1 to +-3, as fifth powers so
# that a tenth of them lie within a sun's width of the light
ENDS_INPUTS = """
  vec2 s = 2.0 * gl_FragCoord.xy / vec2(u_size) - 1.0;
  vec2 s5 = s * s * s * s * s;
  float h = 1.5 * s5.x, u0 = 3.0 * s5.y, u1 = u0 + s5.x;
"""
ENDS = """
void main()
{
""" + ENDS_INPUTS + """
  vec2 p0, p1;
  equidistant_ends(h, u0, u1, p0, p1);
  out_data = vec4(p0, 1.0, 1.0);
  out_glint = vec4(p1, 0.0, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def render_probe(main, frame):
    """``frame`` rendered by the data variant with ``glint_frag.glsl``'s main replaced by
    ``main`` (the shader cache dropped before and after)."""
    whole = glsl_source.source("glint_frag.glsl")
    with patched_sources([("glint_frag.glsl", whole, main)]):
        shader.free()
        try:
            return renderer.render_offscreen(frame)
        finally:
            shader.free()


def render_scene_probe(main, scene, settings, size):
    """``scene``'s frame at ``size`` under ``settings``, rendered by the probe ``main``."""
    cam = scene.camera(*size)
    return render_probe(main, renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1,
                                             settings, cam.view, cam.projection, *size))


def numpy_lobe(scene, settings, size):
    """(valid, rays, waves, lobe) of every pixel centre: ``method.shade_cell``'s."""
    cam = scene.camera(*size)
    rays = pixel_rays_of(ray_frame(cam, *pixel_centres(cam)))
    flat = {name: getattr(rays, name).reshape(-1, 3)
            for name in ("origin", "direction", "hit", "dpdx", "dpdy")}
    valid = rays.valid.reshape(-1)
    waves = scene.waves.subset(np.argsort(scene.waves.wavenumber, kind="stable"))
    shot = Shot(waves, scene.light, scene.t0, scene.t1, settings, load_table(
        settings.table_shape), None, tuple(cam.position[:2]))
    lobe = shade_cell(shot, type(rays)(**flat, valid=valid))["lobe"]
    return valid.reshape(size[::-1]), flat, waves, lobe


def numpy_counts(scene, settings, size):
    """(valid, n, m) per pixel, as ``method.refine_cells`` computes them."""
    valid, flat, waves, lobe = numpy_lobe(scene, settings, size)
    view, trace = lobe.view, lobe.traces[-1]
    _l, alpha = light_cone(scene.light, flat["hit"], lobe.fractions[-1])
    n, m = rdf.cell_counts(waves.k, waves.amplitude, lobe.jacobians[-1], flat["dpdx"],
                           flat["dpdy"], view[0], view[1],
                           rdf.refine_axis(flat["dpdx"], flat["dpdy"]), alpha,
                           settings.refine_cells, settings.refine_across, trace,
                           wide=settings.wide)
    # where the lobe's width is within float32's reach of the sharp edge, either side holds
    width, edge_width = np.sqrt(trace), rdf.SHARP_LOBE * alpha
    edge = np.abs(width - edge_width) < 1e-4 * edge_width  # none where the floor is off
    return valid & ~edge.reshape(size[::-1]), n.reshape(size[::-1]), m.reshape(size[::-1])


@pytest.mark.parametrize("name", sorted(CASES))
def test_cell_counts_twins_agree_count_for_count(gpu_ready, monkeypatch, name):
    make, size, along, across, sharp, wide = CASES[name]
    monkeypatch.setattr(rdf, "SHARP_LOBE", sharp)  # both twins: the GLSL's is emitted
    scene = make()
    settings = Settings("FULL_ELLIPTICAL")
    data = render_scene_probe(COUNTS, scene, settings, size)
    valid, n, m = numpy_counts(scene, settings, size)
    seen = valid & (data["fresnel"] > 0.5)  # the probe's flag: a pixel that sees the sea
    assert seen.sum() > 0.9 * valid.sum()
    gpu_n, gpu_m = data["coverage"][seen], data["variance"][seen]
    # the counts must vary for the comparison to tell anything
    assert len(np.unique(n[seen])) >= along and len(np.unique(m[seen])) >= across
    if wide:  # the doubled cap is compared too, and its switch (the ablation's)
        assert (m[seen] > settings.refine_across).sum() >= 30
        narrow = replace(settings, wide=False)
        narrow_gpu = render_scene_probe(COUNTS, scene, narrow, size)["variance"][seen]
        narrow_cpu = numpy_counts(scene, narrow, size)[2][seen]
        assert narrow_gpu.max() <= narrow.refine_across
        assert np.array_equal(narrow_gpu, narrow_cpu)
    assert np.abs(gpu_n - n[seen]).max() <= 1 and np.abs(gpu_m - m[seen]).max() <= 1
    parted = np.mean((gpu_n != n[seen]) | (gpu_m != m[seen]))
    print(f"\n{name}: {len(np.unique(n[seen]))} counts along, {len(np.unique(m[seen]))} "
          f"across; {parted:.2%} of pixels part by one")
    assert parted <= 0.01


@pytest.mark.parametrize("count", [256, 1024])
def test_cell_counts_twins_keep_within_the_loop_budget(gpu_ready, monkeypatch, count):
    """On a sea of many waves the counts are cut down to llvmpipe's loop budget
    (rdf.passes_within_budget), in both twins alike: the open sea at 96x54, whose pixels
    ask for up to 32 x 8, is held to 32 x 6 at 256 waves and 30 x 1 at 1,024."""
    from addon.core.scenes import glitter
    scene, settings = glitter(count), Settings("FULL_ELLIPTICAL")
    data = render_scene_probe(COUNTS, scene, settings, SIZE)
    valid, n, m = numpy_counts(scene, settings, SIZE)
    seen = valid & (data["fresnel"] > 0.5)
    assert seen.sum() > 0.9 * valid.sum()
    passes = 1 + n[seen] * (m[seen] + 1)  # the whole pixel, a run a cell at most, the cells
    assert passes.max() <= rdf.most_passes(count)
    with monkeypatch.context() as patch:  # unbounded, numpy asks for more: the bound binds
        patch.setattr(rdf, "LOOP_BUDGET", 10**9)
        _v, free_n, free_m = numpy_counts(scene, settings, SIZE)
    assert (free_n[seen] * free_m[seen] > n[seen] * m[seen]).sum() >= 100
    assert np.array_equal(data["coverage"][seen], n[seen])
    assert np.array_equal(data["variance"][seen], m[seen])


# rdf.most_passes and rdf.passes_within_budget on a grid of asked-for counts: n = x + 1
# along, m = y + 1 across, for a wave count the test writes in (WAVES)
BUDGET = """
void main()
{
  vec2 asked = floor(gl_FragCoord.xy) + 1.0;
  out_data = vec4(passes_within_budget(asked, WAVES), 1.0, 1.0);
  out_glint = vec4(float(most_passes(WAVES)), 0.0, 0.0, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


@pytest.mark.parametrize("waves", [8, 209, 210, 388, 389, 1024])
def test_loop_budget_twins_agree(gpu_ready, waves):
    """The loop budget's integer arithmetic, count for count on every n and m up to 64:
    the GLSL's ints against numpy's.  The wave counts straddle where the method's counts
    start to be cut (all it asks for, 32 x 8 at most, kept up to 209 waves; the bake's
    32 x 4 up to 388) and reach the UI's most, 1,024."""
    size = (64, 64)
    data = render_scene_probe(BUDGET.replace("WAVES", str(waves)), SCENES["calm"](),
                              Settings("FULL"), size)
    n, m = np.meshgrid(np.arange(1, size[0] + 1), np.arange(1, size[1] + 1))
    cut_n, cut_m = rdf.passes_within_budget(n, m, waves)
    assert np.all(data["glint"][..., 0] == rdf.most_passes(waves))
    assert np.array_equal(data["coverage"], cut_n) and np.array_equal(data["variance"], cut_m)
    cut = (cut_n < n) | (cut_m < m)
    assert cut.any()  # the grid reaches past the budget at every wave count
    assert cut[:8, :32].any() == (waves > 209) and cut[3, 31] == (waves > 388)
    assert np.all(1 + cut_n * (cut_m + 1) <= rdf.most_passes(waves))


@pytest.mark.parametrize("name, size", [("calm_lake", (160, 90)), ("moving_light", (320, 180))])
def test_rim_weight_twins_agree(gpu_ready, name, size):
    """Which pixels' sharp lobes could reach the light (method.rim_weight) and how far they
    are cut for it, against the GLSL twin on every pixel that sees the sea: the lake's
    ring about the moon and the moving light's path.  The test is a threshold on a sum
    of float32 angles, so a pixel on its edge may part; the weight is a ramp in the
    lobe's width, twice its width over the light's radius, so that it carries the float32
    trace's rounding (measured on llvmpipe: the lake's 215 pixels, 148 on the ramp, within
    9.6e-5; the moving light's 422, 2 parting, within 2.4e-3)."""
    scene = SCENES[name]()
    settings = Settings("FULL_ELLIPTICAL")
    data = render_scene_probe(RIM, scene, settings, size)
    valid, _flat, waves, lobe = numpy_lobe(scene, settings, size)
    shot = Shot(waves, scene.light, scene.t0, scene.t1, settings, None)
    weight = rim_weight(shot, lobe).reshape(size[::-1])
    seen = valid & (data["fresnel"] > 0.5)
    assert seen.sum() > 0.9 * valid.sum()
    gpu, cpu = data["coverage"][seen], weight[seen]
    reached = (gpu > 0.0) | (cpu > 0.0)
    both = (gpu > 0.0) & (cpu > 0.0)
    parted = reached.sum() - both.sum()
    worst = np.abs(gpu[both] - cpu[both]).max()
    print(f"\n{name}: {reached.sum()} pixels reached, {parted} by one twin only, "
          f"{np.mean(cpu[both] < 1.0):.0%} of the rest on the ramp, worst {worst:.1e}")
    assert both.sum() >= 30 and np.mean(cpu[both] < 1.0) > 0.05  # the ramp is compared too
    assert parted <= 0.02 * reached.sum()
    assert worst < 1e-2
    # the ablation's switch (Settings.rim, the shader's FLAG_RIM): no pixel reached
    off = replace(settings, rim=False)
    assert not render_scene_probe(RIM, scene, off, size)["coverage"][seen].any()
    assert not rim_weight(replace(shot, settings=off), lobe).any()


@pytest.mark.parametrize("name", ["calm_lake", "grazing"])
def test_view_spread_twins_agree(gpu_ready, name):
    """The reflection's own spread over the pixel: its covariance in a fixed frame and its
    trace, within 1e-3 of the pixel's trace (float32; measured at most 9.3e-5)."""
    scene = SCENES[name]()
    settings = Settings("FULL_ELLIPTICAL")
    data = render_scene_probe(SPREAD, scene, settings, SIZE)
    valid, _flat, _waves, lobe = numpy_lobe(scene, settings, SIZE)
    g_x, g_y = lobe.view
    e1, e2 = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    cov = rdf.view_covariance(g_x, g_y, e1, e2).reshape((*SIZE[::-1], 2, 2))
    trace = rdf.view_trace(g_x, g_y).reshape(SIZE[::-1])
    seen = valid & (data["fresnel"] > 0.5)
    assert seen.sum() > 0.9 * valid.sum() and trace[seen].min() > 0.0
    scale = trace[seen]
    pairs = ((data["coverage"], cov[..., 0, 0]), (data["variance"], cov[..., 0, 1]),
             (data["glint"][..., 0], cov[..., 1, 1]), (data["glint"][..., 1], trace))
    worst = max(float(np.max(np.abs(gpu[seen] - ref[seen]) / scale)) for gpu, ref in pairs)
    print(f"\n{name}: view spread, worst {worst:.1e} of the pixel's trace")
    assert worst <= 1e-3


def test_equidistant_ends_twins_agree(gpu_ready):
    """The table's segment ends about the light, on a grid of arcs from within a sun's
    width of the light's centre to 150 degrees from it: within 1e-6 rad and 3e-5 of
    their distance (llvmpipe's atan; measured at most 1.8e-5 of it)."""
    data = render_scene_probe(ENDS, SCENES["calm"](), Settings("FULL"), SIZE)
    x, y = np.meshgrid((np.arange(SIZE[0]) + 0.5) / SIZE[0], (np.arange(SIZE[1]) + 0.5)
                       / SIZE[1])
    sx, sy = 2.0 * x - 1.0, 2.0 * y - 1.0
    h, u0 = 1.5 * sx ** 5, 3.0 * sy ** 5
    p0, p1 = equidistant_ends(h, u0, u0 + sx ** 5)
    gpu0 = np.stack([data["coverage"], data["variance"]], -1)
    gpu1 = data["glint"][..., :2]
    worst = 0.0  # the largest difference over its bound, 1e-6 rad + 3e-5 of the distance
    for gpu, ref in ((gpu0, p0), (gpu1, p1)):
        distance = np.linalg.norm(ref, axis=-1, keepdims=True)
        assert (distance < 5e-3).mean() > 0.05 and distance.max() > 2.6  # small and huge
        worst = max(worst, float(np.max(np.abs(gpu - ref) / (1e-6 + 3e-5 * distance))))
    print(f"\nequidistant_ends: the worst difference {worst:.2f} of its bound")
    assert worst <= 1.0


# method.angle_between on a grid: angles from 0 to pi (as a fourth power, so that a sixth
# of them are under a sun's radius), each direction of its own length, 1/100 to 100; the
# angle, and one of the two directions (OUT), as the GLSL made them in float32
ANGLE = """
void main()
{
  vec2 s = 2.0 * gl_FragCoord.xy / vec2(u_size) - 1.0;
  float theta = 3.14159265358979 * pow(0.5 * (s.x + 1.0), 4.0);
  vec3 u = normalize(vec3(1.0, 0.3 * s.y, 0.2));
  vec3 w = normalize(cross(u, vec3(0.1 * s.x, 0.5, 1.0)));
  vec3 v = cos(theta) * u + sin(theta) * w;
  u *= pow(10.0, 2.0 * s.y);
  v *= pow(10.0, -2.0 * s.x);
  out_data = vec4(angle_between(u, v), theta, 1.0, 1.0);
  out_glint = vec4(OUT, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def test_angle_between_twins_agree(gpu_ready):
    """The angle between two directions, from 0 to pi, each of a length from 1/100 to 100,
    the numpy twin taking the GLSL's own float32 directions: within 3e-7 rad and 3e-5 of
    the angle, and 3e-6 rad (llvmpipe's atan; measured 1.7e-8 rad under 1e-4 rad, 2.1e-7
    under 0.01, 2.2e-6 at most), where acos would be off by 3e-4 rad near 0."""
    calm, full = SCENES["calm"](), Settings("FULL")
    data = render_scene_probe(ANGLE.replace("OUT", "u"), calm, full, SIZE)
    v = render_scene_probe(ANGLE.replace("OUT", "v"), calm, full, SIZE)["glint"]
    gpu, theta, u = data["coverage"], data["variance"], data["glint"]
    assert (theta < 4.7e-3).mean() > 0.15 and theta.max() > 3.0  # small and huge
    assert np.ptp(np.log10(np.linalg.norm(u, axis=-1))) > 3.5
    ref = angle_between(u, v)
    np.testing.assert_allclose(ref, theta, rtol=1e-5, atol=3e-6)  # the float32 directions
    # the bound: float32's rounding, and llvmpipe's atan (2e-5 of the angle, 2e-6 rad)
    worst = float(np.max(np.abs(gpu - ref) / np.minimum(3e-7 + 3e-5 * ref, 3e-6)))
    print(f"\nangle_between: the worst difference {worst:.2f} of its bound")
    assert worst <= 1.0

# method.lobe_centre on a grid of ends: views 1 to 35 degrees below the horizon, slopes to
# +-0.3, lights 3 to 20 degrees up and the lobe's variance from a thousandth of the
# light's to a thousand times it, so that the centre runs from the mean to the light
CENTRE_INPUTS = """
  vec2 s = 2.0 * gl_FragCoord.xy / vec2(u_size) - 1.0;
  float grazing = 0.02 + 0.3 * (s.x + 1.0), elevation = 0.05 + 0.15 * (s.y + 1.0);
  vec3 incident = normalize(vec3(cos(grazing), 0.3 * s.y * cos(grazing), -sin(grazing)));
  vec2 slopes = vec2(0.3 * s.y, 0.2 * s.x);
  ShutterEnd end;
  end.l = vec3(cos(elevation) * cos(0.2 * s.x), cos(elevation) * sin(0.2 * s.x),
               sin(elevation));
  end.alpha = 0.005 + 0.01 * (s.y + 1.0);
  float sigma2 = 0.25 * end.alpha * end.alpha * pow(10.0, 3.0 * s.x + 0.5 * s.y);
  end.r = reflect_dir(incident, surface_normal(slopes));
  rdf_jacobian(incident, slopes, end.j0, end.j1);
  float c = 1e-4 * pow(10.0, 1.5 * (s.y + 1.0) - 0.5 * s.x);
  vec3 g_x = sqrt(sigma2) * vec3(0.2 * s.y, 1.0, 0.1);
  vec3 g_y = sqrt(sigma2) * vec3(0.3, -0.2 * s.x, 0.4);
  lobe_centre(incident, slopes, mat2(c, 0.3 * c, 0.3 * c, 0.6 * c), g_x, g_y, end);
"""
CENTRE = """
void main()
{
""" + CENTRE_INPUTS + """
  out_data = vec4(end.q.xy, 1.0, 1.0);
  out_glint = vec4(end.q.z, end.k0.x, end.k1.z, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def centre_inputs(size):
    x, y = np.meshgrid((np.arange(size[0]) + 0.5) / size[0], (np.arange(size[1]) + 0.5)
                       / size[1])
    sx, sy = 2.0 * x - 1.0, 2.0 * y - 1.0
    grazing, elevation = 0.02 + 0.3 * (sx + 1.0), 0.05 + 0.15 * (sy + 1.0)
    incident = np.stack([np.cos(grazing), 0.3 * sy * np.cos(grazing), -np.sin(grazing)], -1)
    incident /= np.linalg.norm(incident, axis=-1, keepdims=True)
    slopes = np.stack([0.3 * sy, 0.2 * sx], -1)
    light = np.stack([np.cos(elevation) * np.cos(0.2 * sx),
                      np.cos(elevation) * np.sin(0.2 * sx), np.sin(elevation)], -1)
    alpha = 0.005 + 0.01 * (sy + 1.0)
    sigma2 = 0.25 * alpha * alpha * 10.0 ** (3.0 * sx + 0.5 * sy)
    c = 1e-4 * 10.0 ** (1.5 * (sy + 1.0) - 0.5 * sx)  # slopes' spread: s* in and out of reach
    slope_cov = np.stack([np.stack([c, 0.3 * c], -1), np.stack([0.3 * c, 0.6 * c], -1)], -2)
    root = np.sqrt(sigma2)[..., None]  # the view's spread, as large as the lobe
    view = (root * np.stack([0.2 * sy, np.ones_like(sx), np.full_like(sx, 0.1)], -1),
            root * np.stack([np.full_like(sx, 0.3), -0.2 * sx, np.full_like(sx, 0.4)], -1))
    return incident, slopes, light, alpha, slope_cov, view


def centre_target(incident, slopes, light, alpha, slope_cov, view):
    return lobe_target(reflect_dir(incident, surface_normal(slopes)),
                       rdf.rdf_jacobian(incident, slopes), slope_cov, view, light,
                       0.25 * alpha * alpha)


def centre_unreached(incident, slopes, target, slope_cov):
    """1 - within_reach at the slope s* that lobe_centre would move to (0 where the half
    vector already keeps the mean)."""
    half = normalize(target - incident)
    s_star = -half[..., :2] / np.maximum(half[..., 2:], CENTRE_FROM)
    moves = half[..., 2] > CENTRE_FROM
    return np.where(moves, 1.0 - within_reach(slopes - s_star, slope_cov), 0.0)


def test_lobe_centre_twins_agree(gpu_ready):
    """The lobe's centre and Jacobian (method.lobe_centre) on a grid of ends, from lobes
    a thousandth of the light's to a thousand times it: the centre (rad) and the Jacobian
    (of its size) within 1e-5 + 1e-6 / |target - incident| (measured: 4.5e-6 where that
    gap is over 0.05, at most 3.8e-7 / gap)."""
    data = render_scene_probe(CENTRE, SCENES["calm"](), Settings("FULL"), SIZE)
    incident, slopes, light, alpha, slope_cov, view = centre_inputs(SIZE)
    reflection = reflect_dir(incident, surface_normal(slopes))
    jacobian = rdf.rdf_jacobian(incident, slopes)
    centre, jac = lobe_centre(incident, slopes, reflection, jacobian, light, alpha, slope_cov,
                              view)
    target = centre_target(incident, slopes, light, alpha, slope_cov, view)
    moved = np.degrees(np.arccos(np.clip(np.sum(centre * reflection, -1), -1.0, 1.0)))
    assert (moved < 1e-3).mean() > 0.15 and (moved > 5.0).mean() > 0.05  # the mean and far
    # and the reach (within_reach) stops the move in part of the grid, fades it in part
    unreached = centre_unreached(incident, slopes, target, slope_cov)
    assert (unreached == 1).mean() > 0.1 and ((unreached > 0) & (unreached < 1)).mean() > 0.01
    gpu_q = np.concatenate([data["coverage"][..., None], data["variance"][..., None],
                            data["glint"][..., :1]], -1)
    # the half vector is the normalised target - incident: where the two nearly cancel
    # (a facet seen edge on mirrors the view into itself, and the lobe is narrow) float32
    # rounds it by 6e-8 over their gap
    gap = np.linalg.norm(target - incident, axis=-1)
    q_off = np.linalg.norm(gpu_q - centre, axis=-1)
    size = np.linalg.norm(jac, axis=(-2, -1))
    k_off = np.maximum(np.abs(data["glint"][..., 1] - jac[..., 0, 0]),
                       np.abs(data["glint"][..., 2] - jac[..., 2, 1])) / size
    bound = 1e-5 + 1e-6 / gap
    worst = max(float(np.max(q_off / bound)), float(np.max(k_off / bound)))
    print(f"\nlobe_centre: centre {q_off[gap > 0.05].max():.1e} rad and Jacobian "
          f"{k_off[gap > 0.05].max():.1e} of its size where the gap is over 0.05; the worst "
          f"{worst:.2f} of the bound")
    assert worst <= 1.0


# method.lobe_target where the lobe is nearly rank one and far wider than a small light,
# decoded from the pixel's integer coordinates: the light's radius 1e-5 to 1e-2 rad (a),
# the slopes' long axis turned 0.4 rad a step (b), their long spread 0.02 to 0.32 (c),
# their thin variance 1e-2, 1e-5 or 1e-8 of the long one (d % 3) and the view's spread none or
# 1e-4 rad a pixel (d / 3); the light 0.02 rad from the reflection
DEGENERATE_INPUTS = """
  ivec2 p = ivec2(gl_FragCoord.xy);
  float a = float(p.x % 12), b = float(p.x / 12), c = float(p.y % 9);
  int d = p.y / 9;
  float alpha = 1e-5 * pow(10.0, 3.0 * a / 11.0);
  float turn = 0.1 + 0.4 * b;
  float long_var = 0.0004 * pow(2.0, c);
  float thin_var = long_var * pow(10.0, -2.0 - 3.0 * float(d % 3));
  vec2 u = vec2(cos(turn), sin(turn));
  mat2 slope_cov = long_var * outerProduct(u, u) + thin_var * mat2(1.0);
  vec3 incident = normalize(vec3(1.0, 0.1, -0.1));
  vec2 slopes = vec2(0.02, 0.01);
  vec3 r = reflect_dir(incident, surface_normal(slopes));
  vec3 j0, j1;
  rdf_jacobian(incident, slopes, j0, j1);
  float view = d / 3 == 0 ? 0.0 : 1e-4;
  vec3 g_x = view * vec3(0.0, 1.0, 0.0), g_y = view * vec3(0.3, 0.1, 1.0);
  vec3 t1 = normalize(cross(r, vec3(0.0, 0.0, 1.0))), t2 = cross(r, t1);
  float phi = 0.7 * b + 0.3 * a;
  vec3 l = normalize(r + 0.02 * (cos(phi) * t1 + sin(phi) * t2));
"""
DEGENERATE = """
void main()
{
""" + DEGENERATE_INPUTS + """
  vec3 target = lobe_target(r, j0, j1, slope_cov, g_x, g_y, l, 0.25 * alpha * alpha);
  out_data = vec4(target.xy, 1.0, 1.0);
  out_glint = vec4(target.z, 0.0, 0.0, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def degenerate_inputs(size):
    """DEGENERATE_INPUTS in numpy, float64, and the tangent frame (t1, t2) at r."""
    px, py = np.meshgrid(np.arange(size[0]), np.arange(size[1]))
    a, b, c, d = px % 12, px // 12, py % 9, py // 9
    alpha = 1e-5 * 10.0 ** (3.0 * a / 11.0)
    turn = 0.1 + 0.4 * b
    long_var = 0.0004 * 2.0 ** c
    thin_var = long_var * 10.0 ** (-2.0 - 3.0 * (d % 3))
    u = np.stack([np.cos(turn), np.sin(turn)], -1)
    slope_cov = (long_var[..., None, None] * u[..., :, None] * u[..., None, :]
                 + thin_var[..., None, None] * np.eye(2))
    incident = np.broadcast_to(normalize(np.array([1.0, 0.1, -0.1])), (*px.shape, 3))
    slopes = np.broadcast_to(np.array([0.02, 0.01]), (*px.shape, 2))
    r = reflect_dir(incident, surface_normal(slopes))
    view = np.where(d // 3 == 0, 0.0, 1e-4)[..., None]
    g = (view * np.array([0.0, 1.0, 0.0]), view * np.array([0.3, 0.1, 1.0]))
    t1 = normalize(np.cross(r, [0.0, 0.0, 1.0]))
    t2 = np.cross(r, t1)
    phi = (0.7 * b + 0.3 * a)[..., None]
    light = normalize(r + 0.02 * (np.cos(phi) * t1 + np.sin(phi) * t2))
    return (r, rdf.rdf_jacobian(incident, slopes), slope_cov, g, light, 0.25 * alpha * alpha,
            (t1, t2))


def test_a_nearly_rank_one_lobe_keeps_its_target_in_float32(gpu_ready):
    """``lobe_target`` in float32 where the lobe is nearly rank one (waves from one way,
    its thin variance down to 1e-8 of its long one) and up to 8 x 10^9 times the
    variance of a light 1e-5 to 1e-2 rad across.  There float32 cannot hold the thin
    side: the slopes' covariance rounds by 6e-8 of the long variance, which is more than
    the thin one.  What it can keep is the target within the lobe's reach of the light:
    K = C (C + a2 I)^-1 has its eigenvalues in [0, 1], so the step from the reflection
    is at most the light's offset, and float32 keeps that to its rounding (along in
    [0, 1], across within 1/2; measured 1.00015).  Formed as C (C + a2 I)^-1 (0.12.6) the two
    cancelling products gave targets that are not numbers on this grid.  Where the sum
    of the thin variance and the light's exceeds float32's rounding of the long one (its
    margin), the target is float64's within 3e-6 rad (float32's own directions) and
    twice the offset over the margin (measured: the worst 0.62 of that bound; 0.12.6's
    form 0.97 where it was a number)."""
    data = render_scene_probe(DEGENERATE, SCENES["calm"](), Settings("FULL"), SIZE)
    r, jacobian, slope_cov, view, light, a2, frame = degenerate_inputs(SIZE)
    want = lobe_target(r, jacobian, slope_cov, view, light, a2)
    got = np.concatenate([data["coverage"][..., None], data["variance"][..., None],
                          data["glint"][..., :1]], -1)
    offset = np.linalg.norm(light - r, axis=-1)
    cos_got = np.sum(got * r, -1)
    step_got = np.linalg.norm(got / cos_got[..., None] - r, axis=-1)  # in the tangent plane
    assert np.isfinite(got).all()
    reach = float(np.max(step_got / offset))
    # the lobe's covariance in the plane (as lobe_target builds it): its eigenvalues
    cov = rdf.rdf_covariance(jacobian, slope_cov, *frame) + rdf.view_covariance(*view, *frame)
    eig = np.linalg.eigvalsh(cov)
    margin = (eig[..., 0] + a2) / (6e-8 * eig[..., 1])  # the thin side over float32's rounding
    assert (margin < 1.0).mean() > 0.04 and (margin > 100.0).mean() > 0.5
    err = np.linalg.norm(got - want, axis=-1)
    worst = float(np.max((err / (3e-6 + 2.0 * offset / margin))[margin > 1.0]))
    print(f"\nlobe_target in float32: the step at most {reach:.5f} of the light's offset; "
          f"where float32 holds the thin side, the worst {worst:.2f} of the bound")
    assert reach <= 1.001
    assert worst <= 1.0


# method.visible_share on a grid of lobes about a light across the horizon, decoded from
# the pixel's integer coordinates so that both twins build the same inputs: the light's
# centre from 1.5 radii below the horizon to 1.5 above (a), the lobe's centre from 2.5
# radii below the light to 2.5 above it (b) and 2 to either side (c), the light's radius
# 0.26 to 1.8 degrees (d % 4) and the lobe's variance a hundredth of the light's to 3
# times it, or none (d / 4 = 3: a point reflection), its axes turned 0.4 rad a step of c
SHARE_INPUTS = """
  ivec2 p = ivec2(gl_FragCoord.xy);
  float a = float(p.x % 16), b = float(p.x / 16), c = float(p.y % 16);
  int d = p.y / 16;
  float alpha = 0.0046 * (1.0 + 2.0 * float(d % 4));
  float elevation = alpha * (-1.5 + 3.0 * (a + 0.29) / 16.0);
  float q_up = elevation + alpha * (-2.5 + 5.0 * (b + 0.37) / 16.0);
  float q_az = 0.3 + alpha * (-2.0 + 4.0 * (c + 0.41) / 16.0) / cos(elevation);
  vec3 l = vec3(cos(elevation) * cos(0.3), cos(elevation) * sin(0.3), sin(elevation));
  vec3 q = vec3(cos(q_up) * cos(q_az), cos(q_up) * sin(q_az), sin(q_up));
  vec3 f0 = normalize(cross(q, vec3(0.0, 0.0, 1.0)));
  vec3 f1 = cross(q, f0);
  float turn = 0.4 * c;
  vec3 e0 = cos(turn) * f0 + sin(turn) * f1, e1 = cross(q, e0);
  float scale = d / 4 == 3 ? 0.0 : alpha * alpha * pow(10.0, -2.0 + 1.25 * float(d / 4));
  mat2 cov = scale * mat2(1.0, 0.4, 0.4, 0.5);
"""
SHARE = """
void main()
{
""" + SHARE_INPUTS + """
  out_data = vec4(visible_share(q, l, alpha, cov, e0, e1), 0.0, 1.0, 1.0);
  out_glint = vec4(OUT, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def share_inputs(size, q, light):
    """SHARE_INPUTS in numpy about the GLSL's own float32 q and l: (alpha, (cov, e0, e1),
    d)."""
    px, py = np.meshgrid(np.arange(size[0]), np.arange(size[1]))
    c, d = py % 16, py // 16
    alpha = 0.0046 * (1.0 + 2.0 * (d % 4))
    f0 = normalize(np.cross(q, [0.0, 0.0, 1.0]))
    f1 = np.cross(q, f0)
    turn = (0.4 * c)[..., None]
    e0 = np.cos(turn) * f0 + np.sin(turn) * f1
    e1 = np.cross(q, e0)
    scale = np.where(d // 4 == 3, 0.0, alpha * alpha * 10.0 ** (-2.0 + 1.25 * (d // 4)))
    cov = scale[..., None, None] * np.array([[1.0, 0.4], [0.4, 0.5]])
    # the grid's own check: the lights and lobes where SHARE_INPUTS puts them
    a, b = px % 16, px // 16
    elevation = alpha * (-1.5 + 3.0 * (a + 0.29) / 16.0)
    q_up = elevation + alpha * (-2.5 + 5.0 * (b + 0.37) / 16.0)
    assert np.abs(np.arcsin(light[..., 2]) - elevation).max() < 1e-5
    assert np.abs(np.arcsin(q[..., 2]) - q_up).max() < 1e-5
    return alpha, (cov, e0, e1), d


def test_visible_share_twins_agree(gpu_ready):
    """The share of the lobe's mass on the light's disk above the horizon
    (method.visible_share, horizon_share), on a grid of lobes from a tenth of the light's
    width to 1.8 times it, and points, about lights from 1.5 radii below the horizon to 1.5
    above it, the numpy twin taking the GLSL's own float32 directions: within 1e-4 where
    the lobe's centre is within 2 of its spreads of the disk (measured 1.8e-5), and 1e-2
    farther out, where the share is a ratio of the lobe's tails and multiplies a coverage
    of 2 % at most (measured 2.1e-3); the side of the horizon equal for the points."""
    size, calm, full = (256, 256), SCENES["calm"](), Settings("FULL")
    data = render_scene_probe(SHARE.replace("OUT", "q"), calm, full, size)
    q = data["glint"]
    light = render_scene_probe(SHARE.replace("OUT", "l"), calm, full, size)["glint"]
    alpha, lobe, d = share_inputs(size, q, light)
    cpu = visible_share(q, light, alpha, lobe)
    gpu = data["coverage"]
    cut = (cpu > 0.01) & (cpu < 0.99)
    assert cut.mean() > 0.15 and (cpu == 0.0).mean() > 0.05 and (cpu == 1.0).mean() > 0.05
    spread, point = d // 4 < 3, d // 4 == 3
    widest = np.sqrt(np.linalg.eigvalsh(lobe[0])[..., -1])
    near = spread & (angle_between(q, light) < alpha + 2.0 * widest)
    assert (cut & near).sum() > 5000 and (cut & spread & ~near).sum() > 500
    diff = np.abs(gpu - cpu)
    parted = np.mean(gpu[point] != cpu[point])
    print(f"\nvisible_share: {cut.mean():.0%} of the grid cut, the worst difference "
          f"{diff[near].max():.1e} near the disk, {diff[spread & ~near].max():.1e} "
          f"farther; {parted:.2%} of points part")
    assert diff[near].max() <= 1e-4 and diff[spread].max() <= 1e-2
    assert np.isin(gpu[point], (0.0, 1.0)).all() and parted <= 1e-3


# Shutter arcs from r0 to r1 (OUT: which of the two) about a light 0.3 of its radius above
# the horizon, each end from 3 radii below it to 3 above, the arcs from a point to 8 radii
# long: the exact arc's part above the horizon (arc.visible_arc_fraction), and the share
# of a lobe swept along the same arc (method.swept_share), its spread from a tenth of the
# light's radius to twice it
ARCS = """
void main()
{
  ivec2 p = ivec2(gl_FragCoord.xy);
  float u = (float(p.x % 64) + 0.5) / 64.0, v = (float(p.y % 64) + 0.5) / 64.0;
  float w = (float(p.x / 64) + 0.5) / 4.0, t = (float(p.y / 64) + 0.5) / 4.0;
  float alpha = 0.0092, elevation = 0.3 * alpha;
  vec3 l = vec3(cos(elevation) * cos(0.3), cos(elevation) * sin(0.3), sin(elevation));
  float up0 = alpha * (-3.0 + 6.0 * u), up1 = alpha * (-3.0 + 6.0 * v);
  float az0 = 0.3 + alpha * (-1.5 + 3.0 * w), az1 = 0.3 + alpha * (1.5 - 3.0 * t);
  vec3 r0 = vec3(cos(up0) * cos(az0), cos(up0) * sin(az0), sin(up0));
  vec3 r1 = vec3(cos(up1) * cos(az1), cos(up1) * sin(az1), sin(up1));
  vec3 axis;
  float theta, h, u0, u1;
  arc_from_endpoints(r0, r1, axis, theta);
  arc_coordinates(r0, axis, theta, l, h, u0, u1);
  float spread = alpha * pow(20.0, w - 0.77);
  mat2 cov = spread * spread * mat2(1.0, 0.3, 0.3, 0.6);
  out_data = vec4(visible_arc_fraction(r0, axis, theta, l, alpha),
                  swept_share(r0, axis, theta, h, u0, l, alpha, cov), 1.0, 1.0);
  out_glint = vec4(OUT, 1.0);
  out_env = vec4(0.0);
  out_water = vec4(0.0);
}
"""


def test_the_horizons_arcs_twins_agree(gpu_ready):
    """The exact arc's part above the horizon (arc.visible_arc_fraction) and a lobe's
    share swept along the arc (method.swept_share) on a grid of arcs across a light on
    the horizon, the numpy twin taking the GLSL's own float32 ends: within 5e-4 (measured
    7.1e-5 and 3.1e-5).  Arcs cut where they meet the light, wholly above and wholly
    below it are all there, and shares cut and under 0.01."""
    size, calm, full = (256, 256), SCENES["calm"](), Settings("FULL")
    data = render_scene_probe(ARCS.replace("OUT", "r0"), calm, full, size)
    r0 = data["glint"].astype(np.float64)
    r1 = render_scene_probe(ARCS.replace("OUT", "r1"), calm, full, size)["glint"]
    r1 = r1.astype(np.float64)
    alpha, elevation = 0.0092, 0.3 * 0.0092
    light = np.array([np.cos(elevation) * np.cos(0.3), np.cos(elevation) * np.sin(0.3),
                      np.sin(elevation)])
    axis, theta = arc_from_endpoints(r0, r1)
    h, u0, _ = arc_coordinates(r0, axis, theta, light)
    px = np.arange(size[0])
    w = ((px // 64 + 0.5) / 4.0)[None, :] * np.ones((size[1], 1))
    spread = alpha * 20.0 ** (w - 0.77)
    cov = (spread ** 2)[..., None, None] * np.array([[1.0, 0.3], [0.3, 0.6]])
    exact = visible_arc_fraction(r0, axis, theta, light, alpha)
    share = swept_share(r0, axis, theta, h, u0, light, alpha, cov)
    whole = arc_fraction(r0, axis, theta, light, alpha)  # the cases: cut, whole, none
    lit = whole > 1e-3
    assert (lit & (exact > 1e-3) & (exact < whole - 1e-3)).mean() > 0.05
    assert (lit & (exact == whole)).mean() > 0.05 and (lit & (exact == 0.0)).mean() > 0.05
    cut = (share > 0.01) & (share < 0.99)
    assert cut.mean() > 0.2 and (share < 0.01).mean() > 0.05
    exact_diff = np.abs(data["coverage"] - exact)
    share_diff = np.abs(data["variance"] - share)
    print(f"\nthe horizon's arcs: {lit.mean():.0%} lit, {cut.mean():.0%} of shares cut; the "
          f"worst difference {exact_diff.max():.1e} (exact arc), {share_diff.max():.1e} "
          "(share)")
    assert exact_diff.max() <= 5e-4 and share_diff.max() <= 5e-4
