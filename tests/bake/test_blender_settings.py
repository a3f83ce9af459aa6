"""Glint follows Blender's own settings, read in one place (``addon/scene.py``): the render's
motion blur, the frame step, render visibility, the unit scale and the light's exposure and
temperature (the latter against Cycles)."""

import bpy
import numpy as np
import pytest

from addon import bake, exr
from addon import scene as glint_scene
from addon.core.geometry import sun_radiance
from addon.core.reference import relative_l2
from tests.bake.cycles_ref import render_alpha, render_cycles
from tests.support.blender import make_ocean_scene, read_bake, wavy_sea


@pytest.fixture
def sea(registered):
    return wavy_sea((64, 36), 8)


def test_the_scenes_motion_blur_gives_the_shutter(sea):
    scene, ocean, _, _ = sea
    fps = scene.render.fps / scene.render.fps_base
    ocean.glint.shutter, ocean.glint.shutter_position = 1.0, "END"
    scene.render.use_motion_blur = False  # no motion blur: the ocean's own interval
    assert glint_scene.shutter(ocean, scene)[2] == "ocean"
    frame = bake.frame_inputs(scene, 240)[0]
    assert (frame.t0, frame.t1) == pytest.approx((239 / fps, 240 / fps))
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter, scene.render.motion_blur_position = 0.5, "CENTER"
    assert glint_scene.shutter(ocean, scene) == (0.5, "CENTER", "scene")
    frame = bake.frame_inputs(scene, 240)[0]
    assert (frame.t0, frame.t1) == pytest.approx((239.75 / fps, 240.25 / fps))
    ocean.glint.use_scene_shutter = False  # the ocean's own, motion blur or not
    frame = bake.frame_inputs(scene, 240)[0]
    assert (frame.t0, frame.t1) == pytest.approx((239 / fps, 240 / fps))


def test_a_bake_follows_the_frame_step(sea):
    scene, _, _, _ = sea
    scene.frame_start, scene.frame_end, scene.frame_step = 1, 7, 3
    assert list(bake.parse_frames("", scene)) == [1, 4, 7]
    assert list(bake.parse_frames("2-4", scene)) == [2, 3, 4]  # a range given: every frame


def test_a_bake_follows_render_visibility(sea):
    scene, ocean, _, _ = sea
    assert bake.frame_inputs(scene, 240)
    ocean.hide_render = True
    with pytest.raises(glint_scene.GlintInputError, match="no Glint ocean that renders"):
        bake.frame_inputs(scene, 240)
    ocean.hide_render = False
    ocean.hide_set(True)  # the eye: the viewport hides it, a render does not
    assert len(bake.frame_inputs(scene, 240)) == 1
    assert glint_scene.visible_oceans(scene) == []
    ocean.hide_set(False)
    group = bpy.data.collections.new("Sea")
    scene.collection.children.link(group)
    group.objects.link(ocean)
    scene.collection.objects.unlink(ocean)
    bpy.context.view_layer.layer_collection.children["Sea"].exclude = True
    with pytest.raises(glint_scene.GlintInputError, match="no Glint ocean that renders"):
        bake.frame_inputs(scene, 240)
    bpy.context.view_layer.layer_collection.children["Sea"].exclude = False
    group.hide_render = True
    with pytest.raises(glint_scene.GlintInputError, match="no Glint ocean that renders"):
        bake.frame_inputs(scene, 240)


def test_the_fallback_light_renders_and_is_named(sea):
    """Without a light of its own an ocean reflects the first light that renders, and the
    bake says which; its own light hidden from renders is an error, not a silent swap."""
    scene, ocean, sun, _ = sea
    other = bpy.data.objects.new("Moon", bpy.data.lights.new("Moon", "SUN"))
    other.rotation_euler = sun.rotation_euler
    scene.collection.objects.link(other)
    sun.hide_render = True
    assert glint_scene.find_light(ocean, scene, render=True).name == "Moon"
    assert glint_scene.find_light(ocean, scene).name == "Sun"  # the viewport sees the Sun
    lines = []
    list(bake.bake_steps(scene, range(240, 241), str(bpy.app.tempdir) + "/fb_####.exr",
                         report=lines.append))
    assert any("reflects 'Moon'" in line for line in lines), lines
    ocean.glint.light = sun
    with pytest.raises(glint_scene.GlintInputError, match="'Sun' is hidden from renders"):
        bake.frame_inputs(scene, 240)


