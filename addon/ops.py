"""Operators: add an ocean, edit its wave list, regenerate the waves from the spectrum."""

from __future__ import annotations

import bpy
from bpy.app.handlers import persistent
from bpy.props import EnumProperty, FloatProperty

from .core.method import MODES, MOST_CELLS
from .core.spectrum import SpectrumSettings, generate_waves
from .exr import CODECS as EXR_CODECS


def active_ocean(context):
    obj = context.active_object
    return obj if obj is not None and obj.glint.is_ocean else None


def fill_waves(obj) -> int:
    """Replace the ocean's waves with those of its spectrum settings; raise ValueError."""
    spec = obj.glint.spectrum
    waves = generate_waves(SpectrumSettings(
        spectrum=spec.spectrum, wind_velocity=spec.wind_velocity,
        fetch_jonswap=spec.fetch_jonswap, sharpen_peak_jonswap=spec.sharpen_peak_jonswap,
        wave_direction=spec.wave_direction, spread=spec.spread,
        wave_scale_min=spec.wave_scale_min, wave_scale_max=spec.wave_scale_max,
        count=spec.count, random_seed=spec.random_seed, gravity=obj.glint.gravity))
    obj.glint.waves.clear()
    for a, lam, th, ph in zip(waves.amplitude, waves.wavelength, waves.direction, waves.phase,
                              strict=True):
        item = obj.glint.waves.add()
        item.amplitude, item.wavelength, item.direction, item.phase = a, lam, th, ph
    obj.glint.active_wave = 0
    return len(waves)


