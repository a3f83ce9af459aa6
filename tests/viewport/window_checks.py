"""Glint in a real Blender window: run inside Blender by ``tests/viewport/run.py``
(``make test-viewport``), never by pytest.

A timer drives the 3D view as a user would: it changes one thing, lets Blender
redraw on its own (no ``tag_redraw`` from here, so a missing redraw shows), takes a
screenshot of the window and measures it.  Every figure goes to ``results.json``
in ``GLINT_OUT``; ``run.py`` judges them.
"""

import json
import math
import os
import sys
import tempfile
import time
import traceback

import bpy

sys.path.insert(0, os.environ["GLINT_ROOT"])
for extra in filter(None, os.environ.get("GLINT_SITE", "").split(os.pathsep)):
    sys.path.append(extra)  # numpy and OpenEXR, where this Blender's Python lacks them

import numpy as np  # noqa: E402
from mathutils import Matrix  # noqa: E402

OUT = os.environ["GLINT_OUT"]
RESULTS: dict = {}


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = max((a for a in window.screen.areas if a.type == "VIEW_3D"),
               key=lambda a: a.width * a.height)
    region = next(r for r in area.regions if r.type == "WINDOW")
    return window, area, region, area.spaces.active


def override():
    window, area, region, _ = view3d()
    return bpy.context.temp_override(window=window, area=area, region=region)


def screenshot(name):
    """The 3D view's WINDOW region as (height, width, 3) display values, bottom row first."""
    path = os.path.join(OUT, f"{name}.png")
    window, area, region, _ = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.screen.screenshot(filepath=path)
    image = bpy.data.images.load(path, check_existing=False)
    try:
        image.colorspace_settings.name = "Non-Color"
        w, h = image.size
        px = np.empty(w * h * image.channels, np.float32)
        image.pixels.foreach_get(px)
        px = px.reshape(h, w, image.channels)[..., :3]
    finally:
        bpy.data.images.remove(image)
    return px[region.y:region.y + region.height, region.x:region.x + region.width]


def clear_scene():
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    scene.render.dither_intensity = 0.0
    scene.cursor.location = (0.0, 0.0, 0.0)
    return scene


def add_camera(scene, location, rotation_deg, lens=50.0):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = location
    cam.rotation_euler = [math.radians(a) for a in rotation_deg]
    cam.data.lens = lens
    cam.data.clip_end = 5000.0
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam


def add_light(scene, kind, location=(0, 0, 0), radius=0.0, energy=1.0, rotation=(0, 0, 0)):
    data = bpy.data.lights.new("Light", kind)
    data.energy = energy
    if kind == "POINT":
        data.shadow_soft_size = radius
    obj = bpy.data.objects.new("Light", data)
    obj.location, obj.rotation_euler = location, rotation
    scene.collection.objects.link(obj)
    return obj


def add_ocean(size, waves):
    bpy.ops.glint.add_ocean(size=size)
    ocean = bpy.context.active_object
    ocean.glint.waves.clear()
    for amplitude, wavelength, direction in waves:
        item = ocean.glint.waves.add()
        item.amplitude, item.wavelength, item.direction = amplitude, wavelength, direction
    ocean.glint.refine_cells = ocean.glint.render_refine_cells  # the bake's cells
    return ocean


def camera_view(space, overlays=False):
    space.region_3d.view_perspective = "CAMERA"
    space.overlay.show_overlays = overlays
    space.shading.type = "SOLID"
    with override():
        bpy.ops.view3d.zoom_camera_1_to_1()
    space.region_3d.view_camera_offset = (0.0, 0.0)


def managed_bake(scene, frame):
    """The bake's combined water at ``frame`` (its renderer, in memory: a second OpenEXR
    library beside this Blender's own would clash), through Blender's colour management
    of the scene (view transform, look, exposure, gamma), bottom row first; and alpha."""
    from addon import bake
    passes = bake.render_frame(bake.frame_inputs(scene, frame), "gpu")
    h, w = passes["alpha"].shape
    rgba = np.concatenate([passes["combined"], np.ones((h, w, 1))], -1)
    image = bpy.data.images.new("GlintBake", w, h, float_buffer=True)
    image.pixels.foreach_set(rgba.astype(np.float32).ravel())
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode, settings.color_depth = "PNG", "RGB", "16"
    path = os.path.join(tempfile.mkdtemp(prefix="glint_window_"), "managed.png")
    image.save_render(path, scene=scene)
    bpy.data.images.remove(image)
    shown = bpy.data.images.load(path, check_existing=False)
    shown.colorspace_settings.name = "Non-Color"
    px = np.empty(w * h * 4, np.float32)
    shown.pixels.foreach_get(px)
    bpy.data.images.remove(shown)
    return px.reshape(h, w, 4)[..., :3], passes["alpha"]


