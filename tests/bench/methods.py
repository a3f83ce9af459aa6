"""The benchmark's methods, the draws each takes, and how results are written: no bpy,
so that the standalone GPU timing (``gl_timing.py``) shares them with the benchmark
(``bench.py``)."""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path

from addon.core import Settings
from addon.core.method import VIEWPORT_REFINE_CELLS
from addon.render.frame import Frame, jittered_frames, supersample_frames

ROOT = Path(__file__).resolve().parents[2]
RESULTS = Path(__file__).resolve().parent / "results"  # quick runs' output folder (ignored)
PUBLISHED = ROOT / "docs" / "benchmark"  # the full run's: the figures the README and docs cite
MEASURED = ("addon", "shaders")  # what a published figure measures
GLINT = {"glint_full": Settings("FULL"), "glint_full_elliptical": Settings("FULL_ELLIPTICAL"),
         "glint_uncut": Settings("FULL_ELLIPTICAL", refine=1),
         "glint_viewport": Settings("FULL_ELLIPTICAL", refine=VIEWPORT_REFINE_CELLS),
         # the ablation: the bake's method without one of its parts beyond the paper
         "glint_unsplit": Settings("FULL_ELLIPTICAL", segments=1),
         "glint_no_view_spread": Settings("FULL_ELLIPTICAL", view_spread=False),
         "glint_mean_centre": Settings("FULL_ELLIPTICAL", lobe_centre=False),
         "glint_no_coarse": Settings("FULL_ELLIPTICAL", coarse=False),
         "glint_no_rim": Settings("FULL_ELLIPTICAL", rim=False),
         "glint_narrow": Settings("FULL_ELLIPTICAL", wide=False),
         "point": Settings("OFF"), "spatial_only": Settings("SPATIAL"),
         "temporal_only": Settings("TEMPORAL")}
OVERHEAD_METHODS = ("glint_full_elliptical", "glint_uncut", "glint_viewport")


HALTON_COUNTS = tuple(2 ** i for i in range(10))  # samples a pixel, 1 .. 512
# where Glint's error is below 512 samples', the counts the series goes on to, in turn,
# until it is reached (``bench.halton_beyond``): what the speedup is, not a bound on it
HALTON_BEYOND = (1024, 2048, 4096, 8192, 16384)


def halton(counts=HALTON_COUNTS) -> list:
    """The strongest plain supersampler (``core.supersample``) at each sample count: the
    baseline, ``halton_N``."""
    return [f"halton_{n}" for n in counts]


def supersampling(counts) -> list:
    """The regular-grid supersampler ss_NxNxN (N x N offsets, N times), N in ``counts``:
    the weaker second row."""
    return [f"ss_{n}x{n}x{n}" for n in counts]


def passes_of(name) -> int:
    """The passes one frame of a method takes: a Halton supersampler's N (in runs of up
    to ``supersample.DRAW_SAMPLES`` a draw), a grid's N^2 M, one for Glint's modes."""
    if name.startswith("halton_"):
        return int(name.split("_")[1])
    if name.startswith("ss_"):
        n, m = (int(v) for v in name[3:].split("x")[::2])
        return n * n * m
    return 1


def frame_of(scene, settings, size, env=None):
    cam = scene.camera(*size)
    return Frame(scene.waves, scene.light, scene.t0, scene.t1, settings, cam.view,
                 cam.projection, *size, env=env)


def method_frames(scene, name, size, env=None):
    """The draws one frame of a method takes: one for Glint's modes, a Halton
    supersampler's N passes in runs of a draw each (``jittered_frames``), N^2 M a
    grid's."""
    if name in GLINT:
        return [frame_of(scene, GLINT[name], size, env)]
    if name.startswith("halton_"):
        return jittered_frames(frame_of(scene, Settings("OFF"), size, env), passes_of(name))
    n, m = (int(v) for v in name[3:].split("x")[::2])  # ss_NxNxM
    return supersample_frames(frame_of(scene, Settings("OFF"), size, env), n, m)


def code_digest(root: Path = ROOT) -> str:
    """SHA-256 of every source file under ``MEASURED`` (path and content, in path order,
    caches left out): what a published figure was measured on.  Computed from the files,
    so that it holds in a clone, an archive or an installed copy alike."""
    digest = hashlib.sha256()
    for folder in MEASURED:
        for path in sorted((root / folder).rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc":
                digest.update(path.relative_to(root).as_posix().encode() + b"\0")
                digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def code_state(root: Path = ROOT) -> dict:
    """The commit a run measured, whether ``MEASURED`` had changes not committed, and the
    files' digest (``code_digest``); the commit is None outside a git checkout."""
    def git(*args):
        out = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True,
                             check=False)
        return out.stdout.strip() if out.returncode == 0 else None
    commit = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--", *MEASURED)
    return {"commit": commit, "uncommitted_changes": bool(dirty) if commit else None,
            "digest": code_digest(root)}


def write_text(path: Path, text: str) -> None:
    """Write a result file whole or not at all (a temporary file renamed over it)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
