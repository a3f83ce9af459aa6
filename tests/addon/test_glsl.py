"""The GLSL twin against the numpy core, rendered offscreen on this machine's GPU.

Documented tolerance (measured on llvmpipe, float32 GLSL against float64 numpy):
antialiased modes agree to 1e-3 in coverage per pixel and 60 dB PSNR (measured
at most 4e-5, also with the lit pixels' cells, and on pixels that straddle the
horizon, whose cells past it see no sea in both twins); the RDF variance to
0.2 % on 99.5 % of pixels, 5 % on all.
Point-sampled modes (OFF, TEMPORAL) decide each pixel by one
hard test, so a float32 rounding can flip a pixel that sits on a glint's edge:
at least 99.5 % of pixels must match exactly.
"""

import dataclasses
import re
from pathlib import Path

import bpy
import numpy as np
import pytest

from addon import draw, status, view_transform
from addon import scene as glint_scene
from addon.core import Camera, Settings, render
from addon.core.geometry import in_extent, pixel_centres, pixel_rays
from addon.core.method import MODES
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES, sun
from addon.render import renderer
from addon.render.frame import device_settings
from addon.render.source import shader_dir
from tests.support.blender import make_ocean_scene, sky_world

SIZE = (96, 54)
POINT_MODES = {"OFF", "TEMPORAL"}


def psnr(a, b, peak=1.0):
    mse = float(np.mean((a - b) ** 2))
    return np.inf if mse == 0 else 10 * np.log10(peak**2 / mse)


# Point sampling lights a few pixels of SIZE (none on the grazing sea): its twins are
# compared at eight times the size, where every scene lights 40 or more.
POINT_SIZE = (8 * SIZE[0], 8 * SIZE[1])
MIN_LIT = 20  # a case with fewer lit pixels cannot tell an empty image from a right one


def core_frame(scene, mode, size=SIZE):
    cam = scene.camera(*size)
    return renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(mode), cam.view,
                          cam.projection, *size), cam


def horizon_pixels(cam):
    """Pixels whose centre sees the sea but a corner the sky."""
    px, py = pixel_centres(cam)
    corners = [pixel_rays(cam, px + dx, py + dy).valid for dx in (-0.5, 0.5)
               for dy in (-0.5, 0.5)]
    return pixel_rays(cam).valid & ~np.logical_and.reduce(corners)


def lit_pixels(a, b):
    """Where either twin's image is above 1e-3 of their peak."""
    peak = float(max(np.abs(a).max(), np.abs(b).max()))
    return (np.abs(a) > 1e-3 * peak) | (np.abs(b) > 1e-3 * peak)


def assert_twins_agree(gpu_out, cpu_out, mode, what="coverage"):
    """The twins on the lit pixels (either twin above 1e-3 of the peak), at least
    ``MIN_LIT`` of them.  Filtered modes: 99 % of the lit pixels within 2e-3 of the
    peak, and all within 2e-2 (measured over every scene and mode: 1.3e-3, the dusk's
    split shutter over its 210 lit pixels; 6.3e-3 on a few pixels of the glitter's
    circular lobe, and 1.7e-2 on one pixel of the Blender scene, 7.0e-3 unsplit, not
    moved by the cells' counts: the split halves the arcs, and a short arc's time
    fraction near the light's rim is a ratio of two small float32 angles).
    Point-sampled ones: a pixel is in or out of the light's disk at a float32 rounding
    of its normal (moving the camera 10 um flips pixels of the glitter in numpy alone),
    so the totals are compared: within three standard deviations of the lit pixels
    flipping at random, 3 / sqrt(lit) (measured: 0.97 to 1.16 of numpy's, on 40 to
    2,400 lit pixels)."""
    a, b = gpu_out[what], cpu_out[what]
    peak = float(max(np.abs(a).max(), np.abs(b).max()))
    lit = lit_pixels(a, b)
    assert peak > 0 and lit.sum() >= MIN_LIT, (mode, what, int(lit.sum()))
    if mode in POINT_MODES:
        assert np.mean(np.isclose(a, b, atol=1e-3)) >= 0.995, mode
        assert abs(a.sum() / b.sum() - 1.0) <= 3.0 / np.sqrt(lit.sum()), (
            mode, what, a.sum() / b.sum(), int(lit.sum()))
    else:
        assert np.abs(a - b).max() <= 1e-3, (mode, np.abs(a - b).max())
        rel = np.abs(a - b)[lit] / peak
        assert np.percentile(rel, 99) <= 2e-3 and rel.max() <= 2e-2, (mode, what, rel.max())
        # PSNR over the quantity's range: coverage is in [0, 1], the glint in
        # [0, radiance] (every scene here has radiance 1)
        assert psnr(a, b, 1.0) >= 60.0, mode


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", sorted(SCENES))
def test_glsl_matches_numpy(gpu_ready, name, mode):
    frame, cam = core_frame(SCENES[name](), mode, POINT_SIZE if mode in POINT_MODES else SIZE)
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings))
    assert_twins_agree(gpu_out, cpu_out, mode)
    assert_twins_agree(gpu_out, cpu_out, mode, "glint")
    if mode not in POINT_MODES:
        assert_variances_agree(gpu_out, cpu_out)
    assert_alphas_agree(gpu_out["alpha"], cpu_out["alpha"])


