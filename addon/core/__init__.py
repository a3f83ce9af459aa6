"""Glint's numeric core: the executable specification of the method.

numpy only -- no bpy, gpu or mathutils anywhere below this package (a test
enforces it).  The GLSL in ``shaders/`` mirrors these functions by name.

``reference`` (the brute-force supersampled reference) and ``scenes`` (the named
test scenes) are development tools: they stay out of the extension's zip, so
nothing here imports them.
"""

from .geometry import Camera, Light
from .method import MODES, Settings, render
from .spectrum import SpectrumSettings, generate_waves
from .waves import Waves

__all__ = ["MODES", "Camera", "Light", "Settings", "SpectrumSettings", "Waves", "generate_waves",
           "render"]
