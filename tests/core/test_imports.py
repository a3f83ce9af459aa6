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


ADDON = CORE.parent


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ADDON.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> set[str]:
    """The addon modules a source imports, at its top or inside a function: relative
    imports resolved, ``from . import x`` naming module x where x is one."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    known = {module_name(p) for p in ADDON.rglob("*.py")}
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                out.add(sub if sub in known else target)
        elif isinstance(node, ast.Import):
            out.update(alias.name for alias in node.names)
    return {m for m in out if m in known and m != name}


def import_graph() -> dict:
    return {module_name(p): imports_of(p) for p in ADDON.rglob("*.py")
            if "__pycache__" not in p.parts}


def cycles(graph) -> list[list[str]]:
    """Every elementary cycle's smallest form, by depth-first search from each module."""
    found = set()
    for start in graph:
        stack = [(start, [start])]
        while stack:
            node, path = stack.pop()
            for nxt in graph.get(node, ()):
                if nxt == start:
                    i = path.index(min(path))
                    found.add(tuple(path[i:] + path[:i]))
                elif nxt not in path and nxt > start:
                    stack.append((nxt, [*path, nxt]))
    return sorted(list(c) for c in found)


def test_the_addons_imports_point_one_way():
    """core <- render <- glue, and no circle anywhere, late imports inside functions
    included (a package's ``__init__`` importing its own modules is not a circle: those
    do not import it back)."""
    graph = import_graph()
    for name in list(graph):  # a module's import of its own package: only its __init__
        graph[name] = {m for m in graph[name] if not name.startswith(m + ".")}
    assert not cycles(graph)
    layers = {"addon.core": 0, "addon.render": 1}
    layer = lambda m: next((v for k, v in layers.items() if m.startswith(k)), 2)  # noqa: E731
    upward = [(a, b) for a, deps in graph.items() for b in deps if layer(b) > layer(a)]
    assert not upward


def test_the_cycle_finder_finds_a_circle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