def erode(mask):
    out = mask.copy()
    out[1:] &= mask[:-1]
    out[:-1] &= mask[1:]
    out[:, 1:] &= mask[:, :-1]
    out[:, :-1] &= mask[:, 1:]
    return out


def camera_frame(scene, space, region):
    """(x0, y0, width, height) of the camera frame in region pixels, from the view's own
    matrices (the frame's corners projected)."""
    cam = scene.camera
    matrix = np.array(space.region_3d.perspective_matrix)
    corners = []
    for corner in cam.data.view_frame(scene=scene):
        clip = matrix @ np.array([*(cam.matrix_world @ corner), 1.0])
        corners.append((0.5 * (clip[:2] / clip[3]) + 0.5) * (region.width, region.height))
    corners = np.array(corners)
    (x0, y0), (x1, y1) = corners.min(0), corners.max(0)
    return x0, y0, x1 - x0, y1 - y0


def fit_frame_to_render(scene, space, region):
    """Zoom the camera view until its frame is the render's size in pixels: the 1:1
    operator leaves it a few pixels off (364 rows for 361 here).  The frame's size
    goes as (sqrt(2) + zoom / 50)^2 (Blender's camera zoom factor)."""
    r3d = space.region_3d
    for _ in range(4):
        yield 0.5
        height = camera_frame(scene, space, region)[3]
        scale = math.sqrt(scene.render.resolution_y / height)
        r3d.view_camera_zoom = 50.0 * ((math.sqrt(2.0) + r3d.view_camera_zoom / 50.0) * scale
                                       - math.sqrt(2.0))
    yield 0.5


def colour_checks(scene, space, region):
    """Camera-view pixels against the colour-managed bake, under each view transform."""
    yield 0.5
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    scene.render.resolution_percentage = 100
    camera_view(space)
    yield from fit_frame_to_render(scene, space, region)
    # the frame's corner on a pixel corner: a small step of the view's offset shows how
    # far it moves the frame, then one step puts the corner there
    r3d = space.region_3d
    start = np.array(r3d.view_camera_offset)
    before = np.array(camera_frame(scene, space, region)[:2])
    r3d.view_camera_offset = tuple(start + 0.01)
    yield 0.5
    moved = np.array(camera_frame(scene, space, region)[:2]) - before
    r3d.view_camera_offset = tuple(start + 0.01 * (np.round(before) - before) / moved)
    yield 1.0
    x0, y0, w, h = camera_frame(scene, space, region)
    RESULTS["colour.frame"] = {"x0": x0, "y0": y0, "width": w, "height": h}
    print(f"colour: camera frame at ({x0:.3f}, {y0:.3f}), {w:.3f} x {h:.3f} px", flush=True)
    light = next(o for o in scene.objects if o.type == "LIGHT")
    cases = (("Standard", 0.0, None), ("Filmic", 0.5, None), ("AgX", -0.5, None),
             ("moving_light", 0.0, light))
    for name, exposure, moving in cases:
        try:
            scene.view_settings.view_transform = "Standard" if moving else name
        except TypeError:  # not in this Blender's configuration (AgX: 4.0 and later)
            continue
        scene.view_settings.exposure = exposure
        if moving is not None:  # across the shutter, frames 23 to 24: a streak
            for frame, y in ((23, -150.0), (24, 150.0)):
                moving.location.y = y
                moving.keyframe_insert("location", frame=frame)
            scene.frame_set(24)
        yield 3.0
        shot = screenshot(f"colour_{name}")
        want, alpha = managed_bake(scene, scene.frame_current)
        h, w = alpha.shape
        x, y = round(x0), round(y0)
        got = shot[y:y + h, x:x + w]
        sea = erode(alpha >= 1.0)
        err = np.abs(got - want).max(-1)[sea] * 255
        RESULTS[f"colour.{name}"] = {"within_3": float((err <= 3.0).mean()),
                                     "p99": float(np.percentile(err, 99)),
                                     "max": float(err.max()), "pixels": int(sea.sum())}
        np.save(os.path.join(OUT, f"colour_{name}_bake.npy"), want)
        np.save(os.path.join(OUT, f"colour_{name}_shot.npy"), shot)
        print(f"colour {name} (exposure {exposure}): {RESULTS[f'colour.{name}']}", flush=True)
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.exposure = 0.0