def moonlit_layer(scene, ocean, sun, sea=False):
    """A view layer "Night" lit by a Moon, the Sun at half its strength, where the Sun's
    collection is excluded; the ocean takes each layer's first light that renders (and
    has a collection "Sea" of its own, after the lights', with ``sea``)."""
    ocean.glint.light = None
    moon = bpy.data.objects.new("Moon", bpy.data.lights.new("Moon", "SUN"))
    moon.rotation_euler = sun.rotation_euler
    moon.data.angle, moon.data.energy = sun.data.angle, 0.5 * sun.data.energy
    scene.collection.objects.link(moon)
    for name, obj in (("Suns", sun), ("Moons", moon), ("Sea", ocean))[:3 if sea else 2]:
        group = bpy.data.collections.new(name)
        scene.collection.children.link(group)
        group.objects.link(obj)
        scene.collection.objects.unlink(obj)
    night = scene.view_layers.new("Night")
    night.layer_collection.children["Suns"].exclude = True
    return night


def test_a_bake_writes_each_view_layer_that_renders(sea, tmp_path):
    """One file holds each view layer Blender would render, under its name, each with what
    renders in it (here the Sun, and where its collection is excluded the Moon, at half
    its strength); a layer without the ocean is empty and said; a layer not used for
    rendering is not baked; Render Single Layer keeps the window's layer only (the Bake
    dialog's), as Blender does, and is ignored from the command line."""
    scene, ocean, sun, _ = sea
    night = moonlit_layer(scene, ocean, sun, sea=True)
    scene.view_layers.new("Dry").layer_collection.children["Sea"].exclude = True
    lines = []

    def baked(name, **kwargs):
        path = bake.bake(scene, [240], str(tmp_path / f"{name}_####.exr"),
                         report=lines.append, **kwargs).written[0]
        channels, header = exr.read_channels(path)
        assert {c.split(".")[0] for c in channels} == set(header["glint.view_layers"].split(","))
        return channels, header["glint.view_layers"]

    channels, layers = baked("all")
    assert layers == "ViewLayer,Night,Dry"
    assert any("view layer 'Dry' shows no Glint ocean" in line for line in lines), lines
    assert not channels["Dry.Combined.A"].any() and not channels["Dry.Glint.R"].any()
    assert (channels["Dry.Depth.Z"] == bake.BACKGROUND_Z).all()
    day, moonlit = channels["ViewLayer.Glint.R"], channels["Night.Glint.R"]
    assert day.sum() > 0.0
    np.testing.assert_allclose(moonlit, 0.5 * day, rtol=1e-5, atol=1e-7 * day.max())
    np.testing.assert_array_equal(channels["Night.GlintCoverage.X"],
                                  channels["ViewLayer.GlintCoverage.X"])
    scene.view_layers["ViewLayer"].use = False
    assert baked("used")[1] == "Night,Dry"
    scene.render.use_single_layer = True
    assert baked("cli")[1] == "Night,Dry"  # the command line renders every used layer
    assert baked("dialog", view_layer=scene.view_layers["ViewLayer"])[1] == "ViewLayer"
    with pytest.raises(glint_scene.GlintInputError,
                       match="view layer 'Dry' of scene 'Scene' has no Glint ocean"):
        bake.bake(scene, [240], str(tmp_path / "dry_####.exr"), report=lines.append,
                  view_layer=scene.view_layers["Dry"])
    scene.render.use_single_layer = False
    night.use = False
    scene.view_layers["Dry"].use = False
    with pytest.raises(glint_scene.GlintInputError, match="renders no view layer"):
        bake.bake(scene, [240], str(tmp_path / "none_####.exr"), report=lines.append)