@pytest.mark.parametrize("segments", [2, 3])
@pytest.mark.parametrize("name", ["dusk", "moving_light"])
def test_the_shutters_arcs_twins_agree(gpu_ready, name, segments):
    """The shutter in two arcs (FLAG_SPLIT, met at its middle) and in three (FLAG_SPLIT3,
    at its thirds: the bake's default), where the arcs bend most: the dusk's ripples and
    a light that moves."""
    scene = SCENES[name]()
    cam = scene.camera(*SIZE)
    frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1,
                           Settings("FULL_ELLIPTICAL", segments=segments), cam.view,
                           cam.projection, *SIZE)
    gpu_out = renderer.render_offscreen(frame)
    settings = device_settings(frame.settings)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1, settings)
    one = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                 Settings("FULL_ELLIPTICAL", segments=1))
    assert relative_l2(cpu_out["coverage"], one["coverage"]) > 0.02  # the arcs bend: 0.045 to 0.052
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")
    assert_variances_agree(gpu_out, cpu_out)


@pytest.mark.parametrize("mode, light", [
    ("TEMPORAL", "wide"), ("FULL", "wide"), ("FULL_ELLIPTICAL", "wide"),
    ("TEMPORAL", "sun"), ("FULL_ELLIPTICAL", "sun")])
def test_a_light_across_the_horizon_twins_agree(gpu_ready, mode, light):
    """A sun 2 degrees wide half a degree up over the calm sea, a fifth of its disk
    below the horizon (FLAG_HORIZON, method.horizon_share), and the sun's own 0.53
    degrees 0.2 degrees up, where the shutter's arcs are long against the disk
    (arc.visible_arc_fraction, method.swept_share): the twins agree, and the cut is no
    small part of the frame's light (without it numpy gives a fifth more in the filtered
    modes under the wide one, 7 % more under the sun)."""
    elevation, diameter, more = {"wide": (0.5, 2.0, 1.1), "sun": (0.2, 0.53, 1.05)}[light]
    scene = dataclasses.replace(SCENES["calm"](), light=sun(elevation, azimuth_deg=7.0,
                                                            diameter_deg=diameter))
    assert scene.light.crosses_horizon
    size = POINT_SIZE if mode in POINT_MODES else (4 * SIZE[0], 4 * SIZE[1])
    frame, cam = core_frame(scene, mode, size)
    gpu_out = renderer.render_offscreen(frame)
    settings = device_settings(frame.settings)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1, settings)
    assert_twins_agree(gpu_out, cpu_out, mode)
    if mode != "TEMPORAL":
        whole = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                       dataclasses.replace(settings, horizon=False))["coverage"]
        assert whole.sum() > more * cpu_out["coverage"].sum()


def assert_variances_agree(gpu_out, cpu_out):
    """The RDF's variance on the lit pixels (``lit_pixels``).  It is projected in the
    frame of the arc's foot point, which turns freely when the arc is a point: a float32
    rounding can tilt it.  Split at the shutter's middle, each arc is half as long and
    more of them are that short: measured over every scene, a dark pixel's variance
    differs by up to 85 % (the calm sea's; its coverage is 0 in both twins), a lit
    one's by up to 1.2 % (the dusk, circular), and 96 % of the dusk's lit pixels agree
    within 0.2 % (all of them unsplit)."""
    va, vb = gpu_out["variance"], cpu_out["variance"]
    lit = lit_pixels(gpu_out["coverage"], cpu_out["coverage"])
    close = np.isclose(va, vb, rtol=2e-3, atol=1e-9)
    assert lit.sum() >= MIN_LIT and close[lit].mean() >= 0.95
    assert np.all((np.abs(va - vb) <= 0.02 * np.abs(vb) + 1e-9)[lit])


def assert_alphas_agree(a, b):
    """The ocean's share of each pixel (core.geometry.ocean_coverage): the same pixels
    covered, and the same share to float32 rounding of the edges' geometry."""
    np.testing.assert_array_equal(a > 0, b > 0)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-3)


@pytest.mark.parametrize("cells", [1, 2, 8, 32])
@pytest.mark.parametrize("name", ["calm", "grazing"])
def test_glsl_cuts_lit_pixels_as_numpy_does(gpu_ready, name, cells):
    frame, cam = core_frame(SCENES[name](), "FULL_ELLIPTICAL")
    frame = dataclasses.replace(frame, settings=Settings("FULL_ELLIPTICAL", refine=cells))
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings))
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")
    assert cpu_out["coverage"].sum() > 0.1
    if name == "grazing":  # cut pixels on the horizon: their cells past it see no sea
        horizon = horizon_pixels(cam)
        assert (horizon & (cpu_out["coverage"] > 0)).any()
        assert np.abs(gpu_out["coverage"] - cpu_out["coverage"])[horizon].max() <= 1e-4


