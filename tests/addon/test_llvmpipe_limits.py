"""What Mesa's llvmpipe, the CPU rasteriser of a farm node without a GPU, does to the
GLSL twin that a GPU does not (docs/reliability.md, "llvmpipe's loop cap").

llvmpipe stops a fragment's loops after 65,535 iterations in all, nested loops counted
together: every wave of every pass of ``shade_refined``'s loop counts.  A lit pixel cut
into the bake's cells runs up to 1 + 8 + 256 passes, each through the waves up to its
cut, so on a sea of a few hundred waves the loop stopped early and the pixel lost its
cells' light.  Measured on the open sea (``scenes.glitter``) at 96x54, GL light over
numpy's before the counts were bounded (``rdf.passes_within_budget``): 32 waves 1.0000;
256 waves uncut 1.0000, 8 cells 1.0001, 32 cells (the bake's default) 0.9879, its worst
pixel 0.108 of the peak off; 1,024 waves (the most an ocean may have) uncut 1.0001, 32
cells 0.34.  Bounded: 1.0000 to 1.0001 at 200, 256, 400, 512, 513 and 1,024 waves, the
worst pixel within 0.0015 of the peak.

The first test pins the cap itself, the second the bound's effect on the frame; the
counts' twins are compared count for count in test_glsl_probes.py.
"""

import dataclasses

import bpy  # noqa: F401  (pinned: its absence fails, it never skips; it brings gpu)
import gpu
import numpy as np
import pytest

from addon.core import render
from addon.core.scenes import glitter
from addon.render import renderer
from addon.render.frame import device_settings
from tests.addon.test_glsl import assert_twins_agree, core_frame

LOOP_CAP = 65535  # llvmpipe's LP_MAX_TGSI_LOOP_ITERATIONS

NESTED = """
void main()
{
  float n = 0.0;
  int q = 0;
  do {
    for (int i = 0; i < inner; i++) {
      n += 1.0;
    }
    q++;
  } while (q < outer);
  color = vec4(n, 0.0, 0.0, 1.0);
}
"""


def on_llvmpipe() -> bool:
    return "llvmpipe" in gpu.platform.renderer_get().lower()


def loop_iterations(outer: int, inner: int) -> float:
    """The iterations a fragment counts in ``outer`` passes of a loop of ``inner``."""
    from gpu_extras.batch import batch_for_shader
    info = gpu.types.GPUShaderCreateInfo()
    info.push_constant("INT", "outer")
    info.push_constant("INT", "inner")
    info.vertex_in(0, "VEC2", "pos")
    info.fragment_out(0, "VEC4", "color")
    info.vertex_source("void main() { gl_Position = vec4(pos, 0.0, 1.0); }")
    info.fragment_source(NESTED)
    probe = gpu.shader.create_from_info(info)
    batch = batch_for_shader(probe, "TRI_STRIP", {"pos": [(-1, -1), (1, -1), (-1, 1), (1, 1)]})
    target = gpu.types.GPUOffScreen(2, 2, format="RGBA32F")
    try:
        with target.bind():
            probe.bind()
            probe.uniform_int("outer", outer)
            probe.uniform_int("inner", inner)
            batch.draw(probe)
            pixel = gpu.state.active_framebuffer_get().read_color(0, 0, 1, 1, 4, 0, "FLOAT")
        return float(np.asarray(pixel.to_list()).ravel()[0])
    finally:
        target.free()


def test_llvmpipe_stops_a_loop_nest_at_its_cap(gpu_ready):
    if not on_llvmpipe():
        pytest.skip(f"the cap is llvmpipe's; this GPU is {gpu.platform.renderer_get()}")
    assert loop_iterations(100, 100) == 10_000  # within the cap: every iteration
    for outer, inner in ((300, 300), (10, 10_000), (1, 70_000)):
        counted = loop_iterations(outer, inner)
        # stopped at the cap, less the steps the nest spends besides the inner body: each
        # outer pass and each inner loop's exit count too (300 x 300 counts 65,101: 217
        # passes, 434 steps)
        assert LOOP_CAP - 2 * outer - 1 <= counted <= LOOP_CAP, (outer, inner, counted)


def test_a_sea_of_many_waves_keeps_its_cells_light(gpu_ready):
    frame, cam = core_frame(glitter(256), "FULL_ELLIPTICAL")
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings))
    light = gpu_out["coverage"].sum() / cpu_out["coverage"].sum()
    assert cpu_out["coverage"].sum() > 0.5  # lit: 1.20 in numpy
    assert abs(light - 1.0) <= 2e-3, light
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")  # every twin test's bounds


def test_the_supersamplers_longest_draw_keeps_every_sample(gpu_ready):
    """A draw of the Halton supersampler loops over its passes and each pass over the
    waves: at the most waves an ocean may have (1,024) a draw takes 63 passes
    (``supersample.samples_per_draw``), 63 x 1,026 steps within the cap, and gives what
    63 draws of one pass give."""
    from addon.core import supersample
    frame, _ = core_frame(glitter(1024), "OFF")
    assert supersample.samples_per_draw(1024) == 63
    (run,) = renderer.jittered_frames(frame, 63)
    one_by_one = renderer.render_accumulated(renderer.jittered_frames(frame, 63, per_draw=1))
    together = renderer.render_accumulated([run])
    assert one_by_one["coverage"].sum() * 63 >= 20, "too few hits to compare"
    for what in ("coverage", "glint", "fresnel", "alpha"):
        np.testing.assert_allclose(together[what], one_by_one[what], rtol=0, atol=2e-6,
                                   err_msg=what)
    if on_llvmpipe():  # the same 64 passes past the cap lose their last samples' waves
        past = renderer.render_accumulated([dataclasses.replace(run, jitter=(0, 64))])
        assert not np.allclose(past["fresnel"] * 64, renderer.render_accumulated(
            renderer.jittered_frames(frame, 64, per_draw=1))["fresnel"] * 64, atol=1e-5)
