"""The World in the water: its capture, its cache key and the environment pass against
Cycles.

Measured here (64x36, 30 degree view, Nishita sky without its sun disc, Fresnel off
in both so that only the reflection is compared): a flat mirror agrees with Cycles
to a relative L2 of 0.4 % (Cycles' 1-pixel box filter against Glint's point sample
of a smooth sky).  On an 8-wave sea (8 subframes x 64 samples) the brute-force env
reference is within 7 % of Cycles (Cycles' noise, its discrete subframes and its
rays that dive under the sea) and 1 % in sum (2.1 % with the 4.2 wheel's sky);
Glint within 15 % and 3 % in sum, point sampling 20 %: what separates Glint from
the reference is the method's Gaussian model of few aliasing waves (README,
accuracy).
"""

import time

import bpy
import numpy as np
import pytest

from addon import bake, world
from addon.core import environment
from addon.core.reference import relative_l2
from addon.render import renderer
from addon.scene import GlintInputError
from tests.bake.cycles_ref import render_cycles
from tests.support.blender import make_ocean_scene


def sky_texture_world():
    w = bpy.data.worlds.new("Nishita")
    if w.node_tree is None:
        w.use_nodes = True
    sky = w.node_tree.nodes.new("ShaderNodeTexSky")
    sky.sun_disc = False
    w.node_tree.links.new(sky.outputs[0], w.node_tree.nodes["Background"].inputs["Color"])
    return w, sky


def image_world(pixels):
    """An Environment Texture world showing a float image (H, W, 3), top row first."""
    h, w_ = pixels.shape[:2]
    image = bpy.data.images.new("Known", w_, h, float_buffer=True)
    image.colorspace_settings.name = "Non-Color"
    rgba = np.concatenate([pixels[::-1], np.ones((h, w_, 1))], -1)  # Blender: bottom first
    image.pixels = rgba.astype(np.float32).ravel()
    w = bpy.data.worlds.new("Image")
    if w.node_tree is None:
        w.use_nodes = True
    tex = w.node_tree.nodes.new("ShaderNodeTexEnvironment")
    tex.image = image
    tex.interpolation = "Closest"
    w.node_tree.links.new(tex.outputs[0], w.node_tree.nodes["Background"].inputs["Color"])
    return w


def test_capture_reproduces_an_environment_texture(empty_file):
    """An HDRI's own pixels come back in the core's convention (orientation included)."""
    rng = np.random.default_rng(4)
    pixels = np.repeat(np.repeat(rng.random((8, 16, 3)), 8, 0), 8, 1)  # blocks of 8x8
    got = world.capture(image_world(pixels), height=64, samples=4)
    inner = np.zeros((64, 128), bool)
    inner[2:-2] = True
    inner &= (np.arange(128) % 8 != 0)[None, :] & (np.arange(128) % 8 != 7)[None, :]
    inner &= (np.arange(64) % 8 != 0)[:, None] & (np.arange(64) % 8 != 7)[:, None]
    np.testing.assert_allclose(got[inner], pixels[inner], atol=1e-4)


def test_one_colour_worlds_skip_the_render(empty_file, monkeypatch):
    monkeypatch.setattr(world, "capture", lambda *a, **k: pytest.fail("rendered"))
    w = bpy.data.worlds.new("Grey")
    if w.node_tree is None:
        w.use_nodes = True
    bg = w.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    bg.inputs["Strength"].default_value = 2.0
    empty_file.world = w
    env = world.environment_map(empty_file)
    np.testing.assert_allclose(env.irradiance, np.pi * np.array([0.4, 0.8, 1.2]), rtol=1e-6)
    empty_file.world = None
    assert world.environment_map(empty_file).irradiance.max() == 0.0


def test_the_map_is_rebuilt_only_when_the_world_changes(empty_file, monkeypatch):
    w, sky = sky_texture_world()
    empty_file.world = w
    empty_file.glint.environment_resolution = "128"
    built = []
    real = world.capture
    monkeypatch.setattr(world, "capture", lambda *a, **k: built.append(1) or real(*a, **k))
    first = world.environment_map(empty_file)
    empty_file.frame_set(5)
    assert world.environment_map(empty_file) is first and len(built) == 1
    sky.sun_elevation = 0.3
    assert world.environment_map(empty_file) is not first and len(built) == 2
    w.node_tree.nodes["Background"].inputs["Strength"].default_value = 2.0
    world.environment_map(empty_file)
    assert len(built) == 3
    # an edit undone, or the World another view layer shows: still kept, up to MAPS_KEPT
    w.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    world.environment_map(empty_file)
    assert len(built) == 3
    for elevation in (0.4, 0.5, 0.6):
        sky.sun_elevation = elevation
        world.environment_map(empty_file)
    assert len(built) == 6 and len(world._CACHE) == world.MAPS_KEPT
    sky.sun_elevation = 0.3  # the oldest of them has left
    world.environment_map(empty_file)
    assert len(built) == 7