# at 96x54 the runs move these scenes' most: by 3 % and 12 % of the peak (dusk: 0.5 %)
@pytest.mark.parametrize("name", ["moving_light", "grazing"])
def test_the_coarse_runs_twins_agree_where_they_decide(gpu_ready, monkeypatch, name):
    """The coarse pass (method.refine_cells, shade_refined's loop) on its own: with the
    cells' thresholds raised until it changes the image (a pixel's, and a run's, own
    cells only where it is 0.1 % to 0.3 % lit: refine_weight), both twins change it alike."""
    from addon.core import method
    from addon.render import shader
    frame, cam = core_frame(SCENES[name](), "FULL_ELLIPTICAL")
    settings = device_settings(frame.settings)
    with monkeypatch.context() as patch:
        patch.setattr(method, "REFINE_FROM", 1e-3)
        patch.setattr(method, "REFINE_FULL", 3e-3)
        shader.free()  # compiled with the raised thresholds
        try:
            gpu_out = renderer.render_offscreen(frame)
            cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1, settings)
        finally:
            shader.free()
        full = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                      dataclasses.replace(settings, coarse=False))["coverage"]
    moved = np.abs(cpu_out["coverage"] - full)
    print(f"\ncoarse runs, {name}: {(moved > 2e-3 * full.max()).sum()} pixels moved, up to "
          f"{moved.max() / full.max():.3f} of the peak")
    assert moved.max() > 0.02 * full.max() and (moved > 2e-3 * full.max()).sum() >= 10
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")


def test_glsl_stays_accurate_far_from_the_origin_and_late(gpu_ready):
    """Positions 1e5 m out and t = 1e6 s: the CPU folds phases in float64."""
    scene = SCENES["glitter"]()
    from dataclasses import replace
    shift = np.array([1e5, -1e5, 0.0])
    far = replace(scene, eye=tuple(np.add(scene.eye, shift)),
                  target=tuple(np.add(scene.target, shift)), t1=1e6)
    frame, cam = core_frame(far, "FULL_ELLIPTICAL")
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings))
    assert cpu_out["coverage"].sum() > 0.1
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")


@pytest.mark.parametrize("specialize", [True, False])
def test_waves_past_the_uniform_block_come_from_the_texture(gpu_ready, monkeypatch, specialize):
    """More waves than the uniform block holds take the texture path (WAVES_IN_TEXTURE):
    the same image, here forced by shrinking the block to 4 waves."""
    from addon.render import source
    frame, cam = core_frame(SCENES["glitter"](), "FULL_ELLIPTICAL")
    with renderer.switched(specialize=specialize):
        block = renderer.render_offscreen(frame)
        monkeypatch.setattr(source, "WAVE_SLOTS_MAX", 4)
        renderer._UNIFORMS.clear()  # their block was sized for the old maximum
        assert renderer.uniforms(frame)[2] is None
        texture = renderer.render_offscreen(frame)
    renderer._UNIFORMS.clear()
    for what in ("coverage", "variance", "glint"):
        np.testing.assert_allclose(texture[what], block[what], rtol=0, atol=1e-6, err_msg=what)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings))
    assert_twins_agree(texture, cpu_out, "FULL_ELLIPTICAL")


def test_a_culled_loop_keeps_its_count_in_the_uniform_block():
    """Unrolled, a loop's early exits are only lane masks (README, performance): a culled
    loop reads its count at run time; one that never leaves early has it compiled in."""
    from addon.render import source
    f = source.FLAGS
    dynamic = "#define u_wave_count int(u_params.size_count.z)"
    assert dynamic in source.specialization(f["classify"] | f["cull"], 32)
    assert "#define u_wave_count 32\n" in source.specialization(f["classify"], 32)
    assert "#define u_wave_count 32\n" in source.specialization(f["cull"], 32)  # point


def test_block_counts_reads_the_slots_that_the_shader_reads():
    """The wave count and flags come back from the std140 slots the GLSL macros read
    (size_count.z and .w), counted from the block's declared fields."""
    from addon.render import frame as frame_module
    from addon.render import source
    floats = {"mat4": 16, "vec4": 4}
    names = [name for _, name in source.PARAMS_FIELDS]
    offset = sum(floats[kind] for kind, _ in source.PARAMS_FIELDS[:names.index("size_count")])
    assert "#define u_wave_count int(u_params.size_count.z)" in source.GENERIC
    assert "#define u_flags int(u_params.size_count.w)" in source.GENERIC
    assert (frame_module.WAVE_COUNT_SLOT, frame_module.FLAGS_SLOT) == (offset + 2, offset + 3)
    scene = SCENES["glitter"]()
    frame, _ = core_frame(scene, "FULL_ELLIPTICAL")
    count, flags = frame_module.block_counts(frame_module.uniforms(frame)[0])
    assert count == len(scene.waves)
    assert flags & source.FLAGS["sun"] and flags & source.FLAGS["classify"]
    assert not flags & source.FLAGS["light_moves"]