def test_the_view_layers_of_a_frame_share_the_shutters_moves(sea, monkeypatch):
    """The frame's layers are read together: the shutter's moves are made once for every
    layer (each ocean's light found in its own layer, each ocean moved once), and each
    layer's Frames are what the layer alone gives."""
    scene, ocean, sun, _ = sea
    moonlit_layer(scene, ocean, sun)
    layers = list(scene.view_layers)
    alone = [bake.frame_inputs(scene, 240, view_layer=layer) for layer in layers]
    calls = []

    def counted(name):
        own = getattr(glint_scene, name)

        def call(oceans, *args):
            calls.append((name, [o.name for o in oceans], args[2:]))
            return own(oceans, *args)
        return call
    for name in ("interval_lights", "interval_views"):
        monkeypatch.setattr(glint_scene, name, counted(name))
    together = bake.layer_inputs(scene, 240, layers)
    assert [c[0] for c in calls] == ["interval_lights", "interval_views"], calls
    assert calls[0][1] == [ocean.name] * 2 and calls[1][1] == [ocean.name]
    assert [layer.name for layer in calls[0][2][1]] == ["ViewLayer", "Night"]
    assert list(together) == ["ViewLayer", "Night"]
    for frames, own in zip(together.values(), alone, strict=True):
        assert len(frames) == len(own) == 1  # every input the image depends on, hashed
        assert bake.parameter_hash(frames, "gpu", False) == bake.parameter_hash(own, "gpu",
                                                                                 False)
    lights = [np.asarray(frames[0].light.radiance) for frames in together.values()]
    np.testing.assert_allclose(lights[1], 0.5 * lights[0], rtol=1e-6)


def test_gravity_is_physical_whatever_the_unit_scale(sea):
    """Wave lengths are in Blender units; at 1 cm a unit, 9.81 m/s^2 is 981 units/s^2 and
    the same waves run 10x faster in units per second."""
    scene, ocean = sea[0], sea[1]
    one = bake.frame_inputs(scene, 240)[0]
    scene.unit_settings.scale_length = 0.01
    scaled = bake.frame_inputs(scene, 240)[0]
    assert scaled.waves.gravity == pytest.approx(100.0 * one.waves.gravity)
    np.testing.assert_allclose(scaled.waves.omega, 10.0 * one.waves.omega)
    assert bake.parameter_hash([scaled], "gpu", False) != bake.parameter_hash([one], "gpu",
                                                                             False)
    # an ocean linked into a second scene of another unit scale takes the scene baked
    other = bpy.data.scenes.new("Metres")
    other.collection.objects.link(ocean)
    other.unit_settings.scale_length = 1.0
    assert glint_scene.ocean_waves(ocean, other).gravity == pytest.approx(one.waves.gravity)
    assert glint_scene.ocean_waves(ocean, scene).gravity == pytest.approx(
        scaled.waves.gravity)


def test_light_exposure_and_temperature_against_cycles(sea):
    """A flat mirror's plateau under a sun with exposure 1 and a 2500 K temperature equals
    Cycles' to float32 in every channel (as the plain flat mirror does, test_cycles.py).
    A Blender without a light's exposure and temperature (4.2 LTS) renders the sun's own
    colour, and so must Glint."""
    scene, ocean, sun, _ = sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    sun.data.angle, sun.data.energy = np.radians(20.0), 3.0
    expected = sun_radiance(3.0, np.radians(20.0))
    if hasattr(sun.data, "exposure"):  # 5.0 has both, 4.2 neither
        sun.data.exposure = 1.0
        expected = expected * 2.0
    if hasattr(sun.data, "use_temperature"):
        sun.data.use_temperature, sun.data.temperature = True, 2500.0
        expected = expected * np.array(sun.data.temperature_color, np.float64)
        assert expected[0] > 10 * expected[2]  # a warm light, not white
    frame = bake.frame_inputs(scene, 240)[0]
    np.testing.assert_allclose(frame.light.radiance, expected, rtol=1e-6)  # float32 colour
    cyc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1, samples=16,
                        fresnel=False)
    lit = cyc[..., 0] > 0.99 * cyc[..., 0].max()
    assert lit.sum() > 10
    plateau = np.median(cyc[lit], axis=0)
    print(f"\nexposure 1, 2500 K: Cycles / Glint - 1 = {plateau / expected - 1}")
    np.testing.assert_allclose(plateau, expected, rtol=1e-5)