@pytest.fixture
def sky_sea(registered):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean, _, cam = make_ocean_scene(scene, resolution=(64, 36))
    cam.rotation_euler = (float(np.radians(60.0)), 0.0, float(-np.pi / 2))
    scene.world, _ = sky_texture_world()
    return scene, ocean


def glint_env(scene, ocean):
    from dataclasses import replace
    frame = bake.frame_inputs(scene, 240)[0]
    frame = replace(frame, settings=replace(frame.settings, fresnel=False))
    return frame, renderer.render_offscreen(frame)["env"]


def test_flat_sea_reflects_the_sky_as_cycles_does(gpu_ready, sky_sea):
    scene, ocean = sky_sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    frame, env = glint_env(scene, ocean)
    cyc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1,
                        samples=16, fresnel=False, world=scene.world)
    err = relative_l2(env, cyc)
    print(f"\nflat mirror env vs Cycles: rel L2 {err:.4f}")
    assert err < 0.01


def test_wavy_sea_reflects_the_sky_as_cycles_does(gpu_ready, sky_sea):
    from dataclasses import replace

    from addon.core import Camera, render
    from addon.core.reference import environment_reference
    scene, ocean = sky_sea
    ocean.glint.spectrum.count, ocean.glint.spectrum.wave_scale_min = 8, 0.5
    bpy.ops.glint.generate_waves()
    frame, env = glint_env(scene, ocean)
    cam = Camera(frame.view, frame.projection, frame.width, frame.height)
    cyc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=8,
                        samples=64, fresnel=False, world=scene.world)
    ref = environment_reference(frame.waves, cam, frame.t0, frame.t1, frame.env, spatial=16,
                                fresnel=False)
    point = render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                   replace(frame.settings, mode="OFF"), env=frame.env)["env"]
    errors = {name: relative_l2(img, cyc) for name, img in
              (("reference", ref), ("glint", env), ("point", point))}
    ratio = env.sum() / cyc.sum()
    print(f"\nenv vs Cycles, rel L2: {errors}; Glint / Cycles sum {ratio:.4f}")
    # the brute force agrees with Cycles: the capture, the map and the units are right
    assert errors["reference"] < 0.1 and abs(ref.sum() / cyc.sum() - 1) < 0.03
    # Glint's own error is the method's (few aliasing waves), below point sampling's
    assert errors["glint"] < 0.2 and errors["glint"] < errors["point"]
    assert abs(ratio - 1) < 0.05
    assert isinstance(frame.env, environment.EnvMap)


def test_the_viewport_never_renders_in_a_draw(empty_file, monkeypatch):
    """A new World in the viewport: its colour at once, the capture left to a timer."""
    monkeypatch.setattr(world, "capture", lambda *a, **k: pytest.fail("rendered in a draw"))
    timers = []
    monkeypatch.setattr(bpy.app.timers, "register", lambda fn, **k: timers.append(fn))
    w, _ = sky_texture_world()
    w.color = (0.1, 0.2, 0.3)
    empty_file.world = w
    world.free()
    env = world.viewport_map(empty_file)
    np.testing.assert_allclose(env.irradiance, np.pi * np.array([0.1, 0.2, 0.3]), rtol=1e-6)
    world.viewport_map(empty_file)
    assert len(timers) == 1  # one build, however often the viewport redraws meanwhile


def wait_for(job, seconds=120):
    start = time.monotonic()
    while (env := job.result()) is None:
        assert time.monotonic() - start < seconds, "the background capture never finished"
        time.sleep(0.2)
    return env


def test_the_background_capture_gives_the_map_a_bake_captures(empty_file, tmp_path):
    """The viewport's capture in a second process (this Python with the bpy module here;
    Blender itself in the background in a window) against the bake's, in this one."""
    w, sky = sky_texture_world()
    sky.sun_elevation = 0.3
    start = time.perf_counter()
    job = world.Capture(w, 64, "key")
    started = time.perf_counter() - start
    env = wait_for(job)
    here = environment.prefilter(world.capture(w, 64))
    assert env.levels == here.levels
    np.testing.assert_allclose(env.irradiance, here.irradiance, rtol=1e-6)
    np.testing.assert_allclose(env.atlas, here.atlas, rtol=1e-5, atol=1e-7)
    assert not job.folder.exists()  # the scratch library and arrays are gone
    print(f"starting the capture took {1e3 * started:.0f} ms on this thread")
    assert started < 0.1  # the edit's share of the main thread: writing the library