def colour_scene():
    scene = clear_scene()
    scene.world.color = (0.05, 0.09, 0.16)
    if scene.world.node_tree is not None:
        scene.world.use_nodes = False
    add_ocean(3000.0, [(0.02, 40.0, 0.3), (0.015, 25.0, -0.6), (0.01, 13.0, 1.1),
                       (0.004, 6.0, 0.2)])
    add_light(scene, "POINT", location=(1500.0, 0.0, 130.0), radius=40.0, energy=2e8)
    add_camera(scene, (0.0, 0.0, 6.0), (86.0, 0.0, -90.0))
    scene.frame_set(24)
    bpy.context.view_layer.update()
    return scene


BOX_COLOURS = {30.0: (1.0, 0.0, 0.0), 100.0: (1.0, 1.0, 0.0), 300.0: (1.0, 0.0, 1.0)}


def depth_scene():
    """Boxes standing in the water at 30, 100 and 300 m, seen through the 3D view's own
    default clip range (not the camera's), flat-coloured in solid mode."""
    scene = clear_scene()
    scene.view_settings.view_transform = "Standard"
    ocean = add_ocean(3000.0, [(0.05, 12.0, 0.4), (0.03, 7.0, -0.8)])
    ocean.color = (0.0, 1.0, 0.0, 1.0)
    add_light(scene, "SUN", rotation=(0.0, math.radians(-70.0), 0.0), energy=3.0)  # behind
    for i, (distance, colour) in enumerate(BOX_COLOURS.items()):
        angle = math.radians((i - 1) * 12.0)
        height = 0.05 * distance
        bpy.ops.mesh.primitive_cube_add(size=1.0)
        box = bpy.context.active_object
        box.scale = (0.04 * distance, 0.04 * distance, height + 2.0)
        box.location = (distance * math.cos(angle), distance * math.sin(angle),
                        0.5 * height - 1.0)
        box.color = (*colour, 1.0)
    add_camera(scene, (0.0, 0.0, 8.0), (88.0, 0.0, -90.0))
    bpy.context.view_layer.objects.active = ocean
    bpy.context.view_layer.update()
    return scene, ocean


def box_masks(shot):
    return {distance: np.abs(shot - np.array(colour)).max(-1) < 0.1
            for distance, colour in BOX_COLOURS.items()}


def user_view(space, scene):
    space.region_3d.view_perspective = "PERSP"
    space.region_3d.view_matrix = scene.camera.matrix_world.inverted()
    space.clip_start, space.clip_end = 0.01, 1000.0  # the 3D view's defaults
    space.lens = 50.0
    space.shading.type = "SOLID"
    space.shading.light = "FLAT"
    space.shading.color_type = "OBJECT"
    space.shading.background_type = "VIEWPORT"
    space.shading.background_color = (0.0, 0.0, 0.0)


