"""The benchmark's methods, the draws each takes, and how results are written: no bpy,
so that the standalone GPU timing (``gl_timing.py``) shares them with the benchmark
(``bench.py``)."""

from __future__ import annotations

from pathlib import Path

from addon.core import Settings
from addon.render.frame import Frame, supersample_frames

RESULTS = Path(__file__).resolve().parent / "results"  # the benchmark's default output folder
GLINT = {"glint_full": Settings("FULL"), "glint_full_elliptical": Settings("FULL_ELLIPTICAL"),
         "glint_uncut": Settings("FULL_ELLIPTICAL", refine=1),
         "glint_fine": Settings("FULL_ELLIPTICAL", refine=8),
         "point": Settings("OFF"), "spatial_only": Settings("SPATIAL"),
         "temporal_only": Settings("TEMPORAL")}
OVERHEAD_METHODS = ("glint_full_elliptical", "glint_uncut", "glint_fine")


def supersampling(counts) -> list:
    """The supersampling methods ss_NxNxM, N and M in ``counts``."""
    return [f"ss_{n}x{n}x{m}" for n in counts for m in counts]


def frame_of(scene, settings, size, env=None):
    cam = scene.camera(*size)
    return Frame(scene.waves, scene.light, scene.t0, scene.t1, settings, cam.view,
                 cam.projection, *size, env=env)


def method_frames(scene, name, size, env=None):
    """The draws one frame of a method takes: one for Glint's modes, N^2 M to supersample."""
    if name in GLINT:
        return [frame_of(scene, GLINT[name], size, env)]
    n, m = (int(v) for v in name[3:].split("x")[::2])  # ss_NxNxM
    return supersample_frames(frame_of(scene, Settings("OFF"), size, env), n, m)


def write_text(path: Path, text: str) -> None:
    """Write a result file whole or not at all (a temporary file renamed over it)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)
