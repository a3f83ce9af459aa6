"""Values no property limit stops (a script, an old .blend) never reach the core: each is
refused by name where Blender data becomes core inputs (``addon/scene.py``), and a bake
writes nothing and exits 2 with one line."""

import math

import bpy
import pytest

from addon import bake
from addon import scene as glint_scene
from tests.support.blender import run_cli, wavy_sea

NAN = math.nan


def setter(target, name, value):
    """Spoil ``name`` of the scene's ``target`` ('light', 'light.data', 'camera', ...)."""
    def spoil(scene, ocean, light, cam):
        objects = {"scene.render": scene.render, "ocean": ocean, "light": light,
                   "light.data": light.data, "camera": cam, "camera.data": cam.data}
        setattr(objects[target], name, value)
    return spoil


CASES = {  # what a script can write, and the name the error must carry
    "light energy": (setter("light.data", "energy", NAN), "Light 'Sun': power"),
    "light colour": (setter("light.data", "color", (NAN, 1.0, 1.0)), "Light 'Sun': color"),
    "light rotation": (setter("light", "rotation_euler", (NAN, 0.0, 0.0)), "Light 'Sun'"),
    "camera location": (setter("camera", "location", (0.0, NAN, 8.0)), "Camera 'Camera'"),
    "camera lens": (setter("camera.data", "lens", NAN), "Camera 'Camera': lens"),
    "ocean location": (setter("ocean", "location", (NAN, 0.0, 0.0)), "Ocean 'Ocean'"),
    "ocean rotation": (setter("ocean", "rotation_euler", (1e30, 0.0, 0.0)), "Ocean 'Ocean'"),
    "ocean scale 1e30": (setter("ocean", "scale", (1e30, 1e30, 1e30)), "Ocean 'Ocean'"),
    "ocean scale 0": (setter("ocean", "scale", (0.0, 0.0, 0.0)), "Ocean 'Ocean'"),
    "fps base": (setter("scene.render", "fps_base", NAN), "frame rate"),
}


@pytest.fixture
def sea(registered):
    return wavy_sea((32, 18), 4)


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_value_is_refused_by_name(sea, case):
    spoil, name = CASES[case]
    spoil(*sea)
    with pytest.raises(glint_scene.GlintInputError, match=name):
        bake.frame_inputs(sea[0], 240)


def test_a_bake_of_a_bad_value_writes_nothing_and_exits_2(sea, tmp_path):
    CASES["light energy"][0](*sea)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "bad.blend"))
    out = run_cli("bake", tmp_path / "bad.blend", "--frames", "1", "--out",
                  tmp_path / "out" / "f_####.exr")
    assert out.returncode == 2, out.stderr
    assert "Light 'Sun': power is not a finite number" in out.stderr
    ours = [li for li in out.stderr.splitlines() if not li.startswith("EGL Error")]  # Mesa's
    assert len(ours) == 1 and "Traceback" not in out.stderr, ours
    assert not (tmp_path / "out").exists() or not list((tmp_path / "out").iterdir())