def depth_and_overlay_checks(space):
    scene, ocean = depth_scene()
    user_view(space, scene)
    space.overlay.show_overlays = False
    scene.glint.show_viewport = False
    yield 2.0
    off = screenshot("depth_off")
    scene.glint.show_viewport = True
    yield 3.0
    on = screenshot("depth_on")
    # each box's inner pixels without Glint (its edges blend with what is behind it),
    # and how many of them still show the box with Glint drawing the water
    inner = {d: erode(m) for d, m in box_masks(off).items()}
    shown = box_masks(on)
    before = {d: int(m.sum()) for d, m in inner.items()}
    after = {d: int((m & shown[d]).sum()) for d, m in inner.items()}
    green = np.abs(off - np.array([0.0, 1.0, 0.0])).max(-1) < 0.1  # the ocean's own mesh
    left = np.abs(on - np.array([0.0, 1.0, 0.0])).max(-1) < 0.1
    for distance in BOX_COLOURS:
        kept = after[distance] / max(before[distance], 1)
        RESULTS[f"depth.box_{int(distance)}m"] = {"pixels": before[distance], "kept": kept}
        print(f"depth: box at {distance:.0f} m keeps {after[distance]} of "
              f"{before[distance]} pixels ({100 * kept:.2f} %)", flush=True)
    RESULTS["depth.mesh_showing"] = {"pixels": int(left.sum()), "ocean": int(green.sum())}
    print(f"depth: the ocean's own mesh shows through on {int(left.sum())} of "
          f"{int(green.sum())} ocean pixels", flush=True)

    # overlays: the grid, outlines, object wires and the 3D cursor, on the water
    ocean.select_set(True)
    scene.cursor.location = (40.0, 3.0, 0.0)
    overlay = space.overlay
    overlay.show_overlays = True
    overlay.show_floor = True
    overlay.show_wireframes = True
    overlay.show_cursor = True
    overlay.show_outline_selected = True
    shots = {}
    for glint in (False, True):
        scene.glint.show_viewport = glint
        for shown in (False, True):
            overlay.show_overlays = shown
            yield 2.0
            shots[glint, shown] = screenshot(f"overlays_{int(glint)}{int(shown)}")
    sea = erode(green)
    visible = {glint: int(((np.abs(shots[glint, True] - shots[glint, False]).max(-1)
                            > 8 / 255) & sea).sum()) for glint in (False, True)}
    ratio = visible[True] / max(visible[False], 1)
    RESULTS["overlays"] = {"over_mesh": visible[False], "over_water": visible[True],
                           "ratio": ratio}
    print(f"overlays: {visible[True]} overlay pixels over the water against "
          f"{visible[False]} over the plain mesh (ratio {ratio:.2f})", flush=True)
    overlay.show_overlays = False


def changed(a, b, mask):
    return float((np.abs(a - b).max(-1)[mask] > 2 / 255).mean())


def after_change(name, previous, sea, figures):
    """Once Blender has redrawn on its own: the share of the ocean that changed, and the
    share a forced redraw would still change (a stale picture)."""
    shot = screenshot(f"interact_{name}")
    view3d()[1].tag_redraw()
    yield 1.5
    forced = screenshot(f"interact_{name}_forced")
    figures[name] = changed(previous, shot, sea)
    figures[f"{name}_stale"] = changed(shot, forced, sea)
    figures["_last"] = forced


def interaction_checks(space, region):
    scene = colour_scene()
    camera_view(space)
    yield 3.0
    base = screenshot("interact_base")
    scene.glint.show_viewport = False
    yield 1.5
    hidden = screenshot("interact_hidden")
    sea = np.abs(base - hidden).max(-1) > 2 / 255
    scene.glint.show_viewport = True
    yield 1.5
    again = screenshot("interact_again")
    ocean = next(o for o in scene.objects if o.glint.is_ocean)
    light = next(o for o in scene.objects if o.type == "LIGHT")
    figures = {"toggle_off": changed(base, hidden, sea), "toggle_on": changed(base, again, sea),
               "_last": again}
    edits = (("wave_edit", lambda: setattr(ocean.glint.waves[0], "direction", 1.9)),
             ("light_move", lambda: setattr(light, "location", (1500.0, 150.0, 60.0))),
             ("frame_change", lambda: scene.frame_set(scene.frame_current + 12)))
    for name, edit in edits:
        previous = figures["_last"]
        edit()
        yield 1.5
        yield from after_change(name, previous, sea, figures)
    figures.pop("_last")
    RESULTS["interaction"] = figures
    print(f"interaction (share of the ocean's pixels that changed): {figures}", flush=True)


def speed_checks(space):
    """Redraw times while the view orbits, with 32 and 64 waves, Glint on and off."""
    scene = colour_scene()
    ocean = next(o for o in scene.objects if o.glint.is_ocean)
    user_view(space, scene)
    space.shading.light = "STUDIO"
    space.shading.color_type = "MATERIAL"
    region = view3d()[2]
    for count in (32, 64):
        ocean.glint.spectrum.count = count
        with override():
            bpy.ops.glint.generate_waves()
        for glint in (True, False):
            scene.glint.show_viewport = glint
            yield 2.0
            times = []
            for i in range(24):
                angle = 2 * math.pi * i / 24
                space.region_3d.view_matrix = (
                    Matrix.Rotation(angle, 4, "Y") @ scene.camera.matrix_world.inverted())
                start = time.perf_counter()
                with override():
                    bpy.ops.wm.redraw_timer(type="DRAW", iterations=1)
                times.append(1e3 * (time.perf_counter() - start))
            key = f"speed.{count}_waves.{'glint' if glint else 'off'}"
            RESULTS[key] = {"median_ms": float(np.median(times)),
                            "p95_ms": float(np.percentile(times, 95)),
                            "size": [region.width, region.height]}
            print(f"speed {count} waves, Glint {'on' if glint else 'off'}: "
                  f"{RESULTS[key]}", flush=True)


