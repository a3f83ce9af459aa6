"""Bring the ``gpu`` module up where no window ever did (background Blender, the bpy wheel).

In background mode every gpu call raises until the GPU backend is initialised;
one tiny Workbench render does that (on Mesa's llvmpipe where there is no GPU).
"""

from __future__ import annotations

_READY = {"renderer": None}


def gpu_available() -> bool:
    if _READY["renderer"] is not None:
        return True
    import gpu
    try:
        gpu.types.GPUOffScreen(1, 1).free()
        return True
    except SystemError:
        return False


def ensure_gpu() -> str:
    """Initialise the GPU backend if needed; returns the renderer's name.

    Renders one 8x8 Workbench frame of a throwaway scene, so the user's scenes,
    cameras and render settings are left untouched.
    """
    if _READY["renderer"] is not None:
        return _READY["renderer"]
    import bpy
    import gpu
    if not gpu_available():
        scene = bpy.data.scenes.new("GlintGPUInit")
        camera_data = bpy.data.cameras.new("GlintGPUInit")
        camera = bpy.data.objects.new("GlintGPUInit", camera_data)
        try:
            scene.collection.objects.link(camera)
            scene.camera = camera
            scene.render.engine = "BLENDER_WORKBENCH"
            scene.render.resolution_x = scene.render.resolution_y = 8
            bpy.ops.render.render(scene=scene.name)
        finally:
            bpy.data.objects.remove(camera)
            bpy.data.cameras.remove(camera_data)
            bpy.data.scenes.remove(scene)
    _READY["renderer"] = gpu.platform.renderer_get()
    return _READY["renderer"]
