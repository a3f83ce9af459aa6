"""Panels: the ocean's settings in Object properties, a toggle in the 3D view sidebar."""

from __future__ import annotations

import bpy

from . import MIN_BLENDER, exr, scene, status
from . import world as glint_world


def platform_notes(layout):
    """One line a problem of this Blender or platform: the panels' share of the console's
    warnings at registration."""
    if bpy.app.version < MIN_BLENDER:
        layout.label(text=f"Glint needs Blender {MIN_BLENDER[0]}.{MIN_BLENDER[1]} or newer",
                     icon="ERROR")
    if not exr.available():
        layout.label(text="No OpenEXR for this platform: bakes are off", icon="ERROR")


class GLINT_UL_waves(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active, _prop):
        row = layout.row(align=True)
        row.prop(item, "amplitude", text="", emboss=False)
        row.prop(item, "wavelength", text="", emboss=False)
        row.prop(item, "direction", text="", emboss=False)


class ObjectPanel(bpy.types.Panel):
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.glint.is_ocean


class GLINT_PT_ocean(ObjectPanel):
    bl_label = "Glint Ocean"

    def draw(self, context):
        obj = context.object
        props = obj.glint
        layout = self.layout
        layout.use_property_split = True
        platform_notes(layout)
        for message in scene.problems(obj, context.scene) + status.errors_for(obj):
            layout.label(text=message, icon="ERROR")
        layout.prop(props, "antialiasing")
        col = layout.column(align=True)
        col.active = props.antialiasing == "FULL_ELLIPTICAL"
        col.prop(props, "refine_cells", text="Cells Viewport")
        col.prop(props, "render_refine_cells", text="Render")
        layout.prop(props, "light")
        fallback = scene.fallback_light(obj, context.scene, context.view_layer)
        if fallback:
            layout.label(text=f"Reflects '{fallback}', the scene's first light", icon="INFO")
        for node in glint_world.drawn_sun_discs(context.scene, view_layer=context.view_layer):
            layout.label(text=f"The World's '{node}' sun disc is left out: Glint draws this "
                         "sun", icon="INFO")
        layout.prop(props, "use_scene_shutter")
        try:
            length, position, source = scene.shutter(obj, context.scene)
        except scene.GlintInputError:
            source = None
        col = layout.column(align=True)
        col.active = source != "scene"
        col.prop(props, "shutter")
        col.prop(props, "shutter_position")
        if source == "scene":
            layout.label(text=f"Shutter: the scene's motion blur, {length:g} frames, "
                         f"{position.lower()}", icon="INFO")
        layout.prop(props, "displacement")
        layout.prop(props, "gravity")
        layout.prop(props, "water_color")
        layout.label(text=f"Waves ({len(props.waves)})")
        row = layout.row()
        row.template_list("GLINT_UL_waves", "", props, "waves", props, "active_wave", rows=5)
        col = row.column(align=True)
        col.operator("glint.wave_add", icon="ADD", text="")
        col.operator("glint.wave_remove", icon="REMOVE", text="")
        col.separator()
        col.operator("glint.wave_move", icon="TRIA_UP", text="").direction = "UP"
        col.operator("glint.wave_move", icon="TRIA_DOWN", text="").direction = "DOWN"
        if props.waves and 0 <= props.active_wave < len(props.waves):
            wave = props.waves[props.active_wave]
            col = layout.column(align=True)
            for name in ("amplitude", "wavelength", "direction", "phase"):
                col.prop(wave, name)


class GLINT_PT_spectrum(ObjectPanel):
    bl_label = "Spectrum"
    bl_parent_id = "GLINT_PT_ocean"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        spec = context.object.glint.spectrum
        layout = self.layout
        layout.use_property_split = True
        layout.prop(spec, "spectrum")
        for name in ("wind_velocity", "fetch_jonswap", "sharpen_peak_jonswap", "wave_direction",
                     "spread", "wave_scale_min", "wave_scale_max", "count", "random_seed"):
            row = layout.row()
            row.active = spec.spectrum == "JONSWAP" or not name.endswith("jonswap")
            row.prop(spec, name)
        layout.operator("glint.generate_waves", icon="FILE_REFRESH")


class GLINT_PT_viewport(bpy.types.Panel):
    bl_label = "Glint"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Glint"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.glint
        platform_notes(layout)
        layout.prop(settings, "show_viewport")
        row = layout.row()
        row.active = settings.show_viewport
        row.prop(settings, "viewport_display", expand=True)
        layout.prop(settings, "environment_resolution")
        layout.operator("glint.add_ocean", icon="MOD_OCEAN")
        layout.operator("glint.bake", icon="RENDER_ANIMATION")


class GLINT_MT_add(bpy.types.Menu):
    bl_label = "Glint"
    bl_idname = "GLINT_MT_add"

    def draw(self, _context):
        self.layout.operator("glint.add_ocean", icon="MOD_OCEAN")


def add_menu_entry(self, _context):
    self.layout.menu(GLINT_MT_add.bl_idname, icon="MOD_OCEAN")


CLASSES = (GLINT_UL_waves, GLINT_PT_ocean, GLINT_PT_spectrum, GLINT_PT_viewport, GLINT_MT_add)


def register_menus():
    bpy.types.VIEW3D_MT_add.append(add_menu_entry)


def unregister_menus():
    bpy.types.VIEW3D_MT_add.remove(add_menu_entry)
