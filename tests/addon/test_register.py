"""Registration is clean, symmetric and repeatable."""

import bpy

import addon
from addon import draw, ops, props, ui


def glint_state():
    classes = props.CLASSES + ops.CLASSES + ui.CLASSES
    return {
        "types": [cls.__name__ for cls in classes if cls.is_registered],
        "object": hasattr(bpy.types.Object, "glint"),
        "scene": hasattr(bpy.types.Scene, "glint"),
        "load_post": bpy.app.handlers.load_post.count(draw.on_load_post),
        "frame_change": bpy.app.handlers.frame_change_post.count(draw.on_frame_change_post),
        "draw": draw._STATE["handle"] is not None,
        "operator": _operator_exists(),
    }


def _operator_exists():
    try:
        bpy.ops.glint.add_ocean.get_rna_type()
        return True
    except (KeyError, AttributeError):
        return False


def test_register_and_unregister_twice_leave_nothing_behind():
    was_registered = props.GlintOcean.is_registered  # other tests may have left it on
    if was_registered:
        addon.unregister()
    before = glint_state()
    assert before == {"types": [], "object": False, "scene": False, "load_post": 0,
                      "frame_change": 0, "draw": False, "operator": False}
    for _ in range(2):
        addon.register()
        on = glint_state()
        assert len(on["types"]) == len(props.CLASSES + ops.CLASSES + ui.CLASSES)
        assert on["object"] and on["scene"] and on["draw"] and on["operator"]
        assert on["load_post"] == 1 and on["frame_change"] == 1
        addon.unregister()
        assert glint_state() == before
    if was_registered:
        addon.register()


def test_draw_handler_survives_a_file_load_once(registered, tmp_path):
    handle = draw._STATE["handle"]
    path = str(tmp_path / "empty.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    assert draw._STATE["handle"] is handle
    assert bpy.app.handlers.load_post.count(draw.on_load_post) == 1


def test_handlers_are_persistent():
    for _, fn in draw.HANDLERS:
        assert hasattr(fn, "_bpy_persistent"), fn.__name__  # what @persistent marks


def test_loading_a_file_cancels_a_running_ui_bake(registered):
    from addon import ops

    class Running:  # what GLINT_OT_bake.invoke registers while it steps frames
        pass
    bake = Running()
    ops._BAKING.add(bake)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bake not in ops._BAKING  # its next modal step sees this and finishes cleanly
