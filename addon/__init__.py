"""Glint: antialiased sun and moon glints on an ocean of sine waves, for Blender."""

__version__ = "0.1.0"
