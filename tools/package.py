"""Build the Blender extension zip: the runtime part of addon/ at the archive's root,
shaders/ and the OpenEXR wheels that the manifest lists inside it.

Usage: python tools/package.py [OUT_DIR]   (default dist/; wheels are kept in build/wheels)

The wheels come unmodified from PyPI (``pip download --only-binary=:all:``), one per
platform of the manifest, for Blender's Python 3.11 (Blender 4.2 to 5.0); none is
committed.  The brute-force reference, the named test scenes, the demo and its
previews are development tools and stay out of the zip.
"""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WHEEL_DIR = ROOT / "build" / "wheels"
SKIP_PARTS = {"__pycache__"}
# Development only: nothing that registers, draws or bakes imports these.
DEV_ONLY = {"core/reference.py", "core/scenes.py", "demo.py", "preview.py"}
PYTHON_VERSION = "3.11"  # Blender 4.2 to 5.0
# name-version-python-abi-platform.whl (PEP 427)
WHEEL_NAME = re.compile(r"(?P<name>[^-]+)-(?P<version>[^-]+)-(?P<python>[^-]+)-"
                        r"(?P<abi>[^-]+)-(?P<platform>[^-]+)\.whl")


def manifest() -> dict:
    return tomllib.loads((ROOT / "addon" / "blender_manifest.toml").read_text())


def runtime_files() -> list[Path]:
    """addon/'s files that the zip ships, as paths relative to addon/."""
    package = ROOT / "addon"
    return [path.relative_to(package) for path in sorted(package.rglob("*"))
            if path.is_file() and not SKIP_PARTS & set(path.parts) and path.suffix != ".pyc"
            and path.relative_to(package).as_posix() not in DEV_ONLY]


def fetch_wheel(entry: str, folder: Path = WHEEL_DIR) -> Path:
    """The manifest's wheel, downloaded from PyPI unless it is already in ``folder``."""
    name = Path(entry).name
    target = folder / name
    if target.is_file():
        return target
    parts = WHEEL_NAME.fullmatch(name)
    if parts is None:
        raise SystemExit(f"package: {entry!r} in the manifest is not a wheel's file name")
    folder.mkdir(parents=True, exist_ok=True)
    command = [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps",
               "--only-binary=:all:", "--python-version", PYTHON_VERSION,
               "--implementation", "cp", "--platform", parts["platform"], "--dest",
               str(folder), f"{parts['name']}=={parts['version']}"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0 or not target.is_file():
        raise SystemExit(f"package: could not download {name} from PyPI: "
                         f"{done.stderr.strip().splitlines()[-1:] or 'no such file'}")
    return target


def zip_name(info: dict) -> str:
    """The extension zip's file name, from the manifest: id-version.zip."""
    return f"{info['id']}-{info['version']}.zip"


def build(out_dir: Path, wheel_dir: Path = WHEEL_DIR) -> Path:
    info = manifest()
    wheels = [fetch_wheel(entry, wheel_dir) for entry in info.get("wheels", ())]
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / zip_name(info)
    tmp = target.with_suffix(".zip.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        for relative in runtime_files():
            archive.write(ROOT / "addon" / relative, relative.as_posix())
        for path in sorted((ROOT / "shaders").glob("*.glsl")):
            archive.write(path, f"shaders/{path.name}")
        for entry, wheel in zip(info.get("wheels", ()), wheels, strict=True):
            archive.write(wheel, Path(entry).as_posix().removeprefix("./"))
    tmp.replace(target)
    return target


if __name__ == "__main__":
    print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "dist"))
