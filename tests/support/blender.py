"""Helpers the test folders share: scenes built with the add-on, small .blend files, and
the real command line.  Fixtures are in tests/conftest.py."""

import os
import subprocess
import sys
from pathlib import Path

import bpy  # pinned (requirements.txt): its absence fails, it never skips
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
# every channel of a bake's EXR, under its view layer's name (addon.bake.exr_channels)
CHANNELS = {"Combined.R", "Combined.G", "Combined.B", "Combined.A",
            "Glint.R", "Glint.G", "Glint.B", "Glint.A", "GlintCoverage.X", "GlintVariance.X",
            "Env.R", "Env.G", "Env.B", "Water.R", "Water.G", "Water.B", "Depth.Z"}


def read_bake(path, layer="ViewLayer"):
    """(channels as PASS.C, header) of a baked EXR, whose channels all lie in ``layer``."""
    from addon import exr
    channels, header = exr.read_channels(path)
    found, passes = exr.one_layer(channels)
    assert found == layer, f"{path}: layer {found!r}, not {layer!r}"
    return passes, header


def make_ocean_scene(scene, size=400.0, sun_elevation=6.0, resolution=(96, 54),
                     render_cells=4):
    """An ocean at the origin, a low sun and a camera looking along +X, as the core's glitter.
    Its bakes cut lit pixels into up to ``render_cells`` cells (None: the add-on's default),
    a 3D view's 4 by default: what the tests check of a bake does not depend on it, and the
    bake's 16 would make them slower."""
    bpy.ops.glint.add_ocean(size=size)
    ocean = bpy.context.active_object
    if render_cells is not None:
        ocean.glint.render_refine_cells = render_cells
    sun_data = bpy.data.lights.new("Sun", "SUN")
    sun_data.angle = np.radians(1.2)
    sun_data.energy = 3.0
    sun = bpy.data.objects.new("Sun", sun_data)
    e = np.radians(sun_elevation)
    # a sun shines along its local -Z: point +Z at (cos e, 0, sin e)
    sun.rotation_euler = (0.0, float(np.pi / 2 - e), 0.0)
    scene.collection.objects.link(sun)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = (0.0, 0.0, 8.0)
    cam.rotation_euler = (float(np.radians(84.3)), 0.0, float(-np.pi / 2))
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = resolution
    scene.render.resolution_percentage = 100
    scene.frame_set(240)
    return ocean, sun, cam


def wavy_sea(resolution, waves):
    """A fresh file holding ``make_ocean_scene`` with ``waves`` generated waves: (scene,
    ocean, light, camera).  The add-on must be registered."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean, light, cam = make_ocean_scene(scene, resolution=resolution)
    ocean.glint.spectrum.count = waves
    bpy.ops.glint.generate_waves()
    return scene, ocean, light, cam


def sky_world(color=(0.3, 0.45, 0.7), strength=1.0):
    world = bpy.data.worlds.new("Sky")
    if world.node_tree is None:  # Blender 4.x; 5.x gives every new World its nodes
        world.use_nodes = True
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (*color, 1.0)
    bg.inputs["Strength"].default_value = strength
    return world


def run_cli(*args, timeout=300, **kwargs):
    """``python -m addon ...`` from the repository, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "addon", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, check=False,
                          env=dict(os.environ), **kwargs)


def build_blend(path, *, camera=True, ocean=True, light=True, waves=True, size=(64, 36)):
    """A small glitter scene with the named parts left out, saved to ``path``."""
    import addon
    from addon.props import GlintOcean
    if not GlintOcean.is_registered:
        addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean_obj, sun, cam = make_ocean_scene(scene, resolution=size)
    ocean_obj.glint.spectrum.count = 12
    bpy.ops.glint.generate_waves()
    scene.world = sky_world()
    scene.frame_start, scene.frame_end = 1, 4
    if not waves:
        ocean_obj.glint.waves.clear()
    if not camera:
        bpy.data.objects.remove(cam)
    if not light:
        bpy.data.objects.remove(sun)
    if not ocean:
        bpy.data.objects.remove(ocean_obj)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return Path(path)
