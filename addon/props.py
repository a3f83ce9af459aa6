"""Ocean properties.  Each group attaches itself to its ID type (``bl_id_type``) when
registered and detaches when unregistered, as Blender's hydra_storm add-on does.

The scripting API (keep these names): ``obj.glint.is_ocean``, ``obj.glint.waves``
(``amplitude``, ``wavelength``, ``direction``, ``phase``), ``obj.glint.light``,
``obj.glint.shutter``, ``obj.glint.shutter_position``, ``obj.glint.displacement``,
``obj.glint.gravity``, ``obj.glint.antialiasing``, ``obj.glint.refine_cells`` (3D views),
``obj.glint.render_refine_cells`` (bakes), ``obj.glint.water_color`` and
``obj.glint.spectrum``; ``scene.glint.show_viewport``, ``scene.glint.viewport_display``
and ``scene.glint.environment_resolution``.
"""

from __future__ import annotations

import math

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
)

from .core.method import MODES, MOST_CELLS, REFINE_CELLS, VIEWPORT_REFINE_CELLS

ANTIALIASING_ITEMS = [
    ("OFF", "Off", "Point sampling: one ray through the pixel centre at the frame time"),
    ("SPATIAL", "Spatial", "Filter the waves that alias within a pixel, no temporal integral"),
    ("TEMPORAL", "Temporal", "Integrate the reflection over the shutter interval, no filtering"),
    ("FULL", "Full", "The paper's method: band split, temporal arc, circular lobe"),
    ("FULL_ELLIPTICAL", "Full Elliptical",
     "Full, with an elliptical reflection lobe, the pixel spread of the resolved waves and "
     "lit pixels cut into cells"),
]
assert tuple(item[0] for item in ANTIALIASING_ITEMS) == MODES


def is_glint_light(_self, obj) -> bool:
    return obj.type == "LIGHT" and obj.data.type in {"POINT", "SUN"}


class AttachedGroup(bpy.types.PropertyGroup):
    """A property group that lives at ``<bl_id_type>.glint``."""

    bl_id_type = None

    @classmethod
    def register(cls):
        if cls.bl_id_type is not None:
            cls.bl_id_type.glint = PointerProperty(type=cls, name="Glint",
                                                   description="Glint ocean settings")

    @classmethod
    def unregister(cls):
        if cls.bl_id_type is not None:
            del cls.bl_id_type.glint


class GlintWave(bpy.types.PropertyGroup):
    amplitude: FloatProperty(
        name="Amplitude", description="Height of the crest above the mean surface",
        unit="LENGTH", default=0.1, min=0.0, max=1000.0, soft_max=10.0, precision=4)
    wavelength: FloatProperty(
        name="Wavelength", description="Distance between crests (> 0)", unit="LENGTH",
        default=10.0, min=1e-4, max=1e5, soft_min=0.01, soft_max=1000.0, precision=4)
    direction: FloatProperty(
        name="Direction", description="Travel direction, from local +X towards +Y",
        subtype="ANGLE", default=0.0, min=-4 * math.pi, max=4 * math.pi)
    phase: FloatProperty(
        name="Phase", description="Phase offset of the wave", subtype="ANGLE", default=0.0,
        min=-4 * math.pi, max=4 * math.pi)


class GlintSpectrum(bpy.types.PropertyGroup):
    spectrum: EnumProperty(
        name="Spectrum", description="Wind-wave spectrum the waves are drawn from",
        items=[("JONSWAP", "JONSWAP", "Fetch-limited wind sea with a sharpened peak"),
               ("PIERSON_MOSKOWITZ", "Pierson-Moskowitz", "Fully developed sea")],
        default="JONSWAP")
    wind_velocity: FloatProperty(name="Wind Velocity", description="Wind speed",
                                 unit="VELOCITY", default=10.0, min=0.1,
                                 max=100.0)
    fetch_jonswap: FloatProperty(name="Fetch", description="Distance the wind blows over, km",
                                 default=120.0, min=0.01, max=10000.0)
    sharpen_peak_jonswap: FloatProperty(name="Sharpen Peak",
                                        description="JONSWAP peak enhancement (gamma)",
                                        default=3.3, min=1.0, max=10.0)
    wave_direction: FloatProperty(name="Direction", description="Mean wave direction",
                                  subtype="ANGLE", default=0.0)
    spread: FloatProperty(name="Spread",
                          description="Standard deviation of the wave directions",
                          subtype="ANGLE", default=0.5, min=0.0, max=math.pi)
    wave_scale_min: FloatProperty(name="Smallest Wave", description="Shortest wavelength",
                                  unit="LENGTH", default=0.05, min=1e-3, max=1e4)
    wave_scale_max: FloatProperty(name="Largest Wave", description="Longest wavelength",
                                  unit="LENGTH", default=200.0, min=1e-2, max=1e5)
    count: IntProperty(name="Waves", description="Number of sine waves", default=32, min=1,
                       max=1024)
    random_seed: IntProperty(name="Random Seed", description="Seed of phases and directions",
                             default=0, min=0)