def test_a_failed_background_capture_says_why(empty_file, monkeypatch):
    w, _ = sky_texture_world()
    monkeypatch.setattr(world, "CAPTURE_SCRIPT", "import sys; sys.exit('no Cycles here')")
    job = world.Capture(w, 64, "key")
    with pytest.raises(GlintInputError, match="no Cycles here"):
        wait_for(job)


@pytest.mark.parametrize("fails_at", ["a disc's name", "the scratch scene", "the render",
                                      "the clean-up"])
def test_a_failed_capture_gives_every_sun_disc_back(empty_file, monkeypatch, fails_at):
    """Whatever stops the capture, each disc it switched off has its own setting back (the
    first thing its clean-up does), the scratch scene, camera and folder are gone, and the
    user's other discs are untouched."""
    w, sky = sky_texture_world()
    sky.sun_disc = True
    other = w.node_tree.nodes.new("ShaderNodeTexSky")
    other.sun_disc = False
    names = [sky.name, other.name]
    if fails_at == "a disc's name":
        names.append("no such node")
    elif fails_at == "the scratch scene":
        monkeypatch.setattr(world.tempfile, "mkdtemp",
                            lambda prefix: (_ for _ in ()).throw(OSError("disk full")))
    elif fails_at == "the render":
        monkeypatch.setattr(world, "linear_cycles",
                            lambda *a: (_ for _ in ()).throw(RuntimeError("no Cycles")))
    else:  # the folder goes, then its removal says it failed
        remove = world.shutil.rmtree

        def rmtree(path, ignore_errors=False):
            remove(path, ignore_errors=ignore_errors)
            raise OSError("device busy")
        monkeypatch.setattr(world.shutil, "rmtree", rmtree)
    scenes, cameras = len(bpy.data.scenes), len(bpy.data.cameras)
    with pytest.raises((KeyError, OSError, RuntimeError)):
        world.capture(w, 16, samples=1, discs_off=names)
    assert sky.sun_disc and not other.sun_disc
    assert (len(bpy.data.scenes), len(bpy.data.cameras)) == (scenes, cameras)
    assert "GlintWorldCapture" not in bpy.data.objects


def test_a_capture_that_cannot_start_leaves_no_scratch_folder(empty_file, monkeypatch,
                                                              tmp_path):
    w, _ = sky_texture_world()
    made = []

    def mkdtemp(prefix):
        made.append(tmp_path / prefix)
        made[-1].mkdir()
        return str(made[-1])
    monkeypatch.setattr(world.tempfile, "mkdtemp", mkdtemp)
    monkeypatch.setattr(world, "capture_command", lambda args: [str(tmp_path / "no-blender")])
    with pytest.raises(OSError):
        world.Capture(w, 64, "key")
    assert made and not made[0].exists()


def test_a_sky_discs_direction_is_where_cycles_draws_it(empty_file):
    w, sky = sky_texture_world()
    sky.sun_disc, sky.sun_size = True, np.radians(3.0)
    sky.sun_elevation, sky.sun_rotation = np.radians(20.0), np.radians(50.0)
    (name, direction, size), = world.sky_discs(w)
    assert name == sky.name and size == pytest.approx(np.radians(3.0))
    latlong = world.capture(w, 128, samples=4)
    brightest = np.unravel_index(np.argmax(latlong.sum(-1)), latlong.shape[:2])
    seen = environment.latlong_directions(128)[brightest]
    # within the map's pixel (1.4 degrees) of where Cycles drew the disc
    assert np.degrees(np.arccos(seen @ direction)) < 1.5
    sky.mute = True
    assert world.sky_discs(w) == []


@pytest.fixture
def sky_and_sun(sky_sea):
    """The flat sea under a Sky Texture whose sun disc (30 degrees up, towards +X, in the
    camera's reflection) is the ocean's sun lamp, both 3 degrees across."""
    scene, ocean = sky_sea
    for wave in ocean.glint.waves:
        wave.amplitude = 0.0
    sky = scene.world.node_tree.nodes["Sky Texture"]
    sky.sun_disc, sky.sun_size = True, np.radians(3.0)
    sky.sun_elevation, sky.sun_rotation = np.radians(30.0), np.radians(90.0)
    sun = scene.objects["Sun"]
    sun.rotation_euler = (0.0, float(np.radians(60.0)), 0.0)
    sun.data.angle = np.radians(3.0)
    scene.frame_set(240)  # the lamp's matrix_world follows its rotation
    world.free()
    return scene, ocean, sky, sun