@pytest.mark.parametrize("scale", [(10.0, 10.0, 1.0), (1.0, 1.0, 0.2), (-2.0, 2.0, 2.0)])
def test_a_scale_glint_cannot_draw_is_refused_by_name(sea, scale):
    """A non-uniform or mirrored scale would reflect the wrong energy (a flat sea at
    (10, 10, 1) gave 0.17x Cycles'): refused in the bake and named in the panel."""
    scene, ocean, _, _ = sea
    ocean.scale = scale
    with pytest.raises(glint_scene.GlintInputError, match="'Ocean': its scale"):
        bake.frame_inputs(scene, 240)
    assert any("its scale" in p for p in glint_scene.problems(ocean, scene))


def test_a_uniform_scale_and_a_rotation_draw(sea):
    scene, ocean, _, _ = sea
    ocean.scale = (3.0, 3.0, 3.0)
    ocean.rotation_euler = (0.0, 0.0, 0.7)
    assert len(bake.frame_inputs(scene, 240)) == 1
    assert not [p for p in glint_scene.problems(ocean, scene) if "scale" in p]


def test_the_nearest_ocean_wins_in_every_pass(sea):
    """A second ocean 2 m below the first is hidden by it: where the first covers a pixel,
    every pass is the first's alone (its glint no longer adds the farther one's)."""
    scene, ocean, _, _ = sea
    alone = bake.render_frame(bake.frame_inputs(scene, 240), "gpu")
    lower = ocean.copy()
    lower.data = ocean.data.copy()
    lower.location = (0.0, 0.0, -2.0)
    scene.collection.objects.link(lower)
    both = bake.render_frame(bake.frame_inputs(scene, 240), "gpu")
    lower_alone = bake.render_frame([f for f in bake.frame_inputs(scene, 240)
                                     if f.extent is not None][1:], "gpu")
    covered = alone["alpha"] > 0
    assert covered.mean() > 0.3 and lower_alone["glint"][covered].sum() > 0.01
    for name in ("glint", "coverage", "variance", "Z"):
        np.testing.assert_array_equal(both[name][covered], alone[name][covered], err_msg=name)


def test_the_operator_offers_the_command_lines_options(sea, tmp_path):
    """bpy.ops.glint.bake takes half floats, the passes, the antialiasing and cell
    overrides (the oceans keep their own) and the scene, as the command line does."""
    scene, ocean, _, _ = sea
    ocean.glint.antialiasing = "FULL_ELLIPTICAL"
    pattern = str(tmp_path / "op_####.exr")
    result = bpy.ops.glint.bake(frames="240", filepath=pattern, half=True,
                                passes={"glint", "depth"}, antialiasing="OFF", refine_cells=2,
                                scene=scene.name)
    assert result == {"FINISHED"}
    channels, header = read_bake(tmp_path / "op_0240.exr")
    assert set(channels) == {"Glint.R", "Glint.G", "Glint.B", "Glint.A", "GlintCoverage.X",
                             "GlintVariance.X", "Depth.Z"}
    assert header["glint.passes"] == "glint,depth"
    assert ocean.glint.antialiasing == "FULL_ELLIPTICAL"  # an override, not an edit
    frames = bake.frame_inputs(scene, 240, "OFF", 2)
    assert frames[0].settings.mode == "OFF"
    assert bake.frame_inputs(scene, 240, None, 2)[0].settings.refine_cells == 2
    assert channels["Glint.R"].dtype == np.float16 and channels["Depth.Z"].dtype == np.float32


def test_alpha_is_the_oceans_coverage_of_each_pixel_as_cycles_finds_it(registered, gpu_ready):
    """A 40 m ocean seen from above its near half: its far side and both long sides cross
    the frame.  Cycles' alpha (a transparent film, a 1-pixel box filter, 1024 samples) is
    each pixel's share of the ocean; the bake's must be too.  Measured: a mean difference
    of 0.0010 over 68 edge pixels, 0.004 at most, sums within 1e-5."""
    from addon.world import linear_cycles
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    _ocean, _sun, cam = make_ocean_scene(scene, size=40.0, resolution=(64, 36))
    cam.rotation_euler = (float(np.radians(66.0)), 0.0, float(np.radians(-80.0)))
    scene.frame_set(240)
    glint = bake.render_frame(bake.frame_inputs(scene, 240), "gpu")["alpha"]
    linear_cycles(scene, 1024)
    cycles = render_alpha(scene)
    assert cycles.shape == (36, 64)
    edges = ((glint > 0) & (glint < 1)) | ((cycles > 0.02) & (cycles < 0.98))
    assert edges.sum() > 60 and (cycles > 0.98).sum() > 300 and (cycles < 0.02).sum() > 300
    error = np.abs(glint - cycles)
    print(f"\nalpha at {edges.sum()} edge pixels vs Cycles: mean {error[edges].mean():.4f}, "
          f"max {error.max():.3f}; sums {glint.sum() / cycles.sum():.5f}")
    assert error[edges].mean() < 0.005 and error.max() < 0.03
    assert glint.sum() / cycles.sum() == pytest.approx(1.0, abs=5e-4)