@pytest.mark.parametrize("segments", [1, 2, 3])
def test_the_packed_turn_gives_the_shutters_start_and_inner_ends(segments):
    """The turn row's numbers t = tan(d / 2) rotate a wave's phase as waves_lib.glsl's
    wave_turn_by does it in float32: by d (x, the shutter's start), by (1 - f) d at the
    inner ends' fractions f (y and w: the middle, or the thirds), to 1e-6 for phase
    advances of several turns, d = pi (where t is held finite) and d = 0 included."""
    from addon.core.waves import Waves
    from addon.render.frame import pack_waves
    waves = Waves.from_lists(np.full(9, 0.1), np.linspace(0.05, 80.0, 9), np.zeros(9))
    shutter = np.concatenate([[0.0, np.pi, 3.0 * np.pi, -np.pi], np.linspace(0.1, 40.0, 5)])
    inner = {1: (0.5, 1.0), 2: (0.5, 1.0), 3: (1.0 / 3.0, 2.0 / 3.0)}[segments]
    for d in shutter:
        turn_time = d / waves.omega[0]
        turn = pack_waves(waves, (0.0, 0.0), 0.0, turn_time, segments)[1]
        advance = waves.omega * turn_time
        for column, share in ((0, 1.0), (1, 1.0 - inner[0]), (3, 1.0 - inner[1])):
            t = turn[:, column]
            assert np.all(np.isfinite(t)) and np.all(np.abs(t) <= 1e18)
            for phase in np.linspace(-3.0, 3.0, 7, dtype=np.float32):
                c, s = np.cos(phase), np.sin(phase)
                t2 = t * t
                turned = (c * (1.0 - t2) - 2.0 * t * s) / (1.0 + t2)  # wave_turn_by
                assert turned.dtype == np.float32
                np.testing.assert_allclose(turned, np.cos(phase + share * advance), atol=1e-6,
                                           err_msg=f"d = {d}, column {column}")
    with pytest.raises(ValueError, match="1 to 3 segments"):
        pack_waves(waves, (0.0, 0.0), 0.0, 1.0, 4)


def test_a_culled_shader_serves_every_wave_count_of_its_octave(gpu_ready):
    """A slider dragged over the wave count compiles one culled shader an octave (its
    uniform block padded to a power of two), not one a count, and a padded block draws
    the numpy twin's image."""
    from addon.render import shader, source
    f = source.FLAGS
    culled = f["classify"] | f["cull"]
    assert [source.wave_slots(n, culled) for n in (1, 8, 9, 16, 17, 30, 512, 513)] == [
        8, 8, 16, 16, 32, 32, 512, 0]
    assert source.wave_slots(30, f["classify"]) == 30 and source.wave_slots(30) == 512
    scene = SCENES["glitter"]()
    used = []
    for count in (29, 30, 31, 32):
        sea = dataclasses.replace(scene, waves=scene.waves.subset(np.arange(count)))
        frame, cam = core_frame(sea, "FULL_ELLIPTICAL")
        flags = renderer.block_counts(renderer.uniforms(frame)[0])[1]
        assert source.culls(flags)
        used.append(shader.get("data", flags, count))
        if count == 29:
            cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                             frame.settings)
            assert_twins_agree(renderer.render_offscreen(frame), cpu_out, "FULL_ELLIPTICAL")
    assert all(sh is used[0] for sh in used)  # one shader for 29-32 waves


def test_glsl_against_the_brute_force_reference(gpu_ready):
    """The core issue's bound, on the GPU path: 5x better than point sampling."""
    scene = SCENES["glitter"]()
    cam = scene.camera(96, 54)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=24, temporal=4)
    errors = {}
    for mode in ("OFF", "FULL_ELLIPTICAL"):
        frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(mode),
                               cam.view, cam.projection, 96, 54)
        errors[mode] = relative_l2(renderer.render_offscreen(frame)["coverage"], ref.coverage)
    assert errors["FULL_ELLIPTICAL"] * 5 <= errors["OFF"], errors


def blender_frame(scene):
    view, proj, w, h = glint_scene.camera_matrices(scene)
    ocean = next(o for o in scene.objects if o.glint.is_ocean)
    return glint_scene.frame_for(ocean, scene, view, proj, w, h)


def test_blender_scene_through_both_twins(gpu_ready, empty_file):
    ocean, _, _ = make_ocean_scene(empty_file)
    ocean.location = (5.0, -3.0, 0.0)
    ocean.rotation_euler = (0.0, 0.0, 0.3)
    frame = blender_frame(empty_file)
    assert frame.t1 == pytest.approx(240 / 24) and frame.t0 == pytest.approx(239 / 24)
    gpu_out = renderer.render_offscreen(frame)
    cam = Camera(frame.view, frame.projection, frame.width, frame.height)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings), frame.frame_time, extent=frame.extent)
    assert cpu_out["coverage"].sum() > 0.5  # the camera sees the glitter path
    assert_twins_agree(gpu_out, cpu_out, "FULL_ELLIPTICAL")
    assert_alphas_agree(gpu_out["alpha"], cpu_out["alpha"])


