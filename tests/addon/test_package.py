"""The built extension installs into a clean user directory and works, as a user would."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import package  # noqa: E402


def test_zip_installs_enables_and_finds_its_shaders(tmp_path):
    zip_path = package.build(tmp_path / "dist")
    script = textwrap.dedent(f"""
        import bpy
        result = bpy.ops.extensions.package_install_files(
            filepath={str(zip_path)!r}, repo="user_default", enable_on_install=True)
        assert result == {{"FINISHED"}}, result
        assert "bl_ext.user_default.glint" in bpy.context.preferences.addons.keys()
        bpy.ops.glint.add_ocean(size=12.0)
        assert bpy.context.active_object.glint.is_ocean
        from bl_ext.user_default.glint.render import source
        print("SHADERS", source.shader_dir())
    """)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, timeout=300, cwd=tmp_path, check=False)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    line = next(li for li in out.stdout.splitlines() if li.startswith("SHADERS"))
    assert str(tmp_path / "user") in line  # the packaged copy, not the source tree's
