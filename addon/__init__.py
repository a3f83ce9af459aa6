"""Glint: antialiased sun and moon glints on an ocean of sine waves, for Blender.

Importing this package needs no Blender (``addon.core`` is numpy only);
``register`` pulls in the Blender glue.
"""

__version__ = "0.2.1"


def _classes():
    from . import ops, props, ui
    return props.CLASSES + ops.CLASSES + ui.CLASSES


def _use_extension_cache():
    import bpy

    from .core import table
    try:
        table.set_cache_dir(bpy.utils.extension_path_user(__package__, path="cache",
                                                          create=True))
    except (ValueError, RuntimeError, TypeError):
        table.set_cache_dir(None)  # running from a source tree, not as an extension


_CLI = {"handle": None}


def register():
    import bpy

    from . import cli, draw, ui
    _use_extension_cache()
    for cls in _classes():
        bpy.utils.register_class(cls)
    ui.register_menus()
    draw.register()
    if hasattr(bpy.utils, "register_cli_command"):  # blender -c glint bake ...
        _CLI["handle"] = bpy.utils.register_cli_command("glint", cli.blender_command)


def unregister():
    import bpy

    from . import draw, ui, world
    from .render import renderer, shader
    if _CLI["handle"] is not None:
        bpy.utils.unregister_cli_command(_CLI["handle"])
        _CLI["handle"] = None
    draw.unregister()
    ui.unregister_menus()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
    renderer.RESOURCES.free()
    shader.free()
    world.free()
