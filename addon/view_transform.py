"""The scene's colour management as a lookup table, filled by Blender itself.

A 3D view shows the scene through its view transform, look, exposure, gamma and
curves, but a draw handler writes display-space colour.  So Glint asks Blender to
colour-manage the table's nodes (``core.display.lut_nodes``): they are written as a
float image and saved through ``Image.save_render`` with the scene's view settings
(a 16-bit PNG, with no dither), then read back.  That is the same transform Blender
applies to a render, whatever the OpenColorIO configuration holds.

The table is cached under a key of those settings and rebuilt only when they
change, from a timer: a draw callback may not create images or scenes.  A change
of the settings is heard on Blender's message bus, so the rebuild starts at once,
not at the next redraw (which an edit of the settings alone does not cause).
"""

from __future__ import annotations

import os
import shutil
import tempfile

import bpy
import numpy as np

from . import status
from .core import display

_CACHE: dict[tuple, np.ndarray] = {}
_PENDING: set = set()
_OWNER = object()  # the message-bus subscriptions' owner
_BUILDING: list = []  # non-empty while build() edits its scratch scene


def settings_key(scene) -> tuple:
    """Everything of the scene's colour management that changes what the display shows."""
    view = scene.view_settings
    curves = ()
    if view.use_curve_mapping:
        mapping = view.curve_mapping
        curves = (tuple(mapping.black_level), tuple(mapping.white_level),
                  tuple(tuple(tuple(p.location) for p in c.points) for c in mapping.curves))
    return (scene.display_settings.display_device, view.view_transform, view.look,
            round(view.exposure, 6), round(view.gamma, 6), view.use_curve_mapping, curves)


def copy_view_settings(source, target):
    target.display_settings.display_device = source.display_settings.display_device
    view, into = source.view_settings, target.view_settings
    into.view_transform = view.view_transform
    into.look = view.look
    into.exposure, into.gamma = view.exposure, view.gamma
    into.use_curve_mapping = view.use_curve_mapping
    if view.use_curve_mapping:
        mapping, copy = view.curve_mapping, into.curve_mapping
        copy.black_level, copy.white_level = mapping.black_level, mapping.white_level
        for curve, twin in zip(mapping.curves, copy.curves, strict=True):
            while len(twin.points) > 2:
                twin.points.remove(twin.points[-1])
            for i, point in enumerate(curve.points):
                if i < len(twin.points):
                    twin.points[i].location = point.location
                else:
                    twin.points.new(*point.location)
        copy.update()


def build(scene, size: int = display.LUT_SIZE) -> np.ndarray:
    """(size, size, size, 3) display colours of ``core.display.lut_nodes``, as Blender's
    colour management of ``scene`` shows them."""
    nodes = display.lut_nodes(size).reshape(size * size, size, 3)  # rows: (b, g); columns: r
    rgba = np.concatenate([nodes, np.ones((*nodes.shape[:2], 1))], -1).astype(np.float32)
    image = bpy.data.images.new("GlintViewTransform", size, size * size, float_buffer=True)
    holder = bpy.data.scenes.new("GlintViewTransform")
    folder = tempfile.mkdtemp(prefix="glint_view_")
    loaded = None
    _BUILDING.append(holder.name)
    try:
        image.pixels.foreach_set(rgba.ravel())
        copy_view_settings(scene, holder)
        holder.render.dither_intensity = 0.0
        settings = holder.render.image_settings
        settings.file_format, settings.color_mode, settings.color_depth = "PNG", "RGB", "16"
        path = os.path.join(folder, "lut.png")
        image.save_render(path, scene=holder)
        loaded = bpy.data.images.load(path, check_existing=False)
        loaded.colorspace_settings.name = "Non-Color"  # the display values, as written
        out = np.empty(len(loaded.pixels), np.float32)
        loaded.pixels.foreach_get(out)
        return out.reshape(size, size, size, 4)[..., :3].astype(np.float64)
    finally:
        _BUILDING.pop()
        for block, kind in ((loaded, bpy.data.images), (image, bpy.data.images),
                            (holder, bpy.data.scenes)):
            if block is not None:
                kind.remove(block)
        shutil.rmtree(folder, ignore_errors=True)


def table(scene) -> np.ndarray:
    """The scene's table, built now if it is not cached (bakes, tests, timers)."""
    key = settings_key(scene)
    if key not in _CACHE:
        _CACHE.clear()  # one set of view settings at a time
        _CACHE[key] = build(scene)
    return _CACHE[key]


def viewport_table(scene):
    """The table for drawing: the cached one, or else the last one (None the first time)
    while a timer builds the new one (a draw callback cannot create the image it needs)."""
    key = settings_key(scene)
    if key in _CACHE:
        return _CACHE[key]
    build_later(scene)
    return next(iter(_CACHE.values()), None)


def build_later(scene):
    """Have a timer build the scene's table (once however often asked) and redraw."""
    if scene.name not in _PENDING:
        _PENDING.add(scene.name)
        bpy.app.timers.register(lambda name=scene.name: _build_later(name), first_interval=0.0)


def _settings_changed():
    """An edit of the view settings (message bus; never inside a draw): the new table at
    once, then a redraw.  The table's own scratch scene is edited while it is built:
    those edits are not the user's."""
    scene = bpy.context.scene
    if not _BUILDING and scene is not None and settings_key(scene) not in _CACHE:
        _build_later(scene.name)  # now, not from a timer


def subscribe():
    """Hear every edit of a view or display setting (once; again after a file load,
    which clears the message bus)."""
    bpy.msgbus.clear_by_owner(_OWNER)
    for kind in (bpy.types.ColorManagedViewSettings, bpy.types.ColorManagedDisplaySettings,
                 bpy.types.CurveMapping):
        bpy.msgbus.subscribe_rna(key=kind, owner=_OWNER, args=(), notify=_settings_changed)


def _build_later(scene_name):
    _PENDING.discard(scene_name)
    scene = bpy.data.scenes.get(scene_name)
    if scene is not None:
        try:
            table(scene)
        except Exception as err:  # a timer must not raise into Blender's event loop
            status.report_viewport_error(f"Glint could not read the view transform: {err}")
        status.tag_redraw()
    return None


def unsubscribe():
    bpy.msgbus.clear_by_owner(_OWNER)


def free():
    _CACHE.clear()
    _PENDING.clear()