@pytest.mark.parametrize("srgb", [False, True])
@pytest.mark.parametrize("display", ["GLINT", "COMBINED"])
def test_viewport_drawing_inside_an_offscreen(gpu_ready, empty_file, display, srgb):
    """The viewport's own draw code, with the camera's matrices, depth-tested: what the
    bake's passes look like through the view transform's table (the numpy twin,
    ``core.display``), under what the framebuffer already holds."""
    import gpu

    from addon import world
    from addon.core.display import display_to_overlay, display_transform, srgb_to_linear
    make_ocean_scene(empty_file)
    empty_file.world = sky_world()
    empty_file.glint.viewport_display = display
    view, proj, w, h = glint_scene.camera_matrices(empty_file)
    env = world.environment_map(empty_file) if display == "COMBINED" else None
    ocean = next(o for o in empty_file.objects if o.glint.is_ocean)
    frame = glint_scene.frame_for(ocean, empty_file, view, proj, w, h, env=env)
    data = renderer.render_offscreen(frame)
    # the viewport draws the ocean's quad where a pixel's centre is on it, unblended: the
    # bake's passes there, not premultiplied by the ocean's share of the pixel
    rays = pixel_rays(Camera(frame.view, frame.projection, w, h))
    centre = rays.valid & in_extent(rays.hit, frame.extent)
    share = np.where(centre, data["alpha"], 1.0)[..., None]
    data = {name: (value / share if name in ("glint", "combined") else value)
            for name, value in data.items()}
    lut = view_transform.table(empty_file)
    if display == "COMBINED":
        shown = display_transform(lut, data["combined"])
        alpha = np.ones_like(data["alpha"])
    else:
        shown = np.maximum(display_transform(lut, data["glint"])
                           - display_transform(lut, np.zeros(3)), 0.0)
        alpha = shown.max(-1)
    under = np.array([0.1, 0.2, 0.0, 0.4])  # an overlay's premultiplied colour
    under_linear = under.copy()
    if srgb:  # what the overlay buffer shows as the display colour, and its texels decoded
        shown = display_to_overlay(shown)
        under_linear[:3] = srgb_to_linear(under[:3])
    sea = centre
    assert ((data["alpha"] > 0) & (data["alpha"] < 1)).any()  # edges the bake antialiases
    offscreen = gpu.types.GPUOffScreen(w, h, format="RGBA32F")
    try:
        with offscreen.bind():
            fb = gpu.state.active_framebuffer_get()
            for depth, expect_water in ((1.0, True), (0.0, False)):
                fb.clear(color=tuple(under), depth=depth)
                assert draw.draw_viewport(empty_file, view, proj, w, h, lut=lut,
                                          srgb_target=srgb) == 1
                rgba = renderer.read_rgba(fb, w, h).astype(np.float64)
                if expect_water:
                    want = under_linear + np.concatenate([shown, alpha[..., None]], -1) * 0.6
                    lit = sea & (alpha > 0.01)
                    assert lit.sum() > 100, lit.sum()
                    # the overlay's copy is a half-float texture: 1e-3 of its 0.4
                    np.testing.assert_allclose(rgba[sea], want[sea], atol=2e-3)
                    np.testing.assert_allclose(rgba[~sea], np.broadcast_to(under, rgba[~sea].shape),
                                               atol=1e-6)
                else:  # a scene nearer everywhere hides the ocean: the overlay stays
                    np.testing.assert_allclose(rgba, np.broadcast_to(under, rgba.shape),
                                               atol=1e-6)
    finally:
        offscreen.free()
    if display == "COMBINED":  # the sky shows in the water, Fresnel-weighted
        assert np.median(data["env"][data["alpha"] > 0][:, 2]) > 0.02


def test_a_deleted_light_is_reported_not_raised(gpu_ready, empty_file):
    ocean, sun, _ = make_ocean_scene(empty_file)
    ocean.glint.light = sun
    view, proj, w, h = glint_scene.camera_matrices(empty_file)
    bpy.data.objects.remove(sun)
    import gpu
    offscreen = gpu.types.GPUOffScreen(w, h)
    try:
        with offscreen.bind():
            lut = view_transform.table(empty_file)
            assert draw.draw_viewport(empty_file, view, proj, w, h, lut=lut) == 0
    finally:
        offscreen.free()
    assert any("no light" in m for m in status.errors_for(ocean))


