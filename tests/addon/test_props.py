"""The scripting API: operators, limits, messages and the .blend round trip."""

import math

import bpy
import numpy as np
import pytest

from addon import scene as glint_scene
from addon.core.spectrum import SpectrumSettings, generate_waves
from tests.support.blender import make_ocean_scene


def test_add_ocean_at_the_cursor(empty_file):
    empty_file.cursor.location = (3.0, -2.0, 0.5)
    assert bpy.ops.glint.add_ocean(size=50.0) == {"FINISHED"}
    obj = bpy.context.active_object
    assert obj.glint.is_ocean and obj.select_get()
    assert tuple(obj.location) == pytest.approx((3.0, -2.0, 0.5))
    assert tuple(obj.dimensions[:2]) == pytest.approx((50.0, 50.0))
    assert len(obj.glint.waves) == obj.glint.spectrum.count == 32
    assert obj.glint.shutter == 1.0 and obj.glint.shutter_position == "END"
    assert obj.glint.antialiasing == "FULL_ELLIPTICAL" and obj.glint.gravity == pytest.approx(9.81)


def test_views_and_bakes_cut_lit_pixels_into_their_own_cells(empty_file):
    """Viewport and render cells, as Blender's subdivision has viewport and render levels:
    a 3D view's frame takes ``refine_cells``, a bake's ``render_refine_cells``."""
    from addon import bake
    ocean, _, _ = make_ocean_scene(empty_file, render_cells=None)  # the defaults
    assert (ocean.glint.refine_cells, ocean.glint.render_refine_cells) == (4, 32)
    ocean.glint.refine_cells, ocean.glint.render_refine_cells = 3, 7
    view, projection, w, h = glint_scene.camera_matrices(empty_file)
    frame = glint_scene.frame_for(ocean, empty_file, view, projection, w, h)
    assert frame.settings.refine_cells == 3
    assert bake.frame_inputs(empty_file, 240)[0].settings.refine_cells == 7
    ocean.glint.antialiasing = "FULL"  # the paper's mode cuts nothing, in either
    assert glint_scene.ocean_settings(ocean).refine_cells == 1
    assert glint_scene.ocean_settings(ocean, render=True).refine_cells == 1


