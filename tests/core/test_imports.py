"""addon/core is numpy only: no Blender module may be imported anywhere below it.  So are
the renderer's CPU side (render/frame.py) and GLSL assembly (render/source.py), which the
benchmark's standalone GPU timing runs on machines without Blender."""

import ast
import subprocess
import sys
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / "addon" / "core"
FORBIDDEN = {"bpy", "gpu", "mathutils", "gpu_extras", "bmesh", "bgl"}


def imported_roots(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]


def test_no_blender_import_in_core_sources():
    files = sorted(CORE.rglob("*.py"))
    assert files, "addon/core has no sources"
    offenders = {str(f.relative_to(CORE)): sorted(set(imported_roots(f)) & FORBIDDEN)
                 for f in files}
    assert not {k: v for k, v in offenders.items() if v}


def test_core_imports_with_blender_modules_blocked():
    code = (
        "import sys\n"
        f"for name in {sorted(FORBIDDEN)!r}: sys.modules[name] = None\n"
        "import addon.core, addon.core.method, addon.core.reference, addon.core.table\n"
        "import addon.render.frame, addon.render.source\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=CORE.parents[1],
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
