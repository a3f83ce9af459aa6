"""The viewport's view transform: the table that Blender's colour management fills, read
by the numpy twin (core.display), against Blender colour-managing the same radiances
directly; and the table's shaper against its closed form."""

import os
import tempfile

import bpy
import numpy as np
import pytest

from addon import view_transform
from addon.core import display


def managed(scene, radiance):
    """Blender's own colour management of (n, 3) radiances: a float image saved through
    the scene's view settings as a 16-bit PNG (independent of the table)."""
    n = len(radiance)
    image = bpy.data.images.new("Direct", n, 1, float_buffer=True)
    image.pixels.foreach_set(np.concatenate([radiance, np.ones((n, 1))], -1)
                             .astype(np.float32).ravel())
    scene.render.dither_intensity = 0.0
    settings = scene.render.image_settings
    settings.file_format, settings.color_mode, settings.color_depth = "PNG", "RGB", "16"
    path = os.path.join(tempfile.mkdtemp(), "direct.png")
    image.save_render(path, scene=scene)
    bpy.data.images.remove(image)
    shown = bpy.data.images.load(path)
    shown.colorspace_settings.name = "Non-Color"
    out = np.empty(len(shown.pixels), np.float32)
    shown.pixels.foreach_get(out)
    bpy.data.images.remove(shown)
    return out.reshape(n, 4)[:, :3]


def test_the_shaper_puts_radiance_one_on_a_node_and_inverts():
    t = np.linspace(0.0, 1.0, 101)
    np.testing.assert_allclose(display.lut_coordinate(display.lut_radiance(t)), t, atol=1e-12)
    assert display.lut_coordinate(1.0) * (display.LUT_SIZE - 1) == pytest.approx(
        display.UNIT_NODE, abs=1e-9)
    assert display.lut_coordinate(-1.0) == 0.0 and display.lut_coordinate(1e9) == 1.0


@pytest.mark.parametrize("view, exposure", [("Standard", 0.0), ("Filmic", 0.5), ("AgX", -0.5)])
def test_the_table_reads_as_blender_colour_manages(empty_file, view, exposure):
    scene = empty_file
    try:
        scene.view_settings.view_transform = view
    except TypeError:
        pytest.skip(f"no {view} in this Blender's colour configuration")
    scene.view_settings.exposure = exposure
    rng = np.random.default_rng(3)
    radiance = np.concatenate([rng.random((2000, 3)) ** 3 * 2,  # water and sky
                               np.exp2(rng.uniform(-10, 12, (2000, 3)))])  # to glints
    err = 255 * np.abs(display.display_transform(view_transform.table(scene), radiance)
                       - managed(scene, radiance))
    p99, worst = np.percentile(err, 99), err.max()
    print(f"{view}, exposure {exposure}: 99th percentile {p99:.2f}/255, max {worst:.2f}/255")
    # measured (bpy 5.0.1, 99th percentile / max): Standard 0.27 / 0.30, Filmic at +0.5
    # 0.64 / 1.94, AgX at -0.5 1.23 / 5.37 (AgX mixes the channels most); a half code
    # value of margin over the worst 99th percentile
    assert p99 <= 1.75 and worst <= 8.0


def test_the_table_follows_every_view_setting(empty_file):
    scene = empty_file
    keys = {view_transform.settings_key(scene)}
    for name, value in (("view_transform", "Standard"), ("exposure", 1.0), ("gamma", 1.5),
                        ("use_curve_mapping", True)):
        setattr(scene.view_settings, name, value)
        keys.add(view_transform.settings_key(scene))
    assert len(keys) == 5
    first = view_transform.table(scene)
    assert view_transform.table(scene) is first  # cached while nothing changes
    scene.view_settings.exposure = 2.0
    assert view_transform.table(scene) is not first