def test_a_camera_pan_in_the_shutter_blurs_the_glint_as_cycles_does(sea, gpu_ready):
    """The camera turns 20 degrees within the scene's shutter (0.5 frames, centred): Cycles'
    motion blur streaks the sun's reflection in a flat mirror into 34 columns; so must the
    bake, which takes each pixel's ray at both ends of the shutter (the view at its
    start).  An 8 degree sun keeps the rows its rim crosses a small share: across the
    streak a flat mirror's pixel is sampled at its centre, which is #25's, not motion's.
    Measured: a relative L2 of 0.061 against Cycles (256 samples), sums 0.988; the still
    frame's 1.4."""
    scene, ocean, sun, cam = sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    sun.data.angle = np.radians(8.0)
    scene.render.use_motion_blur = True
    scene.render.motion_blur_shutter, scene.render.motion_blur_position = 0.5, "CENTER"
    still = bake.render_frame(bake.frame_inputs(scene, 240), "gpu")["coverage"]
    edit = bpy.context.preferences.edit
    saved, edit.keyframe_new_interpolation_type = edit.keyframe_new_interpolation_type, "LINEAR"
    try:
        yaw = cam.rotation_euler[2]
        for frame, turn in ((239.75, -10.0), (240.25, 10.0)):
            cam.rotation_euler[2] = yaw + np.radians(turn)
            cam.keyframe_insert("rotation_euler", index=2, frame=frame)
    finally:
        edit.keyframe_new_interpolation_type = saved
    frame = bake.frame_inputs(scene, 240)[0]
    assert frame.view_start is not None
    radiance = frame.light.radiance[0]
    glint = bake.render_frame([frame], "gpu")["coverage"] * radiance
    numpy_ = bake.render_frame([frame], "numpy")["coverage"] * radiance
    cycles = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1,
                           samples=256, fresnel=False)[..., 0]
    err, err_still = relative_l2(glint, cycles), relative_l2(still * radiance, cycles)
    print(f"\n20 degree pan: rel L2 vs Cycles {err:.3f} (the still frame's {err_still:.3f});"
          f" sums {glint.sum() / cycles.sum():.4f}; gpu vs numpy {relative_l2(glint, numpy_):.1e}")
    assert (cycles.sum(0) > 1e-3 * cycles.sum(0).max()).sum() >= 30  # a streak
    assert err < 0.12 and glint.sum() / cycles.sum() == pytest.approx(1.0, abs=0.02)
    assert err_still > 1.0
    assert relative_l2(glint, numpy_) < 1e-3


def test_the_oceans_own_motion_in_the_shutter_moves_the_view(sea):
    scene, ocean, _sun, cam = sea
    assert bake.frame_inputs(scene, 240)[0].view_start is None  # nothing moves: one view
    cam.keyframe_insert("location", frame=1)  # animated, but still within the shutter
    assert bake.frame_inputs(scene, 240)[0].view_start is None
    for frame, x in ((239.0, -2.0), (241.0, 2.0)):
        ocean.location.x = x
        ocean.keyframe_insert("location", index=0, frame=frame)
    frame = bake.frame_inputs(scene, 240)[0]
    start, end = frame.view_start, frame.view
    # the camera seen from the ocean's local frame moves opposite to the ocean's motion
    shift = np.linalg.inv(end)[:3, 3] - np.linalg.inv(start)[:3, 3]
    assert shift[0] < -0.1 and abs(shift[1]) < 1e-9 and abs(shift[2]) < 1e-9
