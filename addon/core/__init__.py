"""Glint's numeric core: the executable specification of the method.

numpy only -- no bpy, gpu or mathutils anywhere below this package (a test
enforces it).  The GLSL in ``shaders/`` mirrors these functions by name.
"""

from .geometry import Camera, Light
from .method import MODES, Settings, render
from .reference import Reference, reference, relative_l2
from .spectrum import SpectrumSettings, generate_waves
from .waves import Waves

__all__ = ["MODES", "Camera", "Light", "Reference", "Settings", "SpectrumSettings", "Waves",
           "generate_waves", "reference", "relative_l2", "render"]
