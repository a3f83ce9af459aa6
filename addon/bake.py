"""The bake: per-frame EXRs of every visible ocean, seen by the scene camera.

One code path serves ``python -m addon bake``, ``blender -c glint bake`` and the
``glint.bake`` operator.  Each frame is independent of every other (a render
farm can split a range into chunks): its interval, light positions and camera
come from that frame alone.

Data safety: files appear only when complete (``exr.write``); a frame whose
file already holds the same parameter hash (its inputs, and a digest of the
add-on's own Python and GLSL, so that changed code never leaves a stale frame)
is skipped; a file that Glint did not write is never overwritten, ``--force``
or not.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import time
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import bpy
import numpy as np

from . import __version__, exr
from . import scene as glint_scene
from . import world as glint_world
from .core.geometry import Camera, pixel_centres, plane_hit, ray_frame
from .core.method import render as numpy_render
from .core.table import TABLE_VERSION
from .render.source import shader_dir
from .scene import GlintInputError

DEFAULT_PATTERN = "//glint/glint_####.exr"
BACKENDS = ("gpu", "numpy")
PASSES = ("glint", "env", "water", "combined", "depth")  # groups of channels (--passes)
BACKGROUND_Z = 1e10  # what Blender's own Z pass holds where nothing is hit


@dataclass
class BakeResult:
    written: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    cancelled: bool = False


FRAME_ITEM = re.compile(r"\s*(-?\d+)\s*(?:(?:-|\.\.)\s*(-?\d+)\s*(?::\s*(\d+)\s*)?)?")


def parse_frames(text: str, scene=None) -> list[int]:
    """The frames of a range expression, in order: items 'A', 'A-B' or 'A..B' (inclusive),
    each optionally ':S' for every S-th frame, joined by commas ('1-10,20,30-40:5'), the
    form Open Job Description and Deadline use.  Negative frames need the option's '=':
    ``--frames=-3--1``.  None or '' means the scene's frame range, every
    ``frame_step``-th frame from ``frame_start`` to ``frame_end``, as Blender renders it."""
    if not text:
        if scene is None:
            raise GlintInputError("no frame range given")
        if scene.frame_step < 1:
            raise GlintInputError(f"scene '{scene.name}': frame step must be at least 1")
        return list(range(scene.frame_start, scene.frame_end + 1, scene.frame_step))
    frames: list[int] = []
    seen: set[int] = set()
    for item in text.split(","):
        match = FRAME_ITEM.fullmatch(item)
        if not match:
            raise GlintInputError(f"bad frame range {text!r}: use A-B (for example 1-48), "
                                  "A, A-B:STEP, or a comma list of them")
        first = int(match.group(1))
        last = int(match.group(2)) if match.group(2) is not None else first
        step = int(match.group(3)) if match.group(3) is not None else 1
        if last < first:
            raise GlintInputError(f"bad frame range {text!r}: the last frame comes before "
                                  "the first")
        if step < 1:
            raise GlintInputError(f"bad frame range {text!r}: a step must be at least 1")
        if len(seen) + (last - first) // step > 1_000_000:
            raise GlintInputError(f"bad frame range {text!r}: more than a million frames")
        new = [f for f in range(first, last + 1, step) if f not in seen]
        seen.update(new)
        frames += new
    return frames


def output_path(pattern: str, frame: int, blend_path: str | None) -> Path:
    """Blender's output-path rules: '//' is the .blend's folder, the last run of '#' in
    the file name the padded frame; without one, the frame (4 digits) goes at the end of
    the name, before '.exr', which is added when missing.  Another extension is refused:
    Glint writes multilayer OpenEXR only."""
    if pattern.startswith("//"):
        if not blend_path:
            raise GlintInputError(f"output {pattern!r} is relative to the .blend ('//'), but "
                                  "the file has never been saved; save it or use an absolute "
                                  "path")
        pattern = str(Path(blend_path).parent / pattern[2:])
    folder, name = os.path.split(pattern)
    stem, ext = os.path.splitext(name)
    if ext and ext.lower() != ".exr" and not ext[1:].isdigit() and "#" not in ext:
        raise GlintInputError(f"output {pattern!r}: Glint writes multilayer OpenEXR (.exr), "
                              f"not {ext}")
    if ext.lower() != ".exr":
        stem, ext = name, ".exr"
    runs = list(re.finditer(r"#+", stem))
    sign = "-" if frame < 0 else ""
    if runs:
        run = runs[-1]
        stem = (stem[:run.start()] + sign + str(abs(frame)).zfill(len(run.group()))
                + stem[run.end():])
    else:
        stem += sign + str(abs(frame)).zfill(4)
    return Path(folder) / (stem + ext)


def frame_inputs(scene, frame_number: int, antialiasing=None, refine_cells=None):
    """The renderer Frames of every ocean that renders at a frame (the scene is moved
    there); ``antialiasing`` and ``refine_cells`` override every ocean's own (None: its
    own), without touching the oceans."""
    scene.frame_set(frame_number)
    view, projection, width, height = glint_scene.camera_matrices(scene)
    oceans = glint_scene.visible_oceans(scene, render=True)
    if not oceans:
        raise GlintInputError(f"scene '{scene.name}' has no Glint ocean that renders (hidden "
                              "from renders, or in a collection excluded from the view "
                              "layer?); add one with Add > Glint > Add Glint Ocean")
    env = glint_world.environment_map(scene)
    for ocean in oceans:
        if not len(ocean.glint.waves):
            raise GlintInputError(f"ocean '{ocean.name}' has no waves; generate them in its "
                                  "Glint Ocean panel or with bpy.ops.glint.generate_waves()")
    lights = glint_scene.interval_lights(oceans, scene, frame_number, render=True)
    frames = [glint_scene.frame_for(ocean, scene, view, projection, width, height, light,
                                   env=env, render=True)
              for ocean, light in zip(oceans, lights, strict=True)]
    if antialiasing is None and refine_cells is None:
        return frames
    return [replace(f, settings=glint_scene.overridden_settings(f.settings, antialiasing,
                                                                refine_cells))
            for f in frames]


def files_digest(paths) -> str:
    """sha256 of the files' names and contents, in the order given."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(Path(path).name.encode() + b"\0")
        digest.update(Path(path).read_bytes() + b"\0")
    return digest.hexdigest()


