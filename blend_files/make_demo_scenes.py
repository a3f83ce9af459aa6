"""Build the demo .blend files of this folder (committed; rerun after changing them).

    .venv/bin/python blend_files/make_demo_scenes.py

sunset_glitter.blend  a low sun's glitter path over an open wind sea
moonlit_harbour.blend a large sphere light (the moon, near) over a calm swell
moving_light.blend    a sphere light flying across the sky
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import bpy  # noqa: E402

import addon  # noqa: E402


def base_scene(name, camera_location, camera_rotation_deg, lens=35.0):
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.name = name
    scene.render.resolution_x, scene.render.resolution_y = 480, 270
    scene.render.resolution_percentage = 100
    scene.render.fps = 24
    scene.frame_start, scene.frame_end = 1, 48
    scene.frame_set(1)
    cam_data = bpy.data.cameras.new("Camera")
    cam_data.lens = lens
    cam_data.clip_end = 20000.0
    cam = bpy.data.objects.new("Camera", cam_data)
    cam.location = camera_location
    cam.rotation_euler = tuple(math.radians(a) for a in camera_rotation_deg)
    scene.collection.objects.link(cam)
    scene.camera = cam
    return scene


def add_ocean(size, **spectrum):
    bpy.ops.glint.add_ocean(size=size)
    ocean = bpy.context.active_object
    for key, value in spectrum.items():
        setattr(ocean.glint.spectrum, key, value)
    bpy.ops.glint.generate_waves()
    return ocean


def add_light(scene, kind, name, location=(0, 0, 0), rotation_deg=(0, 0, 0), **data):
    light_data = bpy.data.lights.new(name, kind)
    for key, value in data.items():
        setattr(light_data, key, value)
    light = bpy.data.objects.new(name, light_data)
    light.location = location
    light.rotation_euler = tuple(math.radians(a) for a in rotation_deg)
    scene.collection.objects.link(light)
    return light


def sky_world(elevation_deg, azimuth_deg):
    """A Nishita sky with its sun at (elevation, azimuth from +X), the disc left to the
    Glint light so the sun is not counted twice."""
    world = bpy.data.worlds.new("Sky")
    if world.node_tree is None:
        world.use_nodes = True
    sky = world.node_tree.nodes.new("ShaderNodeTexSky")
    sky.sun_disc = False
    sky.sun_elevation = math.radians(elevation_deg)
    sky.sun_rotation = math.radians(azimuth_deg - 90.0)  # rotation 0 puts the sun at +Y
    world.node_tree.links.new(sky.outputs[0], world.node_tree.nodes["Background"].inputs[0])
    return world


def plain_world(color):
    world = bpy.data.worlds.new("Night")
    if world.node_tree is None:
        world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (*color, 1.0)
    return world


def sunset_glitter():
    scene = base_scene("Sunset", (0.0, 0.0, 8.0), (85.0, 0.0, -90.0))
    add_ocean(2000.0, wind_velocity=9.0, wave_scale_min=0.06, wave_scale_max=60.0, spread=0.7,
              count=48, random_seed=3)
    # a sun 5 degrees above the horizon, straight ahead (+X): local +Z towards it
    add_light(scene, "SUN", "Sun", rotation_deg=(0.0, 85.0, 0.0), angle=math.radians(1.0),
              energy=4.0, color=(1.0, 0.75, 0.5))
    scene.world = sky_world(5.0, 0.0)
    return scene


def moonlit_harbour():
    scene = base_scene("Harbour", (0.0, 0.0, 3.0), (86.0, 0.0, -90.0), lens=40.0)
    add_ocean(600.0, wind_velocity=4.0, wave_scale_min=0.2, wave_scale_max=25.0, spread=0.6,
              count=24, random_seed=11)
    add_light(scene, "POINT", "Moon", location=(300.0, 10.0, 40.0), energy=5e7,
              shadow_soft_size=12.0, color=(0.8, 0.85, 1.0))
    scene.world = plain_world((0.004, 0.006, 0.012))
    return scene


def moving_light():
    scene = base_scene("Flyover", (0.0, 0.0, 3.0), (84.0, 0.0, -90.0))
    add_ocean(600.0, wind_velocity=6.0, wave_scale_min=0.3, wave_scale_max=30.0, spread=0.8,
              count=16, random_seed=5)
    light = add_light(scene, "POINT", "Flare", location=(50.0, -30.0, 8.0), energy=2e5,
                      shadow_soft_size=1.0)
    light.keyframe_insert("location", frame=1)
    light.location = (50.0, 30.0, 8.0)
    light.keyframe_insert("location", frame=48)
    for fcurve in fcurves(light):  # constant speed
        for key in fcurve.keyframe_points:
            key.interpolation = "LINEAR"
    scene.world = sky_world(20.0, 180.0)
    return scene


def fcurves(obj):
    """An object's F-curves: the layered actions of Blender 4.4+, or a legacy action."""
    action = obj.animation_data.action
    if hasattr(action, "fcurves"):
        return action.fcurves
    from bpy_extras import anim_utils
    return anim_utils.action_get_channelbag_for_slot(action, obj.animation_data.action_slot
                                                     ).fcurves


def main():
    addon.register()
    bpy.context.preferences.filepaths.save_version = 0  # no .blend1 backups beside them
    for build, name in ((sunset_glitter, "sunset_glitter"), (moonlit_harbour, "moonlit_harbour"),
                        (moving_light, "moving_light")):
        build()
        path = HERE / f"{name}.blend"
        bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
        print(f"wrote {path}")
    addon.unregister()


if __name__ == "__main__":
    main()
