"""A platform with no bundled OpenEXR wheel: one clear line at registration and from a
bake, and the viewport still draws, World capture included."""

import subprocess
import sys
import textwrap

from tests.support.blender import ROOT

SCRIPT = textwrap.dedent("""
    import sys
    sys.modules["OpenEXR"] = None  # what a Python without the module looks like to import
    import bpy, gpu
    import numpy as np
    import addon
    from addon import cli, draw, exr, view_transform
    from tests.support.blender import make_ocean_scene
    from tests.bake.test_world import sky_texture_world
    assert not exr.available()
    addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    make_ocean_scene(scene)
    scene.world = sky_texture_world()[0]  # not one colour: captured by Cycles
    scene.glint.viewport_display = "COMBINED"
    from addon import world
    world.environment_map(scene)
    from addon.render.context import ensure_gpu
    ensure_gpu()
    view, proj, w, h = draw.glint_scene.camera_matrices(scene)
    offscreen = gpu.types.GPUOffScreen(w, h, format="RGBA32F")
    with offscreen.bind():
        fb = gpu.state.active_framebuffer_get()
        fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
        drawn = draw.draw_viewport(scene, view, proj, w, h, lut=view_transform.table(scene))
        from addon.render import renderer
        rgba = renderer.read_rgba(fb, w, h)
    offscreen.free()
    print("DRAWN", drawn, int((rgba[..., 2] > 0).sum()))
    bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
    sys.stdout.flush()
    code = cli.main(["bake", sys.argv[1], "--frames", "1", "--out", sys.argv[2]])
    print("EXIT", code)
    cli.run_and_exit(lambda: 0)  # as python -m addon leaves (the bpy 4.2 wheel's teardown)
""")


def test_without_openexr_the_viewport_draws_and_a_bake_says_why_not(tmp_path):
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "sea.blend"),
                          str(tmp_path / "f_####.exr")], cwd=ROOT, capture_output=True,
                         text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    lines = {li.split()[0]: li.split() for li in out.stdout.splitlines() if li.split()}
    warning = [li for li in out.stdout.splitlines() if li.startswith("Glint: OpenEXR")]
    assert len(warning) == 1 and "bundles it for linux-x64" in warning[0]
    _, drawn, blue = lines["DRAWN"]
    assert int(drawn) == 1 and int(blue) > 1000  # the sky captured and reflected
    assert lines["EXIT"] == ["EXIT", "2"]
    errors = [li for li in out.stderr.splitlines() if li.startswith("glint:")]
    assert len(errors) == 1 and "OpenEXR is not available" in errors[0], out.stderr
    assert "Traceback" not in out.stderr
    assert not list(tmp_path.glob("f_*"))