CPU_ONLY = {  # core functions with no per-pixel GLSL twin, and why
    "waves": {"from_lists", "empty", "validate", "fold_phases", "wave_arrays", "wave_slopes",
              "wave_normal"},  # CPU set-up; the GLSL accumulates slopes inside shade_points
    "geometry": {"look_at", "perspective", "orthographic", "looking_at", "at", "validate",
                 "point_light_radiance", "sun_radiance",
                 "normalize",  # safe_normalize: GLSL's normalize is a built-in
                 "pixel_centres",  # the GLSL has gl_FragCoord
                 "ocean_edges",  # the GLSL evaluates each edge inside ocean_coverage
                 "plane_depth",  # the bake's Z pass: affine in the pixel, on the CPU
                 "window_projection"},  # a render border: the projection the GLSL takes
    "method": {"sample_times", "render", "validate",  # the renderer passes their results
               # the GLSL runs the cells in shade_refined's loop, after the whole
               # pixel in the same loop (a lane pays for a loop's later passes only if
               # it or a neighbour needs them, for an if's body always)
               "refine_cells",
               # the loop walks the runs itself, a run at a time (its first, width)
               "coarse_runs"},
    "rdf": {"smoothstep", "sym2",  # GLSL built-ins: smoothstep, mat2
            "aliasing_suffix"},  # per frame on the CPU; the GLSL reads it with the waves
    # the map is built on the CPU, once per World; the GLSL only looks it up
    "display": {"lut_radiance", "lut_nodes"},  # the table's nodes, filled on the CPU
    "environment": {"latlong_directions", "row_elevations", "blur_rows", "blur_columns",
                    "spherical_blur", "horizontal_irradiance", "prefilter", "constant"},
    # a draw's Halton points are uniforms and its passes a loop in jittered_coverage; how
    # many a draw takes is the renderer's choice; the mean of the draws is the blending
    "supersample": {"radical_inverse", "pass_point", "supersample", "samples_per_draw"},
}
TWINNED_MODULES = ("waves", "geometry", "arc", "rdf", "table", "method", "environment",
                   "display", "supersample", "optics")


def test_every_per_pixel_core_function_has_a_glsl_twin():
    glsl = "\n".join(p.read_text() for p in shader_dir().glob("*.glsl"))
    defined = set(re.findall(r"^\s*\w+\s+(\w+)\s*\([^;]*$", glsl, flags=re.M))
    core = Path(__file__).resolve().parents[2] / "addon" / "core"
    missing = {}
    for module in TWINNED_MODULES:
        names = set(re.findall(r"^def (\w+)\(", (core / f"{module}.py").read_text(), re.M))
        names = {n for n in names if not n.startswith("_")} - CPU_ONLY.get(module, set())
        if module == "table":
            names &= {"table_lookup", "table_axis", "line_integral"}  # the rest: precompute
        if names - defined:
            missing[module] = sorted(names - defined)
    assert not missing


def test_displaced_surface_keeps_the_shading(gpu_ready, empty_file):
    """Displacement moves the drawn surface (a grid), never what a pixel shows."""
    import gpu
    ocean, _, _ = make_ocean_scene(empty_file, size=150.0)
    view, proj, w, h = glint_scene.camera_matrices(empty_file)
    frame = blender_frame(empty_file)
    assert renderer.surface_vertices(frame, (0.0, 0.0)).shape == (4, 2)
    images = {}
    offscreen = gpu.types.GPUOffScreen(w, h, format="RGBA32F")
    try:
        with offscreen.bind():
            fb = gpu.state.active_framebuffer_get()
            for amount in (0.0, 1.0):
                ocean.glint.displacement = amount
                fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
                lut = view_transform.table(empty_file)
                assert draw.draw_viewport(empty_file, view, proj, w, h, lut=lut) == 1
                images[amount] = renderer.read_rgba(fb, w, h)[..., :3]
    finally:
        offscreen.free()
    grid = renderer.surface_vertices(blender_frame(empty_file), (0.0, 0.0))
    assert grid.shape == (6 * (renderer.GRID - 1) ** 2, 2)
    both = (images[0.0] > 0) & (images[1.0] > 0)
    assert both.sum() > 20
    np.testing.assert_allclose(images[1.0][both], images[0.0][both], rtol=1e-5, atol=1e-7)


def test_supersampling_passes_are_the_numpy_twins_average(gpu_ready):
    """GPU supersampling (jittered projections, summed on the GPU) against numpy OFF renders
    of the same sub-pixel offsets and times."""
    scene = SCENES["moving_light"]()
    frame, _ = core_frame(scene, "FULL")
    passes = renderer.supersample_frames(frame, 2, 2)
    assert len(passes) == 8
    gpu_out = renderer.render_accumulated(passes)
    cpu = np.mean([render(p.waves, Camera(p.view, p.projection, *SIZE), p.light, p.t0, p.t1,
                          p.settings, p.frame_time)["coverage"] for p in passes], axis=0)
    assert_twins_agree(gpu_out, {"coverage": cpu}, "FULL")  # an average: filtered
    # 1 x 1 x 1 is point sampling at the middle of the shutter
    from dataclasses import replace
    single = renderer.render_accumulated(renderer.supersample_frames(frame, 1, 1))
    mid = replace(frame, settings=Settings("OFF"), frame_time=0.5 * (frame.t0 + frame.t1))
    np.testing.assert_array_equal(single["coverage"], renderer.render_offscreen(mid)["coverage"])


