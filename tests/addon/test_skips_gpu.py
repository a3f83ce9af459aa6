"""The renderer's skips (``renderer.SWITCHES``) and the method's (Settings) keep the GPU
image: each switched off alone, on every scene, against the image with all of them on."""

from dataclasses import replace

import numpy as np
import pytest

from addon.core import Settings
from addon.core.scenes import SCENES, sky_map, sun
from addon.render import renderer

SIZE = (96, 54)
ENV = sky_map(64)


def frame(scene, settings, env=None):
    cam = scene.camera(*SIZE)
    return renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, settings, cam.view,
                          cam.projection, *SIZE, env=env)


@pytest.fixture
def switches():
    with renderer.switched():  # whatever a test changes is restored
        yield renderer.SWITCHES


@pytest.mark.parametrize("name", sorted(SCENES))
@pytest.mark.parametrize("skip", ["specialize", "static", "reuse_uniforms",
                                  "early_out", "cull"])
def test_each_gpu_skip_keeps_the_image(gpu_ready, switches, name, skip):
    scene = SCENES[name]()
    if skip == "static":
        scene = replace(scene, shutter=0.0)  # where it applies
    switches["early_out_on_cpu"] = True  # compiled in even where branches are masks
    on = renderer.render_offscreen(frame(scene, Settings("FULL_ELLIPTICAL"), ENV))
    settings = Settings("FULL_ELLIPTICAL")
    if skip in ("early_out", "cull"):
        settings = replace(settings, **{skip: False})
    else:
        switches[skip] = False
    off = renderer.render_offscreen(frame(scene, settings, ENV))
    # float32 rounding differs between the two ways to the same phase; the sky's texel
    # lookups magnify it a little (a tenth of the twins' 2e-3)
    for what, tol in (("coverage", 2e-5), ("glint", 2e-5), ("env", 2e-4), ("water", 2e-4)):
        np.testing.assert_allclose(on[what], off[what], rtol=0, atol=tol, err_msg=what)


@pytest.mark.parametrize("name, cpu", [
    ("llvmpipe (LLVM 15.0.6, 256 bits)", True), ("softpipe", True),
    ("SwiftShader Device (Subzero)", True), ("NVIDIA GeForce RTX 4090/PCIe/SSE2", False),
    ("AMD Radeon RX 7900 XTX (radeonsi, navi31, LLVM 15.0.7, DRM 3.54)", False),
    ("Mesa Intel(R) UHD Graphics 620 (KBL GT2)", False), ("Apple M2", False)])
def test_the_early_outs_are_compiled_out_only_where_branches_are_masks(switches, name, cpu):
    """A CPU rasteriser runs both sides of a branch, so there the early-outs only cost:
    the frame's flags leave them out on one, unless the settings or SWITCHES say."""
    from addon.render import frame as frame_module
    assert frame_module.masks_branches(name) is cpu
    saved = dict(frame_module.DEVICE)
    try:
        frame_module.DEVICE["masks_branches"] = frame_module.masks_branches(name)
        f = frame(SCENES["calm"](), Settings("FULL_ELLIPTICAL"))
        off = frame(SCENES["calm"](), Settings("FULL_ELLIPTICAL", early_out=False))

        def compiled_in(fr):
            return bool(renderer.block_counts(renderer.uniforms(fr)[0])[1]
                        & renderer.FLAGS["early_out"])
        assert compiled_in(f) is not cpu and not compiled_in(off)
        key = renderer.frame_key(f)
        switches["early_out_on_cpu"] = True
        assert compiled_in(f) and not compiled_in(off)
        assert renderer.frame_key(f) != key or not cpu  # the uniforms' cache sees it
    finally:
        frame_module.DEVICE.clear()
        frame_module.DEVICE.update(saved)


def test_a_hidden_light_is_not_drawn_in_glint_only_views(gpu_ready, switches):
    import gpu
    scene = replace(SCENES["glitter"](), light=sun(-3.0, diameter_deg=1.2))
    f = frame(scene, Settings("FULL_ELLIPTICAL"))
    assert renderer.block_counts(renderer.uniforms(f)[0])[1] & renderer.FLAGS["no_glint"]
    offscreen = gpu.types.GPUOffScreen(*SIZE, format="RGBA32F")
    try:
        with offscreen.bind():
            fb = gpu.state.active_framebuffer_get()
            fb.clear(color=(0.5, 0.5, 0.5, 0.5))
            gpu.state.depth_test_set("NONE")
            renderer.draw(f, "viewport")  # skipped: the grey stays
            assert np.all(renderer.read_rgba(fb, *SIZE) == 0.5)
    finally:
        offscreen.free()
    data = renderer.render_offscreen(f)  # the bake still writes its (empty) glint
    assert data["coverage"].max() == 0.0 and data["alpha"].max() == 1.0


def test_an_unchanged_frame_reuses_its_set_up(gpu_ready, switches):
    f = frame(SCENES["calm"](), Settings())
    renderer._UNIFORMS.clear()
    first = renderer.cached_uniforms(f)
    assert renderer.cached_uniforms(replace(f)) is first          # equal inputs: reused
    moved = replace(f, t0=f.t0 + 0.01, t1=f.t1 + 0.01)
    assert renderer.cached_uniforms(moved) is not first           # a new time: recomputed
    switches["reuse_uniforms"] = False
    assert renderer.cached_uniforms(f) is not first


def test_an_ocean_out_of_view_is_neither_set_up_nor_drawn(gpu_ready, switches, monkeypatch):
    scene = replace(SCENES["calm"](), target=(-12.0, -1.5, 2.0))  # looking away, level
    cam = scene.camera(*SIZE)
    away = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(), cam.view,
                          cam.projection, *SIZE, extent=(2.0, -20.0, 60.0, 20.0))
    assert not renderer.in_view(away)
    drawn = renderer.render_offscreen(away)
    switches["skip_unseen"] = False
    full = renderer.render_offscreen(away)
    for what in ("alpha", "coverage", "glint"):
        np.testing.assert_array_equal(drawn[what], full[what])
    assert full["alpha"].max() == 0.0
    # in view again: drawn
    seen = replace(away, view=SCENES["calm"]().camera(*SIZE).view)
    assert renderer.in_view(seen)