@lru_cache(maxsize=1)
def code_digest() -> str:
    """A digest of the code that draws a frame: the add-on's Python and its shaders.  The
    version number alone would keep a frame baked by older code "up to date" after an
    update that did not bump it (or after editing a development checkout)."""
    package = Path(__file__).resolve().parent
    return files_digest(sorted(package.rglob("*.py")) + sorted(shader_dir().glob("*.glsl")))


def parameter_hash(frames, backend: str, half: bool, passes=None) -> str:
    """A hash of every input that affects the image, and of the code (``code_digest``)."""
    def plain(value):
        if isinstance(value, np.ndarray):  # a World map is megabytes: its digest stands in
            return (value.tolist() if value.size <= 4096
                    else hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest())
        if hasattr(value, "__dataclass_fields__"):
            return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if isinstance(value, (np.floating, np.integer)):
            return value.item()
        return value
    payload = {"version": __version__, "code": code_digest(), "table": TABLE_VERSION,
               "backend": backend, "half": half, "frames": [plain(f) for f in frames],
               "passes": list(passes or PASSES)}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def plane_depth(cam: Camera, view) -> np.ndarray:
    """Each pixel centre's depth along the camera's axis to the ocean's plane z = 0 (its
    local frame; ``view`` maps it to the camera): Blender's Z pass.  Two unprojections a
    pixel, not the six of a full ray with its footprint."""
    px, py = pixel_centres(cam)
    near, d = ray_frame(cam, px, py)[:2]
    tau, _valid = plane_hit(near, d)
    hit = near + tau[..., None] * d
    hit = np.concatenate([hit, np.ones((*hit.shape[:-1], 1))], -1)
    return -(hit @ np.asarray(view, np.float64).T)[..., 2]