@pytest.mark.parametrize("name", sorted(SCENES))
def test_halton_passes_are_the_numpy_twins(gpu_ready, name):
    """The baseline's passes (``core.supersample``: each pixel its own sample, from a
    hash both twins compute in 32-bit integers) summed on the GPU, against numpy's mean
    of the same passes; point samples, so compared as point modes are."""
    from addon.core.supersample import supersample
    scene = SCENES[name]()
    frame, cam = core_frame(scene, "OFF", POINT_SIZE)
    gpu_out = renderer.render_accumulated(renderer.jittered_frames(frame, 4))
    cpu = supersample(scene.waves, cam, scene.light, scene.t0, scene.t1, 4)
    assert_twins_agree(gpu_out, cpu, "OFF")
    if name == "calm":
        # the same samples, not merely the same statistics: where waves are resolved,
        # most lit pixels agree exactly (where they alias, float32 and float64 phases
        # pick unrelated points of a wave, as in every point-sampled mode)
        lit = (gpu_out["coverage"] > 0) | (cpu["coverage"] > 0)
        assert np.mean(gpu_out["coverage"][lit] == cpu["coverage"][lit]) >= 0.9


def test_a_draw_of_many_halton_passes_sums_what_they_draw_one_by_one(gpu_ready):
    """The baseline's draws each loop over a run of passes: one draw of 12, three of 4 and
    twelve of 1 give the same samples, so the same means to rounding, and the alpha pass
    is each pixel's share of samples on the sea (numpy's), not the zero that "ADDITIVE"
    blending left it at."""
    from addon.core.supersample import supersample
    scene = SCENES["dusk"]()
    frame, cam = core_frame(scene, "OFF", POINT_SIZE)
    outs = [renderer.render_accumulated(renderer.jittered_frames(frame, 12, per_draw=n))
            for n in (12, 4, 1)]
    cpu = supersample(scene.waves, cam, scene.light, scene.t0, scene.t1, 12)
    assert outs[0]["coverage"].sum() * 12 >= 50, "too few hits to compare"
    for out in outs[1:]:
        for what in ("coverage", "glint", "fresnel", "alpha"):
            np.testing.assert_allclose(out[what], outs[0][what], rtol=0, atol=2e-6,
                                       err_msg=what)
    share = outs[0]["alpha"]
    assert np.sum((share > 0) & (share < 1)) >= 100  # the horizon's row: in part on the sea
    assert np.mean(np.isclose(share, cpu["alpha"], atol=1e-6)) >= 0.999


def test_the_halton_draws_cover_each_pass_once_within_the_loop_budget():
    """``jittered_frames`` cuts the passes into runs of at most a draw's share; each
    draw's uniform block holds its runs' Halton points and zeros past them."""
    from addon.core import rdf, supersample
    from addon.render.frame import pass_points, samples_of, uniforms
    from addon.render.source import PARAMS_FIELDS
    scene = SCENES["calm"]()
    frame, _ = core_frame(scene, "OFF")
    draws = renderer.jittered_frames(frame, 600, 7)
    per = supersample.samples_per_draw(len(scene.waves))
    assert per == supersample.DRAW_SAMPLES == 256
    assert [d.jitter for d in draws] == [(7, 256), (263, 256), (519, 88)]
    assert sum(samples_of(d) for d in draws) == 600 and samples_of(frame) == 1
    points = pass_points(draws[2])
    np.testing.assert_array_equal(points[:88, :3], [supersample.pass_point(i)
                                                    for i in range(519, 607)])
    assert not points[88:].any() and not points[:, 3].any()
    floats = sum(16 if kind == "mat4" else 4 for kind, _ in PARAMS_FIELDS[:-1])
    params = uniforms(draws[2])[0]
    assert params.size == floats + 4 * supersample.DRAW_SAMPLES
    np.testing.assert_array_equal(params[floats:].reshape(-1, 4), points)
    for n in (0, per + 1):
        with pytest.raises(ValueError, match="passes of these waves"):
            renderer.jittered_frames(frame, 8, per_draw=n)
    for waves in (0, 8, 1000, 30000, 10 ** 6):  # a pixel's loops: each pass, its waves
        per = supersample.samples_per_draw(waves)
        assert 1 <= per <= supersample.DRAW_SAMPLES
        assert per == 1 or per * (waves + 2) <= rdf.LOOP_BUDGET
        assert per == supersample.DRAW_SAMPLES or (per + 1) * (waves + 2) > rdf.LOOP_BUDGET


def test_halton_env_twins_agree_where_nothing_aliases(gpu_ready):
    """The baseline's environment and water passes: mirror lookups at the samples."""
    from addon.core import environment as env_mod
    from addon.core import rdf
    from addon.core.scenes import sky
    from addon.core.supersample import supersample
    env = env_mod.prefilter(sky(env_mod.latlong_directions(64)))
    scene = SCENES["calm"]()
    frame, cam = core_frame(scene, "OFF")
    frame = dataclasses.replace(frame, env=env, water_color=(0.02, 0.05, 0.06))
    gpu_out = renderer.render_accumulated(renderer.jittered_frames(frame, 4))
    cpu = supersample(scene.waves, cam, scene.light, scene.t0, scene.t1, 4, env,
                      (0.02, 0.05, 0.06))
    rays = pixel_rays(cam)
    freq = rdf.screen_frequency(scene.waves.k, rays.dpdx.reshape(-1, 3),
                                rays.dpdy.reshape(-1, 3)).reshape(*rays.valid.shape, -1)
    resolved = rays.valid & (freq.max(-1) < 0.25)
    assert resolved.mean() > 0.2 and cpu["env"][resolved].mean() > 0.05
    for what in ("env", "water"):
        close = np.isclose(gpu_out[what], cpu[what], atol=1e-3).all(-1)
        assert close[resolved].mean() >= 0.995, what


