"""The built extension: what the zip holds, and that it installs into a clean user folder
and bakes there with OpenEXR importable only from its own bundled wheel, as in a stock
Blender, whose Python has no OpenEXR."""

import os
import re
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

from addon import MIN_BLENDER, __version__

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))

import package  # noqa: E402

# The wheel platform tag of each Blender platform the manifest may name.
PLATFORM_TAGS = {"linux-x64": r"manylinux_\d+_\d+_x86_64", "macos-arm64": r"macosx_\d+_\d+_arm64",
                 "macos-x64": r"macosx_\d+_\d+_x86_64", "windows-x64": r"win_amd64"}


@pytest.fixture(scope="module")
def zip_path(tmp_path_factory):
    return package.build(tmp_path_factory.mktemp("dist"))


def manifest():
    return package.manifest()


def test_manifest_wheels_cover_its_platforms_at_the_pinned_openexr():
    info = manifest()
    pin = re.search(r"^OpenEXR==(\S+)$", (ROOT / "requirements.txt").read_text(), re.M)[1]
    tags = []
    for entry in info["wheels"]:
        parts = package.WHEEL_NAME.fullmatch(Path(entry).name)
        assert entry.startswith("./wheels/") and parts is not None, entry
        assert (parts["name"].lower(), parts["version"]) == ("openexr", pin)
        assert parts["python"] == "cp311"  # Blender 4.2 to 5.0 run Python 3.11
        tags.append(parts["platform"])
    assert sorted(info["platforms"]) == sorted(PLATFORM_TAGS)
    for platform in info["platforms"]:
        assert sum(bool(re.fullmatch(PLATFORM_TAGS[platform], t)) for t in tags) == 1, platform


def test_version_and_minimum_blender_have_one_value_everywhere():
    info = manifest()
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert info["version"] == __version__ == pyproject["project"]["version"]
    assert tuple(int(p) for p in info["blender_version_min"].split(".")) == MIN_BLENDER
    # the README's install steps name the zip make package builds and the oldest Blender
    readme = (ROOT / "README.md").read_text()
    zips = set(re.findall(r"\b[\w-]+-\d[\w.]*\.zip\b", readme))
    assert zips == {package.zip_name(info)}, zips
    oldest = ".".join(info["blender_version_min"].split(".")[:2])
    assert set(re.findall(r"Blender (\d+\.\d+) or newer", readme)) == {oldest}


def test_zip_ships_runtime_code_shaders_and_wheels_only(zip_path):
    names = set(zipfile.ZipFile(zip_path).namelist())
    assert "blender_manifest.toml" in names and "__init__.py" in names
    for dev in package.DEV_ONLY:
        assert dev not in names
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)
    assert {f"shaders/{p.name}" for p in (ROOT / "shaders").glob("*.glsl")} <= names
    assert {e.removeprefix("./") for e in manifest()["wheels"]} <= names
    assert {n for n in names if n.endswith(".py")} == {
        p.as_posix() for p in package.runtime_files() if p.suffix == ".py"}


# Run first in the Blender process: OpenEXR (and its Imath) may be imported only from
# below the fresh user folder, where Blender unpacks an extension's wheels.
BLOCK_OUTSIDE = """
import importlib.abc, importlib.machinery, importlib.util, sys
class OnlyFrom(importlib.abc.MetaPathFinder):
    def __init__(self, root):
        self.root = root
    def find_spec(self, name, path=None, target=None):
        if name not in ("OpenEXR", "Imath"):
            return None
        inside = [p for p in sys.path if p.startswith(self.root)]
        spec = importlib.machinery.PathFinder.find_spec(name, inside)
        if spec is not None:
            return spec
        class Refuse(importlib.abc.Loader):
            def create_module(self, spec):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            def exec_module(self, module):
                pass
        return importlib.util.spec_from_loader(name, Refuse())
sys.meta_path.insert(0, OnlyFrom(USER))
"""


def test_zip_installs_registers_and_bakes_with_only_its_own_openexr(zip_path, tmp_path):
    user = tmp_path / "user"
    script = f"USER = {str(user)!r}\n" + BLOCK_OUTSIDE + textwrap.dedent(f"""
        try:
            import OpenEXR
        except ImportError:
            print("BLOCKED before install")
        import bpy
        result = bpy.ops.extensions.package_install_files(
            filepath={str(zip_path)!r}, repo="user_default", enable_on_install=True)
        assert result == {{"FINISHED"}}, result
        assert "bl_ext.user_default.glint" in bpy.context.preferences.addons.keys()
        import OpenEXR
        print("OPENEXR", OpenEXR.__file__)
        from bl_ext.user_default.glint.render import source
        print("SHADERS", source.shader_dir())
        scene = bpy.context.scene
        for obj in list(scene.objects):
            bpy.data.objects.remove(obj)
        bpy.ops.glint.add_ocean(size=400.0)
        ocean = bpy.context.active_object
        assert ocean.glint.is_ocean and len(ocean.glint.waves) == 32
        sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
        sun.rotation_euler = (0.0, 1.466, 0.0)  # 6 degrees above +X
        scene.collection.objects.link(sun)
        cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
        cam.location = (0.0, 0.0, 8.0)
        cam.rotation_euler = (1.471, 0.0, -1.5708)
        scene.collection.objects.link(cam)
        scene.camera = cam
        scene.render.resolution_x, scene.render.resolution_y = 64, 36
        scene.render.resolution_percentage = 100
        out = {str(tmp_path / "frames" / "f_####.exr")!r}
        assert bpy.ops.glint.bake(frames="1", filepath=out) == {{"FINISHED"}}
        with OpenEXR.File(out.replace("####", "0001"), separate_channels=True) as exr:
            channels = exr.channels()
            print("LIT", int((channels["ViewLayer.GlintCoverage.X"].pixels > 0).sum()),
                  "SEA", int((channels["ViewLayer.Combined.A"].pixels > 0).sum()))
    """)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(user))
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, timeout=300, cwd=tmp_path, check=False)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    lines = {li.split()[0]: li for li in out.stdout.splitlines() if li.split()}
    assert "BLOCKED" in lines  # the block works: the venv's OpenEXR is out of reach
    assert str(user) in lines["OPENEXR"]  # the bundled wheel, as Blender unpacked it
    assert str(user) in lines["SHADERS"]  # the packaged copy, not the source tree's
    _, lit, _, sea = lines["LIT"].split()
    print(lines["LIT"])
    assert int(lit) >= 20 and int(sea) >= 64 * 36 // 3
