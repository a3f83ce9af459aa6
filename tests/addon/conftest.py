"""Blender fixtures: the bpy wheel, the add-on registered from the source tree, a live GPU."""

import bpy  # pinned (requirements.txt): its absence fails, it never skips
import numpy as np
import pytest


@pytest.fixture(scope="session")
def gpu_ready():
    """The gpu module, brought up by the add-on's own helper (llvmpipe here)."""
    from addon.render.context import ensure_gpu
    return ensure_gpu()


@pytest.fixture
def registered():
    """The add-on freshly registered for one test, and the previous state restored."""
    import addon
    from addon.props import GlintOcean
    was = GlintOcean.is_registered
    if was:
        addon.unregister()
    addon.register()
    yield addon
    addon.unregister()
    if was:
        addon.register()


@pytest.fixture
def empty_file(registered):
    bpy.ops.wm.read_homefile(use_empty=True)
    yield bpy.context.scene


def make_ocean_scene(scene, size=400.0, sun_elevation=6.0, resolution=(96, 54)):
    """An ocean at the origin, a low sun and a camera looking along +X, as the core's glitter."""
    bpy.ops.glint.add_ocean(size=size)
    ocean = bpy.context.active_object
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
