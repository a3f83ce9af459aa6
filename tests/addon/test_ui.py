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

    def prop_search(self, data, name, search_data, search_name, **_kwargs):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no {name!r}"
        assert hasattr(search_data, search_name)
        self.log.append(("prop", name))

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


def test_the_bake_dialog_offers_every_option_of_the_operator(context):
    from addon import ops
    log = []
    # draw's ``self`` is the operator: its options are checked on the real ones
    options = bpy.context.window_manager.operator_properties_last("glint.bake")
    ops.GLINT_OT_bake.draw(_Bound(options, log), context)
    shown = [name for kind, name in log if kind == "prop"]
    assert sorted(shown) == sorted(ops.GLINT_OT_bake.__annotations__)
    assert {"half", "codec", "antialiasing", "refine_cells", "scene"} <= set(shown)


class _Bound:
    """An operator as its draw sees it: ``self.layout``, whose props name ``self``."""

    def __init__(self, properties, log):
        self.layout = _OperatorLayout(log, properties)


class _OperatorLayout(Layout):
    def __init__(self, log, properties):
        super().__init__(log)
        self.properties = properties

    def prop(self, data, name, **kwargs):
        super().prop(self.properties if isinstance(data, _Bound) else data, name, **kwargs)

    def prop_search(self, data, name, search_data, search_name, **kwargs):
        super().prop_search(self.properties if isinstance(data, _Bound) else data, name,
                            search_data, search_name, **kwargs)


def test_the_panel_says_when_the_worlds_sun_disc_is_left_out(context):
    scene = context.scene
    w = bpy.data.worlds.new("Sky")
    if w.node_tree is None:
        w.use_nodes = True
    sky = w.node_tree.nodes.new("ShaderNodeTexSky")
    w.node_tree.links.new(sky.outputs[0], w.node_tree.nodes["Background"].inputs["Color"])
    scene.world = w
    sky.sun_disc, sky.sun_rotation = True, 1.5708  # towards +X
    sky.sun_elevation = 0.10472  # 6 degrees, the scene's sun
    scene.frame_set(240)
    labels = [text for kind, text in draw(ui.GLINT_PT_ocean, context) if kind == "label"]
    assert any("'Sky Texture' sun disc is left out" in text for text in labels), labels
    sky.sun_elevation = 0.5
    labels = [text for kind, text in draw(ui.GLINT_PT_ocean, context) if kind == "label"]
    assert not any("sun disc" in text for text in labels)