class GlintOcean(AttachedGroup):
    bl_id_type = bpy.types.Object

    is_ocean: BoolProperty(name="Glint Ocean", description="Draw this object as a Glint ocean",
                           default=False)
    waves: CollectionProperty(type=GlintWave, name="Waves")
    active_wave: IntProperty(name="Active Wave", default=0, min=0)
    light: PointerProperty(
        type=bpy.types.Object, name="Light", poll=is_glint_light,
        description="Point (sphere) or sun light to reflect; unset: the scene's first one")
    use_scene_shutter: BoolProperty(
        name="Use Scene Motion Blur", default=True,
        description="With the render's motion blur on, take its shutter and position "
                    "(Render Properties > Motion Blur); otherwise, and with this off, the "
                    "ocean's own, so that the glint stays filtered over time")
    shutter: FloatProperty(name="Shutter", description="Shutter interval in frames",
                           default=1.0, min=0.0, max=100.0, soft_max=4.0)
    shutter_position: EnumProperty(
        name="Shutter Position", description="Where the interval sits around the frame",
        items=[("START", "Start", "The interval starts at the frame"),
               ("CENTER", "Center", "The interval is centred on the frame"),
               ("END", "End", "The interval ends at the frame (previous frame to this one)")],
        default="END")
    displacement: FloatProperty(
        name="Displacement", description="Displace the drawn surface by the resolved waves",
        subtype="FACTOR", default=0.0, min=0.0, max=1.0)
    gravity: FloatProperty(
        name="Gravity (m/s\u00b2)", default=9.81, min=0.01, max=1000.0,
        description="Gravity of the wave dispersion, in metres per second squared whatever "
                    "the scene's unit scale (wave lengths are in Blender units)")
    antialiasing: EnumProperty(name="Antialiasing", description="How the glint is antialiased",
                               items=ANTIALIASING_ITEMS, default="FULL_ELLIPTICAL")
    refine_cells: IntProperty(
        name="Viewport Cells", default=VIEWPORT_REFINE_CELLS, min=1, max=MOST_CELLS,
        description="Full Elliptical, in 3D views: cut each pixel the light reaches into "
                    "up to this many cells along its footprint, and an eighth as many "
                    "across (a quarter where the water mirrors the light's rim sharply, "
                    "twice an eighth where short waves sweep it far across the pixel), "
                    "shaded apart (1: none); each pixel takes as many as its waves "
                    "and view ask for. More is sharper and truer where few waves alias, "
                    "and costs mostly where the glint is")
    render_refine_cells: IntProperty(
        name="Render Cells", default=REFINE_CELLS, min=1, max=MOST_CELLS,
        description="Full Elliptical, in bakes: the most cells along a lit pixel of the "
                    "baked frames, an eighth as many across, a quarter where the water "
                    "mirrors the light's rim sharply, twice an eighth where short waves "
                    "sweep it far across the pixel (1: none)")
    water_color: FloatVectorProperty(
        name="Water Color", subtype="COLOR", size=3, min=0.0, max=1.0,
        default=(0.01, 0.035, 0.045),
        description="Albedo of the water body: the share of the light entering the water "
                    "that scatters back out (deep ocean: a few percent, blue-green)")
    spectrum: PointerProperty(type=GlintSpectrum, name="Spectrum")


class GlintScene(AttachedGroup):
    bl_id_type = bpy.types.Scene

    show_viewport: BoolProperty(name="Show Glint", description="Draw Glint oceans in 3D views",
                                default=True)
    viewport_display: EnumProperty(
        name="Display", description="What the 3D views draw on Glint oceans",
        items=[("COMBINED", "Water", "The glint, the World reflected and the water's colour"),
               ("GLINT", "Glint Only", "The light's glint alone, added over the scene")],
        default="COMBINED")
    environment_resolution: EnumProperty(
        name="World Map", description="Rows of the World's lat-long map (columns: twice as "
        "many); more is sharper in calm water and costs memory and capture time",
        items=[("128", "128", "256 x 128, 1.0 MB with its levels"),
               ("256", "256", "512 x 256, 4.2 MB with its levels"),
               ("512", "512", "1024 x 512, 16.7 MB with its levels")], default="256")


CLASSES = (GlintWave, GlintSpectrum, GlintOcean, GlintScene)
