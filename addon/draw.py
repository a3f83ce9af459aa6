"""The viewport draw handler and the handlers that keep it healthy.

``draw_oceans`` is the one drawing function: the viewport's callback passes
``region_data``'s matrices, the bake and the tests pass the scene camera's into
an offscreen.  Problems are never raised from a draw callback; they are kept
per object and shown in the ocean's panel.
"""

from __future__ import annotations

import bpy
import gpu
import numpy as np
from bpy.app.handlers import persistent

from . import scene as glint_scene
from . import status, view_transform
from . import world as glint_world
from .render import renderer

_STATE = {"handle": None}
_LIGHTS: dict = {}  # viewport_light's key -> the ocean's Light over its shutter


def _light_key(obj, scene, light_obj):
    """What the light over an ocean's shutter depends on, as the draw can see it now."""
    return (scene.name, scene.frame_current, obj.name, light_obj.name,
            tuple(map(tuple, obj.matrix_world)), tuple(map(tuple, light_obj.matrix_world)),
            glint_scene.shutter_interval(obj, scene))


def viewport_light(obj, scene, view_layer=None):
    """The ocean's light integrated over its shutter, as a bake takes it, for a light
    that can move; None (the light as it is now) for one that cannot, and while a
    timer evaluates the scene at the shutter's ends (a draw cannot change the frame)."""
    light_obj = glint_scene.find_light(obj, scene, view_layer)
    if not glint_scene.may_move(light_obj):
        return None
    key = _light_key(obj, scene, light_obj)
    if key in _LIGHTS:
        return _LIGHTS[key]
    if not _STATE.get("lights_pending"):
        _STATE["lights_pending"] = True
        bpy.app.timers.register(lambda name=scene.name: _evaluate_lights(name),
                                first_interval=0.0)
    return None


def _evaluate_lights(scene_name):
    """The moving lights of the scene's visible oceans at the shutter's ends (the bake's
    own ``interval_lights``, which moves the scene there and back), then a redraw."""
    _STATE["lights_pending"] = False
    scene = bpy.data.scenes.get(scene_name)
    if scene is None:
        return None
    try:
        pairs = [(o, glint_scene.find_light(o, scene))
                 for o in glint_scene.visible_oceans(scene, bpy.context.view_layer)]
        moving = [(o, lamp) for o, lamp in pairs if glint_scene.may_move(lamp)]
        keys = [_light_key(o, scene, lamp) for o, lamp in moving]
        lights = glint_scene.interval_lights([o for o, _ in moving], scene,
                                             scene.frame_current)
    except Exception as err:  # a timer must not raise into Blender's event loop
        status.report_viewport_error(
            f"Glint could not follow the light over the shutter: {err}")
        return None
    if len(_LIGHTS) > 64:
        _LIGHTS.clear()
    _LIGHTS.update(zip(keys, lights, strict=True))
    status.tag_redraw()
    return None


def draw_oceans(scene, view_world, projection, width, height, view_layer=None, lut=None,
                srgb_target=False):
    """Draw every visible ocean into the bound framebuffer, shown through ``lut`` (the
    view transform's table) under what the framebuffer holds; returns how many were
    drawn."""
    drawn = 0
    display = scene.glint.viewport_display
    env = glint_world.viewport_map(scene, view_layer) if display == "COMBINED" else None
    framebuffer = gpu.state.active_framebuffer_get()
    for obj in glint_scene.visible_oceans(scene, view_layer):
        try:
            frame = glint_scene.frame_for(obj, scene, view_world, projection, width, height,
                                          light=viewport_light(obj, scene, view_layer),
                                          env=env, display=display, view_layer=view_layer)
            renderer.draw(frame, "viewport_srgb" if srgb_target else "viewport", lut=lut,
                          under=framebuffer)
        except (ValueError, ReferenceError) as err:
            status.report(obj.name, str(err))
        else:
            status.resolve(obj.name)
            drawn += 1
    return drawn


def draw_viewport(scene, view_world, projection, width, height, view_layer=None, lut=None,
                  srgb_target=False):
    """What the viewport callback does, callable inside any bound framebuffer: the
    opaque water (display COMBINED) or the glint alone, in display colour through the
    scene's view transform (``lut``: its table; default the viewport's), composited
    under what is already drawn there, depth-tested against the scene, no depth
    writes.  Nothing is drawn until the table exists (its first build).
    ``srgb_target``: the bound framebuffer is sRGB-encoded, as a 3D view's overlay
    buffer is."""
    lut = view_transform.viewport_table(scene) if lut is None else lut
    if lut is None:
        return 0
    gpu.state.blend_set("NONE")
    gpu.state.depth_test_set("LESS_EQUAL")
    gpu.state.depth_mask_set(False)
    try:
        return draw_oceans(scene, view_world, projection, width, height, view_layer, lut,
                           srgb_target)
    finally:
        gpu.state.depth_mask_set(True)
        gpu.state.depth_test_set("NONE")
        gpu.state.blend_set("NONE")


def viewport_callback():
    context = bpy.context
    region, region_data = context.region, context.region_data
    if region is None or region_data is None or not context.scene.glint.show_viewport:
        return
    try:
        draw_viewport(context.scene, np.array(region_data.view_matrix),
                      np.array(region_data.window_matrix), region.width, region.height,
                      context.view_layer, srgb_target=True)
    except Exception as err:  # a draw callback must never take the viewport down
        status.report_viewport_error(f"Glint viewport drawing failed: {err}")


@persistent
def on_load_post(*_args):
    """A new file: forget the old file's messages; the draw handler stays, once; the
    view settings are heard again (a load clears the message bus)."""
    status.clear()
    view_transform.subscribe()


@persistent
def on_frame_change_post(*_args):
    status.tag_redraw()


HANDLERS = ((bpy.app.handlers.load_post, on_load_post),
            (bpy.app.handlers.frame_change_post, on_frame_change_post))


def register():
    for handlers, fn in HANDLERS:
        if fn not in handlers:
            handlers.append(fn)
    view_transform.subscribe()
    if _STATE["handle"] is None:
        _STATE["handle"] = bpy.types.SpaceView3D.draw_handler_add(
            viewport_callback, (), "WINDOW", "POST_VIEW")


def unregister():
    if _STATE["handle"] is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_STATE["handle"], "WINDOW")
        _STATE["handle"] = None
    view_transform.unsubscribe()
    for handlers, fn in reversed(HANDLERS):
        while fn in handlers:
            handlers.remove(fn)
    status.clear()
    _LIGHTS.clear()