def test_generated_waves_are_the_cores(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    obj.glint.spectrum.count = 5
    obj.glint.spectrum.random_seed = 9
    assert bpy.ops.glint.generate_waves() == {"FINISHED"}
    expected = generate_waves(SpectrumSettings(count=5, random_seed=9))
    got = glint_scene.ocean_waves(obj)
    np.testing.assert_allclose(got.amplitude, expected.amplitude, rtol=1e-6)
    np.testing.assert_allclose(got.wavelength, expected.wavelength, rtol=1e-6)


def test_bad_spectrum_is_reported_not_applied(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    before = len(obj.glint.waves)
    obj.glint.spectrum.wave_scale_min = 50.0
    obj.glint.spectrum.wave_scale_max = 5.0
    with pytest.raises(RuntimeError, match="wave_scale_min"):
        bpy.ops.glint.generate_waves()
    assert len(obj.glint.waves) == before
    assert any("smallest wave" in p for p in glint_scene.problems(obj, empty_file))


def test_wave_list_operators(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    props = bpy.context.active_object.glint
    props.spectrum.count = 3
    bpy.ops.glint.generate_waves()
    first = props.waves[0].wavelength
    props.active_wave = 0
    bpy.ops.glint.wave_add()
    assert len(props.waves) == 4 and props.active_wave == 1
    assert props.waves[1].wavelength == first
    bpy.ops.glint.wave_move(direction="DOWN")
    assert props.active_wave == 2 and props.waves[2].wavelength == first
    assert bpy.ops.glint.wave_move(direction="DOWN") == {"FINISHED"}
    assert bpy.ops.glint.wave_move(direction="DOWN") == {"CANCELLED"}
    bpy.ops.glint.wave_remove()
    assert len(props.waves) == 3
    for _ in range(3):
        bpy.ops.glint.wave_remove()
    assert len(props.waves) == 0
    assert not bpy.ops.glint.wave_remove.poll()
    assert any("no waves" in p for p in glint_scene.problems(bpy.context.active_object,
                                                              empty_file))


def test_limits_clamp_and_slipped_values_are_named(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    wave = obj.glint.waves[2]
    wave.wavelength = -5.0
    assert wave.wavelength > 0
    wave.amplitude = -1.0
    assert wave.amplitude == 0.0
    obj.glint.displacement = 7.0
    assert obj.glint.displacement == 1.0
    obj.glint.shutter = -1.0
    assert obj.glint.shutter == 0.0
    wave.phase = math.nan  # slips past every limit, as a script could
    with pytest.raises(glint_scene.GlintInputError, match="Ocean 'Ocean': wave 3 phase"):
        glint_scene.ocean_waves(obj)


def test_light_resolution_and_messages(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    with pytest.raises(glint_scene.GlintInputError, match="no light"):
        glint_scene.find_light(obj, empty_file)
    area = bpy.data.objects.new("Area", bpy.data.lights.new("Area", "AREA"))
    empty_file.collection.objects.link(area)
    with pytest.raises(glint_scene.GlintInputError, match="no light"):
        glint_scene.find_light(obj, empty_file)
    obj.glint.light = area  # a script can bypass the picker's poll
    with pytest.raises(glint_scene.GlintInputError, match="not a point or sun"):
        glint_scene.find_light(obj, empty_file)
    point = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    empty_file.collection.objects.link(point)
    obj.glint.light = None
    assert glint_scene.find_light(obj, empty_file) == point
    bpy.data.objects.remove(point)
    with pytest.raises(glint_scene.GlintInputError):
        glint_scene.find_light(obj, empty_file)


def test_shutter_interval_follows_blender_motion_blur(empty_file):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    empty_file.render.fps, empty_file.render.fps_base = 25, 1.0
    empty_file.frame_set(50)
    obj.glint.shutter = 0.5
    expected = {"END": (49.5, 50.0), "START": (50.0, 50.5), "CENTER": (49.75, 50.25)}
    for position, (f0, f1) in expected.items():
        obj.glint.shutter_position = position
        t0, t1, tf = glint_scene.shutter_interval(obj, empty_file)
        assert (t0, t1, tf) == pytest.approx((f0 / 25, f1 / 25, 2.0))


def test_properties_round_trip_through_a_blend_file(empty_file, tmp_path):
    ocean, sun, _ = make_ocean_scene(empty_file)
    props = ocean.glint
    props.light = sun
    props.shutter, props.shutter_position, props.displacement = 0.75, "CENTER", 0.25
    props.gravity, props.antialiasing = 3.7, "SPATIAL"
    props.spectrum.spectrum, props.spectrum.fetch_jonswap = "PIERSON_MOSKOWITZ", 33.0
    props.waves[4].phase = 1.2345678
    fields = ("amplitude", "wavelength", "direction", "phase")
    before = [[getattr(w, f) for f in fields] for w in props.waves]
    path = str(tmp_path / "ocean.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    props = bpy.data.objects["Ocean"].glint
    assert [[getattr(w, f) for f in fields] for w in props.waves] == before
    assert props.light.name == "Sun" and props.is_ocean
    assert (props.shutter, props.shutter_position, props.displacement) == (0.75, "CENTER", 0.25)
    assert props.gravity == pytest.approx(3.7) and props.antialiasing == "SPATIAL"
    assert props.spectrum.spectrum == "PIERSON_MOSKOWITZ"
    assert props.spectrum.fetch_jonswap == pytest.approx(33.0)


def _non_default(prop):
    """A legal value of an RNA property that differs from its default."""
    if prop.type == "BOOLEAN":
        return not prop.default
    if prop.type == "ENUM":
        return next(item.identifier for item in prop.enum_items
                    if item.identifier != prop.default)
    if prop.type == "INT":
        return min(prop.default + 3, prop.hard_max)
    if prop.type == "FLOAT":
        lo, hi = prop.soft_min, prop.soft_max
        value = lo + 0.37 * (hi - lo)
        value = value if value != prop.default else lo + 0.61 * (hi - lo)
        return value if prop.array_length == 0 else tuple(
            value * (i + 1) / prop.array_length for i in range(prop.array_length))
    return None


def test_every_property_survives_saving_and_reopening(empty_file, tmp_path):
    bpy.ops.glint.add_ocean(size=10.0)
    obj = bpy.context.active_object
    groups = {"ocean": obj.glint, "spectrum": obj.glint.spectrum, "wave": obj.glint.waves[1],
              "scene": empty_file.glint}
    expected = {}
    for label, group in groups.items():
        for prop in group.bl_rna.properties:
            if prop.identifier in {"rna_type", "name"} or prop.type in {"POINTER",
                                                                        "COLLECTION"}:
                continue
            value = _non_default(prop)
            if prop.identifier == "active_wave":
                value = 2
            setattr(group, prop.identifier, value)
            got = getattr(group, prop.identifier)
            expected[(label, prop.identifier)] = tuple(got) if prop.type == "FLOAT" and \
                prop.array_length else got
    assert len(expected) >= 22  # every scalar of every group
    path = str(tmp_path / "all.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Ocean"]
    groups = {"ocean": obj.glint, "spectrum": obj.glint.spectrum, "wave": obj.glint.waves[1],
              "scene": bpy.context.scene.glint}
    for (label, name), value in expected.items():
        got = getattr(groups[label], name)
        got = tuple(got) if isinstance(value, tuple) else got
        assert got == value, (label, name)  # exactly, bit for bit


def test_an_ocean_deleted_between_draws_is_simply_gone(gpu_ready, empty_file):
    import gpu

    from addon import draw, view_transform
    ocean, _, _ = make_ocean_scene(empty_file)
    view, proj, w, h = glint_scene.camera_matrices(empty_file)
    offscreen = gpu.types.GPUOffScreen(w, h)
    try:
        with offscreen.bind():
            lut = view_transform.table(empty_file)
            assert draw.draw_viewport(empty_file, view, proj, w, h, lut=lut) == 1
            bpy.data.objects.remove(ocean)
            lut = view_transform.table(empty_file)
            assert draw.draw_viewport(empty_file, view, proj, w, h, lut=lut) == 0
    finally:
        offscreen.free()
