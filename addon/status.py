"""What went wrong where, for the panels, and the redraw that shows it.

A draw callback or a timer must never raise into Blender, so problems are kept here,
per ocean object (its name) or for the viewport as a whole, and each ocean's panel
lists its own (``errors_for``).  Imports nothing else of Glint: every part may report.
"""

from __future__ import annotations

import bpy

VIEWPORT_KEY = "<viewport>"  # a failure of the whole callback, not of one ocean
_ERRORS: dict[str, str] = {}


def report(name: str, message: str) -> None:
    """A problem of the ocean object ``name`` (``VIEWPORT_KEY``: of the viewport)."""
    _ERRORS[name] = message


def report_viewport_error(message: str) -> None:
    """A failure of the viewport as a whole, shown in every ocean's panel."""
    _ERRORS[VIEWPORT_KEY] = message


def resolve(name: str) -> None:
    """The ocean ``name`` (or the viewport) drew: its problem is gone."""
    _ERRORS.pop(name, None)


def errors_for(obj) -> list[str]:
    """The ocean's own drawing problem and any failure of the viewport callback."""
    return [m for m in (_ERRORS.get(obj.name), _ERRORS.get(VIEWPORT_KEY)) if m]


def clear() -> None:
    _ERRORS.clear()


def tag_redraw() -> None:
    """Redraw every 3D view, so that a change made outside a draw shows."""
    wm = bpy.context.window_manager
    for window in getattr(wm, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
