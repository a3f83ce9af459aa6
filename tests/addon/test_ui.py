"""The panels' draw code, run against a recording layout (background Blender has no UI).

Every property a panel shows must exist on the data it names, and every
operator it offers must be registered: a typo would otherwise only show in a
real Blender window.
"""

import bpy
import pytest

from addon import ui
from tests.support.blender import make_ocean_scene


class Layout:
    """Duck-typed UILayout: records prop/operator/label calls and checks their targets."""

    def __init__(self, log):
        self.log = log
        self.use_property_split = False
        self.active = True

    def _child(self, *_args, **_kwargs):
        return Layout(self.log)

    row = column = box = split = _child

    def prop(self, data, name, **_kwargs):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no {name!r}"
        self.log.append(("prop", name))

    def operator(self, idname, **_kwargs):
        module, name = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), name), idname
        getattr(getattr(bpy.ops, module), name).get_rna_type()  # registered
        self.log.append(("operator", idname))
        return type("Props", (), {})()

    def label(self, text="", **_kwargs):
        self.log.append(("label", text))

    def template_list(self, list_type, _list_id, data, prop, active_data, active_prop,
                      **_kwargs):
        assert hasattr(bpy.types, list_type)
        assert prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties
        self.log.append(("list", prop))

    def menu(self, idname, **_kwargs):
        self.log.append(("menu", idname))

    def separator(self, **_kwargs):
        pass


def draw(panel_cls, context):
    log = []
    panel = type("P", (), {"layout": Layout(log)})()
    panel_cls.draw(panel, context)
    return log


@pytest.fixture
def context(empty_file):
    ocean, _, _ = make_ocean_scene(empty_file)
    return type("Ctx", (), {"object": ocean, "scene": empty_file,
                            "view_layer": empty_file.view_layers[0]})()


def test_ocean_panel_shows_the_scripting_api(context):
    log = draw(ui.GLINT_PT_ocean, context)
    shown = {name for kind, name in log if kind == "prop"}
    assert {"antialiasing", "refine_cells", "render_refine_cells", "light", "shutter",
            "shutter_position",
            "displacement", "gravity", "amplitude", "wavelength", "direction",
            "phase"} <= shown
    assert ("list", "waves") in log
    assert {"glint.wave_add", "glint.wave_remove", "glint.wave_move"} <= {
        name for kind, name in log if kind == "operator"}


def test_problems_are_listed_in_the_panel(context):
    context.object.glint.waves[0].wavelength = float("nan")
    labels = [text for kind, text in draw(ui.GLINT_PT_ocean, context) if kind == "label"]
    assert any("wave 1 wavelength is not a finite number" in text for text in labels)


def test_spectrum_and_sidebar_panels(context):
    log = draw(ui.GLINT_PT_spectrum, context)
    assert ("operator", "glint.generate_waves") in log
    assert {"wind_velocity", "fetch_jonswap", "spread", "count"} <= {
        name for kind, name in log if kind == "prop"}
    log = draw(ui.GLINT_PT_viewport, context)
    assert ("prop", "show_viewport") in log and ("operator", "glint.bake") in log
    assert ui.GLINT_PT_ocean.poll(context)
    context.object.glint.is_ocean = False
    assert not ui.GLINT_PT_ocean.poll(context)
