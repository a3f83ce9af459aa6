"""Build the Blender extension zip: addon/ at the root of the archive, shaders/ inside it.

Usage: python tools/package.py [OUT_DIR]   (default dist/)
"""

from __future__ import annotations

import sys
import tomllib
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SKIP_PARTS = {"__pycache__"}


def build(out_dir: Path) -> Path:
    manifest = tomllib.loads((ROOT / "addon" / "blender_manifest.toml").read_text())
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{manifest['id']}-{manifest['version']}.zip"
    tmp = target.with_suffix(".zip.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
        for path in sorted((ROOT / "addon").rglob("*")):
            if path.is_file() and not SKIP_PARTS & set(path.parts) and path.suffix != ".pyc":
                archive.write(path, path.relative_to(ROOT / "addon"))
        for path in sorted((ROOT / "shaders").glob("*.glsl")):
            archive.write(path, Path("shaders") / path.name)
    tmp.replace(target)
    return target


if __name__ == "__main__":
    print(build(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "dist"))
