"""Glint: antialiased sun and moon glints on an ocean of sine waves, for Blender.

Importing this package needs no Blender (``addon.core`` is numpy only);
``register`` pulls in the Blender glue.
"""

def _manifest_version() -> str:
    """The version in blender_manifest.toml, the one source Blender's extension system and
    the bake's headers both read."""
    import tomllib
    from pathlib import Path
    with open(Path(__file__).with_name("blender_manifest.toml"), "rb") as f:
        return tomllib.load(f)["version"]


__version__ = _manifest_version()


def _classes():
    from . import ops, props, ui
    return props.CLASSES + ops.CLASSES + ui.CLASSES


MIN_BLENDER = (4, 2, 0)  # blender_manifest.toml's blender_version_min


def _use_extension_cache():
    import bpy

    from .core import table
    path_user = getattr(bpy.utils, "extension_path_user", None)  # new in 4.2
    try:
        table.set_cache_dir(path_user(__package__, path="cache", create=True))
    except (ValueError, RuntimeError, TypeError):
        table.set_cache_dir(None)  # running from a source tree, not as an extension


def startup_warnings(version, openexr: bool) -> list[str]:
    """What registration says once on the console: an unsupported Blender, no OpenEXR."""
    from . import exr
    found = []
    if tuple(version) < MIN_BLENDER:
        found.append(f"Glint needs Blender {'.'.join(map(str, MIN_BLENDER))} or newer; "
                     f"this is {'.'.join(map(str, version))}, where it is untested")
    if not openexr:
        found.append(exr.missing_message())
    return found


_CLI = {"handle": None}


def register():
    import bpy

    from . import cli, draw, exr, ops, ui
    for line in startup_warnings(bpy.app.version, exr.available()):
        print(f"Glint: {line}")
    _use_extension_cache()
    for cls in _classes():
        bpy.utils.register_class(cls)
    ui.register_menus()
    ops.register()
    draw.register()
    if hasattr(bpy.utils, "register_cli_command"):  # blender -c glint bake ...
        _CLI["handle"] = bpy.utils.register_cli_command("glint", cli.blender_command)


def unregister():
    import bpy

    from . import draw, ops, ui, view_transform, world
    from .render import renderer, shader
    if _CLI["handle"] is not None:
        bpy.utils.unregister_cli_command(_CLI["handle"])
        _CLI["handle"] = None
    draw.unregister()
    ops.unregister()
    ui.unregister_menus()
    for cls in reversed(_classes()):
        bpy.utils.unregister_class(cls)
    renderer.RESOURCES.free()
    shader.free()
    world.free()
    view_transform.free()
