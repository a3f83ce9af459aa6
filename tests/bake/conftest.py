"""Fixtures for end-to-end bake tests: small .blend files, and the real command line."""

import os
import subprocess
import sys
from pathlib import Path

import bpy  # pinned (requirements.txt): its absence fails, it never skips
import pytest

from tests.addon.conftest import empty_file, gpu_ready, registered  # noqa: F401  (shared)

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args, timeout=300, **kwargs):
    """``python -m addon ...`` from the repository, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "addon", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, check=False,
                          env=dict(os.environ), **kwargs)


def build_blend(path, *, camera=True, ocean=True, light=True, waves=True, size=(64, 36)):
    """A small glitter scene with the named parts left out, saved to ``path``."""
    import addon
    from addon.props import GlintOcean
    from tests.addon.conftest import make_ocean_scene
    if not GlintOcean.is_registered:
        addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean_obj, sun, cam = make_ocean_scene(scene, resolution=size)
    ocean_obj.glint.spectrum.count = 12
    bpy.ops.glint.generate_waves()
    from tests.addon.test_glsl import sky_world
    scene.world = sky_world()
    scene.frame_start, scene.frame_end = 1, 4
    if not waves:
        ocean_obj.glint.waves.clear()
    if not camera:
        bpy.data.objects.remove(cam)
    if not light:
        bpy.data.objects.remove(sun)
    if not ocean:
        bpy.data.objects.remove(ocean_obj)
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return Path(path)


@pytest.fixture(scope="session")
def blend(tmp_path_factory):
    return build_blend(tmp_path_factory.mktemp("blend") / "sea.blend")