def timed(module, name, log):
    """Replace ``module.name`` by a wrapper that logs each call's seconds."""
    original = getattr(module, name)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            log.append(time.perf_counter() - start)
    setattr(module, name, wrapper)
    return original


def sky_world(scene):
    world = bpy.data.worlds.new("Sky")
    world.use_nodes = True
    sky = world.node_tree.nodes.new("ShaderNodeTexSky")
    sky.sky_type = "NISHITA"
    sky.sun_disc = False
    sky.sun_elevation = math.radians(20.0)
    world.node_tree.links.new(sky.outputs[0], world.node_tree.nodes["Background"].inputs[0])
    scene.world = world
    return sky


def wait_for_map(scene, seconds=90.0):
    """Yield until the World's map is in the viewport's cache; the seconds it took."""
    from addon import world
    key = world.world_key(scene.world, int(scene.glint.environment_resolution))
    start = time.perf_counter()
    while key not in world._CACHE and time.perf_counter() - start < seconds:
        yield 0.2
    return time.perf_counter() - start if key in world._CACHE else None


def world_checks(space):
    """An edit of a Sky Texture World: Glint's share of the main thread (every call of
    its World code and of the map's upload, timed; its draws, timed apart), and the
    water kept on screen with the old map.  (A 10 ms timer's ticks were tried as a
    measure of the UI's stalls: Blender ran them only when events came, so they
    measured nothing.)"""
    from addon import draw, world
    from addon.render import renderer
    scene = colour_scene()
    sky = sky_world(scene)
    camera_view(space)
    first = yield from wait_for_map(scene)
    yield 1.0
    before = screenshot("world_before")
    log: list = []
    originals = [(world, "_capture_later", timed(world, "_capture_later", log)),
                 (world, "poll_captures", timed(world, "poll_captures", log)),
                 (renderer.RESOURCES, "env", timed(renderer.RESOURCES, "env", log))]
    draws: list = []
    originals.append((draw, "draw_viewport", timed(draw, "draw_viewport", draws)))
    sky.sun_elevation = math.radians(8.0)
    yield 0.6
    pending = screenshot("world_pending")  # the old map, while the new one is captured
    took = yield from wait_for_map(scene)
    yield 1.0
    after = screenshot("world_after")
    for owner, name, original in originals:
        setattr(owner, name, original)
    sea = np.abs(before - pending).max(-1) < 2 / 255
    RESULTS["world"] = {"first_map_s": first, "edit_map_s": took,
                        "glint_main_thread_max_ms": 1e3 * max(log, default=0.0),
                        "glint_main_thread_calls": len(log),
                        "draw_ms": sorted(round(1e3 * d) for d in draws)[-5:],
                        "kept_while_pending": float(sea.mean()),
                        "changed_after": float((np.abs(after - before).max(-1) > 2 / 255)
                                               .mean())}
    print(f"world: {RESULTS['world']}", flush=True)


def steps():
    import addon
    addon.register()
    _, _, region, space = view3d()
    RESULTS["blender"] = bpy.app.version_string
    RESULTS["gpu"] = __import__("gpu").platform.renderer_get()
    scene = colour_scene()
    yield from colour_checks(scene, space, region)
    if os.environ.get("GLINT_ONLY") == "colour":
        return
    yield from depth_and_overlay_checks(space)
    yield from interaction_checks(space, region)
    yield from world_checks(space)
    yield from speed_checks(space)


def main():
    runner = steps()

    def step():
        try:
            return next(runner)
        except StopIteration:
            RESULTS["done"] = True
        except Exception:
            RESULTS["error"] = traceback.format_exc()
            print(RESULTS["error"], flush=True)
        with open(os.path.join(OUT, "results.json"), "w") as handle:
            json.dump(RESULTS, handle, indent=1)
        bpy.ops.wm.quit_blender()
        return None

    bpy.app.timers.register(step, first_interval=3.0)


main()