class GLINT_OT_add_ocean(bpy.types.Operator):
    """Add a Glint ocean: a plane at the 3D cursor whose waves come from a wind spectrum"""

    bl_idname = "glint.add_ocean"
    bl_label = "Add Glint Ocean"
    bl_options = {"REGISTER", "UNDO"}

    size: FloatProperty(name="Size", description="Side of the ocean plane", unit="LENGTH",
                        default=200.0, min=0.01, max=1e6)

    def execute(self, context):
        half = 0.5 * self.size
        mesh = bpy.data.meshes.new("Ocean")
        mesh.from_pydata([(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
                         [], [(0, 1, 2, 3)])
        mesh.update()
        obj = bpy.data.objects.new("Ocean", mesh)
        obj.location = context.scene.cursor.location
        context.collection.objects.link(obj)
        for other in context.view_layer.objects:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        obj.glint.is_ocean = True
        fill_waves(obj)
        return {"FINISHED"}


class OceanOperator(bpy.types.Operator):
    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None


class GLINT_OT_generate_waves(OceanOperator):
    """Replace the ocean's waves with new ones drawn from its spectrum settings"""

    bl_idname = "glint.generate_waves"
    bl_label = "Generate Glint Waves"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj = active_ocean(context)
        try:
            count = fill_waves(obj)
        except ValueError as err:
            self.report({"ERROR"}, f"Ocean '{obj.name}': {err}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"Generated {count} waves")
        return {"FINISHED"}


class GLINT_OT_wave_add(OceanOperator):
    """Add a wave after the active one, copying it"""

    bl_idname = "glint.wave_add"
    bl_label = "Add Glint Wave"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        props = active_ocean(context).glint
        item = props.waves.add()
        if len(props.waves) > 1:
            source = props.waves[min(props.active_wave, len(props.waves) - 2)]
            for name in ("amplitude", "wavelength", "direction", "phase"):
                setattr(item, name, getattr(source, name))
            props.waves.move(len(props.waves) - 1, props.active_wave + 1)
            props.active_wave += 1
        else:
            props.active_wave = 0
        return {"FINISHED"}


class GLINT_OT_wave_remove(OceanOperator):
    """Remove the active wave"""

    bl_idname = "glint.wave_remove"
    bl_label = "Remove Glint Wave"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = active_ocean(context)
        return obj is not None and len(obj.glint.waves) > 0

    def execute(self, context):
        props = active_ocean(context).glint
        props.waves.remove(min(props.active_wave, len(props.waves) - 1))
        props.active_wave = max(0, min(props.active_wave, len(props.waves) - 1))
        return {"FINISHED"}


class GLINT_OT_wave_move(OceanOperator):
    """Move the active wave up or down the list"""

    bl_idname = "glint.wave_move"
    bl_label = "Move Glint Wave"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(items=[("UP", "Up", "Move up"), ("DOWN", "Down", "Move down")])

    def execute(self, context):
        props = active_ocean(context).glint
        target = props.active_wave + (-1 if self.direction == "UP" else 1)
        if not 0 <= target < len(props.waves):
            return {"CANCELLED"}
        props.waves.move(props.active_wave, target)
        props.active_wave = target
        return {"FINISHED"}


CLASSES = (GLINT_OT_add_ocean, GLINT_OT_generate_waves, GLINT_OT_wave_add, GLINT_OT_wave_remove,
           GLINT_OT_wave_move)


class GLINT_OT_bake(bpy.types.Operator):
    """Bake per-frame EXRs of the visible Glint oceans through the scene camera"""

    bl_idname = "glint.bake"
    bl_label = "Bake Glint Frames"
    bl_options = {"REGISTER"}

    frames: bpy.props.StringProperty(
        name="Frames", default="",
        description="A-B, A, A-B:STEP or a comma list of them; empty: the scene's frame "
                    "range and step")
    filepath: bpy.props.StringProperty(
        name="Output", description="'#' is the padded frame, '//' the .blend's folder",
        default="//glint/glint_####.exr", subtype="FILE_PATH")
    backend: EnumProperty(name="Backend", items=[
        ("gpu", "GPU", "The GLSL, offscreen"), ("numpy", "numpy", "The numpy core")])
    force: bpy.props.BoolProperty(name="Force", description="Redo frames that are up to date")
    half: bpy.props.BoolProperty(name="Half Float", description="Write half floats")
    passes: EnumProperty(
        name="Passes", options={"ENUM_FLAG"}, description="The channel groups written",
        items=[("combined", "Combined", "Everything Glint draws, with the ocean's coverage "
                "as alpha"),
               ("glint", "Glint", "The light's glint, its coverage and variance"),
               ("env", "Environment", "The World reflected"),
               ("water", "Water", "The water's own colour"), ("depth", "Depth", "Z")],
        default={"glint", "env", "water", "combined", "depth"})
    codec: EnumProperty(
        name="Codec", description="EXR compression, as Blender's output settings name it",
        items=[(name, name.title() if len(name) > 4 else name, what)
               for name, (_openexr, what) in EXR_CODECS.items()], default="ZIP")
    antialiasing: EnumProperty(
        name="Antialiasing", description="Override every ocean's mode (for comparisons)",
        items=[("OCEAN", "Each Ocean's", "Every ocean's own mode"),
               *[(m, m.replace("_", " ").title(), "") for m in MODES]], default="OCEAN")
    refine_cells: bpy.props.IntProperty(
        name="Cells", min=0, max=MOST_CELLS, default=0,
        description="Override every ocean's render cells per lit pixel (0: each ocean's own)")
    scene: bpy.props.StringProperty(
        name="Scene", description="The scene to bake, made the active one; empty: this one")

    _timer = None
    _steps = None
    _done = 0
    _total = 0

    def _start(self, context):
        from . import bake
        from .scene import GlintInputError
        scene = bpy.data.scenes.get(self.scene) if self.scene else context.scene
        if scene is None:
            raise GlintInputError(f"no scene named {self.scene!r}")
        if scene != context.scene and context.window is not None:
            context.window.scene = scene  # made active, so that it is evaluated
        frames = bake.parse_frames(self.frames, scene)
        self._total = len(frames)
        self._steps = bake.bake_steps(
            scene, frames, self.filepath, self.backend, self.force, self.half,
            report=lambda line: self.report({"INFO"}, line), passes=sorted(self.passes),
            antialiasing=None if self.antialiasing == "OCEAN" else self.antialiasing,
            refine_cells=self.refine_cells or None, codec=self.codec,
            view_layer=context.view_layer)

    def draw(self, context):
        """The dialog of ``invoke``: the operator's options, the last ones used."""
        layout = self.layout
        layout.use_property_split = True
        layout.prop(self, "frames")
        layout.prop(self, "filepath")
        layout.prop_search(self, "scene", bpy.data, "scenes")
        layout.prop(self, "passes")
        layout.prop(self, "codec")
        layout.prop(self, "half")
        layout.prop(self, "antialiasing")
        layout.prop(self, "refine_cells")
        layout.prop(self, "backend")
        layout.prop(self, "force")

    def execute(self, context):
        """Scripts and background Blender: every frame now.  From the dialog
        (``invoke``), a modal bake that keeps the window responsive."""
        from .scene import GlintInputError
        modal = self._dialog and context.window is not None
        self._dialog = False
        try:
            self._start(context)
            if modal:
                return self._run_modal(context)
            for _ in self._steps:
                pass
        except GlintInputError as err:
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        return {"FINISHED"}

    _dialog = False

    def invoke(self, context, _event):
        self._dialog = True
        return context.window_manager.invoke_props_dialog(self, width=420)

    def _run_modal(self, context):
        wm = context.window_manager
        wm.progress_begin(0, max(self._total, 1))
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        _BAKING.add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        from .scene import GlintInputError
        if event.type == "ESC" or self not in _BAKING:
            self._finish(context)
            self.report({"WARNING"}, f"Glint bake cancelled after {self._done} frames")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            next(self._steps)
        except StopIteration:
            self._finish(context)
            self.report({"INFO"}, f"Glint baked {self._done} frames")
            return {"FINISHED"}
        except GlintInputError as err:
            self._finish(context)
            self.report({"ERROR"}, str(err))
            return {"CANCELLED"}
        self._done += 1
        context.window_manager.progress_update(self._done)
        return {"RUNNING_MODAL"}

    def _finish(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        _BAKING.discard(self)
        steps, self._steps = self._steps, None
        if steps is not None:
            from .scene import GlintInputError
            try:
                steps.close()  # waits for the frame being written
            except GlintInputError as err:
                self.report({"ERROR"}, str(err))


_BAKING: set = set()  # running UI bakes; a file load cancels them


def cancel_bakes():
    _BAKING.clear()


@persistent
def on_load_pre(*_args):
    """Another file is coming: a UI bake of this one stops at its next step."""
    cancel_bakes()


def register():
    if on_load_pre not in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.append(on_load_pre)


def unregister():
    while on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(on_load_pre)


CLASSES = (*CLASSES, GLINT_OT_bake)