def test_jitter_moves_the_sample_by_a_sub_pixel_offset():
    proj = np.eye(4)
    shifted = renderer.jitter_projection(proj, 0.25, -0.5, 100, 50)
    ndc = shifted @ np.array([0.0, 0.0, 0.0, 1.0])
    assert ndc[0] == pytest.approx(2 * 0.25 / 100) and ndc[1] == pytest.approx(-2 * 0.5 / 50)


def test_a_failed_viewport_callback_is_shown_in_every_ocean_panel(empty_file):
    ocean, _, _ = make_ocean_scene(empty_file)
    status.report_viewport_error("Glint viewport drawing failed: boom")
    try:
        assert "Glint viewport drawing failed: boom" in status.errors_for(ocean)
    finally:
        status.resolve(status.VIEWPORT_KEY)
    assert status.errors_for(ocean) == []


def test_the_oceans_edges_twins_agree(gpu_ready):
    """An ocean rectangle whose sides, far side and a corner are in view, with the World:
    both twins find each pixel's share of it (the alpha) and premultiply every pass by
    it, shading a pixel whose centre is off the ocean nearer in."""
    from addon.core.scenes import sky_map
    scene = SCENES["calm"]()
    cam = Camera.looking_at((0.0, 0.0, 6.0), (14.0, 2.0, 0.0), np.radians(60), *SIZE)
    extent = (2.0, -6.0, 30.0, 5.0)
    env = sky_map()
    frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1,
                           Settings("FULL_ELLIPTICAL"), cam.view, cam.projection, *SIZE,
                           extent=extent, env=env, water_color=(0.02, 0.05, 0.06))
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings), extent=extent, env=env,
                     water_color=frame.water_color)
    alpha = cpu_out["alpha"]
    edges = (alpha > 0) & (alpha < 1)
    assert edges.sum() > 100 and (alpha == 1).sum() > 500 and (alpha == 0).sum() > 500
    assert_alphas_agree(gpu_out["alpha"], alpha)
    for name in ("env", "water"):
        a, b = gpu_out[name], cpu_out[name]
        peak = b.max()
        assert np.abs(a - b)[edges].max() <= 2e-3 * peak, name
        # premultiplied: the share of the pixel times what covers it
        assert (b[edges].sum(-1) < b[alpha == 1].sum(-1).max()).all()


@pytest.mark.parametrize("mode", ["TEMPORAL", "FULL", "FULL_ELLIPTICAL"])
@pytest.mark.parametrize("name", ["glitter", "moving_light"])
def test_a_view_moving_in_the_shutter_twins_agree(gpu_ready, name, mode):
    """The camera turned 4 degrees between the shutter's ends: each pixel's arc runs from
    its ray through the start's view (FLAG_VIEW_MOVES, u_inv_vp_start) to the end's."""
    from addon.core.scenes import sky_map
    scene = SCENES[name]()
    size = POINT_SIZE if mode in POINT_MODES else SIZE
    end = scene.camera(*size)
    aim = np.asarray(scene.target, np.float64) - np.asarray(scene.eye, np.float64)
    turn = np.radians(4.0)
    aim = np.array([np.cos(turn) * aim[0] - np.sin(turn) * aim[1],
                    np.sin(turn) * aim[0] + np.cos(turn) * aim[1], aim[2]])
    start = Camera.looking_at(scene.eye, np.asarray(scene.eye) + aim, scene.fov, *size)
    env = sky_map()
    frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(mode),
                           end.view, end.projection, *size, env=env, view_start=start.view)
    gpu_out = renderer.render_offscreen(frame)
    cpu_out = render(frame.waves, end, frame.light, frame.t0, frame.t1,
                     device_settings(frame.settings), env=env, camera_start=start)
    still = render(frame.waves, end, frame.light, frame.t0, frame.t1,
                   device_settings(frame.settings), env=env)
    assert relative_l2(cpu_out["coverage"], still["coverage"]) > 0.1  # the turn shows
    assert_twins_agree(gpu_out, cpu_out, mode)
    assert_twins_agree(gpu_out, cpu_out, mode, "glint")
    a, b = gpu_out["env"], cpu_out["env"]
    if mode in POINT_MODES:
        # each wave's sample flips at a float32 rounding where it aliases: as for a still
        # view (75 % and 90 % of pixels within 1e-3 here, either way), the totals
        assert a.sum() / b.sum() == pytest.approx(1.0, abs=2e-3)
    else:  # test_glsl_env's bounds
        assert np.percentile(np.abs(a - b), 99.5) <= 5e-4 and np.abs(a - b).max() <= 2e-3