def render_frame(frames, backend: str) -> dict:
    """The composited passes of every ocean in a frame (bottom-first arrays)."""
    if backend == "gpu":
        from .render import renderer
        from .render.context import ensure_gpu
        ensure_gpu()
    total = None
    for frame in frames:
        cam = Camera(frame.view, frame.projection, frame.width, frame.height)
        if backend == "gpu":
            out = renderer.render_offscreen(frame)
        else:
            out = numpy_render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                               frame.settings, frame.frame_time, extent=frame.extent,
                               env=frame.env, water_color=frame.water_color)
        out["Z"] = np.where(out["alpha"] > 0, plane_depth(cam, frame.view), BACKGROUND_Z)
        if total is None:
            total = out
            continue
        # the water surfaces are opaque: in every pass the nearest ocean shows
        nearer = out["Z"] < total["Z"]
        for name, value in out.items():
            if name != "Z":
                mask = nearer[..., None] if value.ndim == 3 else nearer
                total[name] = np.where(mask, value, total[name])
        total["Z"] = np.minimum(total["Z"], out["Z"])
    if "env" in total:
        total["combined"] = total["glint"] + total["env"] + total["water"]
    return total


def exr_channels(passes: dict, wanted=None) -> dict:
    """R, G, B, A: the glint alone (composites made before the water passes keep working);
    env.*, water.* and combined.* beside it; only the groups ``wanted`` (``PASSES``)."""
    wanted = PASSES if wanted is None else wanted
    glint = passes["glint"]
    channels = {}
    if "glint" in wanted:
        channels.update({"R": glint[..., 0], "G": glint[..., 1], "B": glint[..., 2],
                         "A": passes["alpha"], "glint.coverage": passes["coverage"],
                         "glint.variance": passes["variance"]})
    if "depth" in wanted:
        channels["Z"] = passes["Z"]
    for name in ("env", "water", "combined"):
        if name in passes and name in wanted:
            for i, c in enumerate("RGB"):
                channels[f"{name}.{c}"] = passes[name][..., i]
    if "combined" in passes and "combined" in wanted:
        channels["combined.A"] = passes["alpha"]
    return channels


def _writer_alive(temporary: Path) -> bool:
    """Whether the process that is writing a temporary (``.NAME.PID.tmp``, ``exr.write``)
    still runs on this machine: another bake's file in flight is never removed."""
    try:
        pid = int(temporary.name.rsplit(".", 2)[-2])
    except ValueError:
        return False
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's process
    return True


def check_output(path: Path) -> None:
    """Refuse files Glint did not write and folders that cannot be written."""
    if path.exists() and not exr.is_glints(path):
        raise GlintInputError(f"{path} exists and was not written by Glint; move it away or "
                              "choose another output")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise GlintInputError(f"cannot create the output folder {path.parent}: "
                              f"{err.strerror}") from err
    if not path.parent.is_dir() or not _writable(path.parent):
        raise GlintInputError(f"cannot write to {path.parent}; choose another output")
    for stale in path.parent.glob(f".{path.name}.*.tmp"):  # left by a killed bake
        if not _writer_alive(stale):
            stale.unlink(missing_ok=True)