def test_the_sun_glint_draws_is_left_out_of_the_world(gpu_ready, sky_and_sun):
    """With the lamp that Glint draws at the Sky's disc, the environment is the World
    without its disc, as Cycles renders it: that sun is counted once, by the glint."""
    scene, ocean, sky, _sun = sky_and_sun
    assert world.drawn_sun_discs(scene, render=True) == (sky.name,)
    assert world.drawn_sun_discs(scene, render=False) == (sky.name,)
    frame, env = glint_env(scene, ocean)
    assert sky.sun_disc  # the user's World is left as it was
    sky.sun_disc = False
    without = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1,
                            samples=16, fresnel=False, world=scene.world)
    sky.sun_disc = True
    with_disc = render_cycles(scene, ocean, frame.waves, frame.t0, frame.t1, subframes=1,
                              samples=16, fresnel=False, world=scene.world)
    err = relative_l2(env, without)
    print(f"\nenv with the drawn sun's disc left out vs Cycles without it: rel L2 {err:.4f}; "
          f"Cycles' disc adds {with_disc.sum() / without.sum():.1f}x")
    assert err < 0.01
    assert with_disc.sum() > 1.5 * without.sum()  # what the disc would add again


def test_a_disc_glint_does_not_draw_stays_in_the_world(gpu_ready, sky_and_sun):
    scene, ocean, sky, sun = sky_and_sun
    _, with_lamp = glint_env(scene, ocean)
    sun.rotation_euler = (0.0, float(np.radians(60.0)), float(np.radians(10.0)))  # 10 deg away
    scene.frame_set(240)
    assert world.drawn_sun_discs(scene) == ()
    _, elsewhere = glint_env(scene, ocean)
    assert elsewhere.sum() > 1.5 * with_lamp.sum()  # the disc is the World's own sun
    sun.rotation_euler = (0.0, float(np.radians(60.0)), float(np.radians(2.5)))  # disks touch
    scene.frame_set(240)
    assert world.drawn_sun_discs(scene) == (sky.name,)
    sun.hide_render = True  # in 3D views only: the viewport leaves it out, the bake keeps it
    ocean.glint.light = None
    assert world.drawn_sun_discs(scene, render=False) == (sky.name,)
    assert world.drawn_sun_discs(scene, render=True) == ()


def test_each_view_layer_leaves_out_the_disc_of_the_sun_it_shows(gpu_ready, sky_and_sun):
    """A view layer whose Sun lamp is excluded keeps the World's own disc, in its 3D views,
    its panel and its bake; the layer that shows the lamp leaves the disc out."""
    scene, ocean, sky, sun = sky_and_sun
    ocean.glint.light = None
    moon = bpy.data.objects.new("Moon", bpy.data.lights.new("Moon", "SUN"))
    moon.rotation_euler = (0.0, float(np.radians(60.0)), float(np.radians(40.0)))
    group = bpy.data.collections.new("Suns")
    scene.collection.children.link(group)
    group.objects.link(sun)
    scene.collection.objects.unlink(sun)
    group = bpy.data.collections.new("Moons")  # after the Suns: their lamps come first
    scene.collection.children.link(group)
    group.objects.link(moon)
    scene.frame_set(240)
    day, night = scene.view_layers[0], scene.view_layers.new("Night")
    night.layer_collection.children["Suns"].exclude = True
    for render in (False, True):
        assert world.drawn_sun_discs(scene, render, day) == (sky.name,)
        assert world.drawn_sun_discs(scene, render, night) == ()
    for layer, discs_off in ((day, (sky.name,)), (night, ())):  # what the capture is asked
        world.viewport_map(scene, layer)
        assert world._PENDING[scene.name][1] == discs_off
    world.free()


def test_the_background_capture_leaves_out_the_same_disc(empty_file):
    w, sky = sky_texture_world()
    sky.sun_disc, sky.sun_size, sky.sun_elevation = True, np.radians(3.0), 0.4
    job = world.Capture(w, 64, "key", discs_off=(sky.name,))
    env = wait_for(job)
    here = environment.prefilter(world.capture(w, 64, discs_off=(sky.name,)))
    np.testing.assert_allclose(env.atlas, here.atlas, rtol=1e-5, atol=1e-7)
    lit = environment.prefilter(world.capture(w, 64))
    assert lit.irradiance.sum() > 1.5 * here.irradiance.sum()
    assert sky.sun_disc