def _writable(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def parse_passes(text) -> tuple[str, ...]:
    """A comma list of ``PASSES`` (None or '': all of them), in ``PASSES``' order."""
    if not text:
        return PASSES
    names = {n.strip() for n in str(text).split(",") if n.strip()}
    unknown = names - set(PASSES)
    if unknown or not names:
        raise GlintInputError(f"bad passes {text!r}: choose from {', '.join(PASSES)}")
    return tuple(p for p in PASSES if p in names)


def source_name(blend_path) -> str:
    """The .blend's file name, as a header records it ('' for a file never saved)."""
    return Path(blend_path).name if blend_path else ""


def check_shot(path: Path, header, blend_path: str, scene, force: bool) -> None:
    """A Glint frame of another .blend or another scene is another shot's: kept, with a
    message naming it, unless ``force``.  The .blend is known by its file name, so that a
    farm's workers, which see the same file at other paths, agree."""
    if header is None or force:
        return
    source, shot = header.get("glint.source"), header.get("glint.scene")
    if (source is not None and source != source_name(blend_path)) or (
            shot is not None and shot != scene.name):
        where = source or "an unsaved file"
        raise GlintInputError(f"{path} is a Glint frame of another shot ({where}, scene "
                              f"'{shot}'); choose another output or give --force to "
                              "replace it")


def bake_steps(scene, frames, pattern: str = DEFAULT_PATTERN, backend: str = "gpu",
               force: bool = False, half: bool = False, report=print,
               blend_path: str | None = None, result: BakeResult | None = None,
               passes=PASSES, antialiasing=None, refine_cells=None):
    """Bake frame by frame, yielding after each one (the UI operator steps this);
    ``passes`` names the groups of channels written (``PASSES``)."""
    passes = parse_passes(",".join(passes) if not isinstance(passes, str) else passes)
    if backend not in BACKENDS:
        raise GlintInputError(f"unknown backend {backend!r}; use one of {', '.join(BACKENDS)}")
    exr.require()  # before any work: a platform without the wheel learns it at once
    if backend == "gpu":
        from .render.context import ensure_gpu
        try:
            ensure_gpu()
        except Exception as err:  # no GPU, and no Mesa either
            raise GlintInputError(f"the gpu backend is unavailable here ({err}); use "
                                  "--backend numpy") from err
    blend_path = blend_path if blend_path is not None else bpy.data.filepath
    result = result if result is not None else BakeResult()
    paths = {f: output_path(pattern, f, blend_path) for f in frames}
    for path in paths.values():
        check_output(path)
        check_shot(path, exr.read_header(path) if path.exists() else None, blend_path, scene,
                   force)
    for ocean in glint_scene.visible_oceans(scene, render=True):
        name = glint_scene.fallback_light(ocean, scene, render=True)
        if name:
            report(f"ocean '{ocean.name}' has no light of its own: it reflects '{name}', the "
                   "scene's first sun or point light that renders")
    spent = []  # seconds of each frame rendered, for the ETA
    for i, f in enumerate(frames):
        path = paths[f]
        inputs = frame_inputs(scene, f, antialiasing, refine_cells)
        digest = parameter_hash(inputs, backend, half, passes)
        header = exr.read_header(path) if path.exists() else None
        if header is not None and header.get("glint.hash") == digest and not force:
            result.skipped.append(path)
            report(f"frame {f} ({i + 1}/{len(frames)}): up to date, skipped {path}")
            yield f
            continue
        start = time.perf_counter()
        rendered_passes = render_frame(inputs, backend)
        rendered = time.perf_counter()
        attributes = {exr.MARK: __version__, "glint.frame": f, "glint.hash": digest,
                      "glint.backend": backend, "glint.t0": repr(inputs[0].t0),
                      "glint.t1": repr(inputs[0].t1), "glint.oceans": len(inputs),
                      "glint.shutter": glint_scene.shutter(
                          glint_scene.visible_oceans(scene, render=True)[0], scene)[2],
                      "glint.scene": scene.name, "glint.source": source_name(blend_path),
                      "glint.passes": ",".join(passes)}
        exr.write(path, exr_channels(rendered_passes, passes), attributes, half)
        written = time.perf_counter()
        result.written.append(path)
        spent.append(written - start)
        left = (len(frames) - i - 1) * sum(spent) / len(spent)
        report(f"frame {f} ({i + 1}/{len(frames)}): render {rendered - start:.2f} s, "
               f"write {written - rendered:.2f} s, ETA {int(left) // 60}:{int(left) % 60:02d} "
               f"-> {path}")
        yield f


def bake(scene, frames, pattern: str = DEFAULT_PATTERN, backend: str = "gpu",
         force: bool = False, half: bool = False, report=print,
         blend_path: str | None = None, passes=PASSES, antialiasing=None,
         refine_cells=None) -> BakeResult:
    """Bake ``frames`` to EXRs; ``report`` gets one line per frame."""
    result = BakeResult()
    for _ in bake_steps(scene, frames, pattern, backend, force, half, report, blend_path,
                        result, passes, antialiasing, refine_cells):
        pass
    return result
