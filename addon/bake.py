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
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import bpy
import numpy as np

from . import __version__, exr
from . import scene as glint_scene
from . import world as glint_world
from .core import table as line_table
from .core.geometry import Camera, plane_depth, window_projection
from .core.method import render as numpy_render
from .core.table import TABLE_VERSION
from .render.source import shader_dir
from .scene import GlintInputError

DEFAULT_PATTERN = "//glint/glint_####.exr"
BACKENDS = ("gpu", "numpy")
PASSES = ("glint", "env", "water", "combined", "depth")  # groups of channels (--passes)
BACKGROUND_Z = 1e10  # what Blender's own Z pass holds where nothing is hit
# Each group's channels in a file, as Blender's multilayer EXR names them
# (<view layer>.<pass>.<channel>), so that the compositor's Image node shows these passes.
LAYOUT = {
    "combined": (("Combined", "RGBA", "combined"),),
    "glint": (("Glint", "RGBA", "glint"), ("GlintCoverage", "X", "coverage"),
              ("GlintVariance", "X", "variance")),
    "env": (("Env", "RGB", "env"),),
    "water": (("Water", "RGB", "water"),),
    "depth": (("Depth", "Z", "Z"),),
}


@dataclass
class BakeResult:
    written: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    cancelled: bool = False
    # per frame rendered: seconds of its inputs, render and write, the write's beside the
    # next frame's render (the benchmark's profile of a frame)
    seconds: list = field(default_factory=list)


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


def frame_inputs(scene, frame_number: int, antialiasing=None, refine_cells=None,
                 view_layer=None):
    """The renderer Frames of every ocean that renders in ``view_layer`` (default the
    scene's first) at a frame (the scene is moved there), inside the render border when
    there is one (``image_window``); ``antialiasing`` and ``refine_cells`` override every
    ocean's own (None: its own), without touching the oceans."""
    scene.frame_set(frame_number)
    oceans = glint_scene.visible_oceans(scene, view_layer, render=True)
    if not oceans:
        raise GlintInputError(no_ocean_message(scene, view_layer))
    return shown_frames(scene, frame_number, [(view_layer, oceans)], antialiasing,
                        refine_cells)[0]


def shown_frames(scene, frame_number: int, shown, antialiasing=None, refine_cells=None):
    """For each (view layer, the oceans that render in it) of ``shown``, the scene at the
    frame, their renderer Frames (``frame_inputs``).  The shutter's moves are made once
    for every layer: each ocean's light is looked up in its own layer, and an ocean shown
    in several layers moves once."""
    view, projection, width, height = glint_scene.camera_matrices(scene)
    border = glint_scene.render_border(scene, width, height)
    if border is not None:
        (x0, y0, x1, y1), _crop = border
        projection = window_projection(projection, width, height, x0, y0, x1, y1)
        width, height = x1 - x0, y1 - y0
    pairs = [(layer, ocean) for layer, oceans in shown for ocean in oceans]
    for _layer, ocean in pairs:
        if not len(ocean.glint.waves):
            raise GlintInputError(f"ocean '{ocean.name}' has no waves; generate them in its "
                                  "Glint Ocean panel or with bpy.ops.glint.generate_waves()")
    envs = [glint_world.environment_map(scene, view_layer=layer) for layer, _ in shown]
    lights = glint_scene.interval_lights([o for _, o in pairs], scene, frame_number, True,
                                         [layer for layer, _ in pairs])
    # each ocean once (by its data's address: a linked ocean may share a local one's name)
    distinct = list({ocean.as_pointer(): ocean for _, ocean in pairs}.values())
    moves = dict(zip((o.as_pointer() for o in distinct),
                     glint_scene.interval_views(distinct, scene, frame_number), strict=True))
    out, at = [], 0
    for (layer, oceans), env in zip(shown, envs, strict=True):
        frames = []
        for ocean, light in zip(oceans, lights[at:at + len(oceans)], strict=True):
            frame = glint_scene.frame_for(ocean, scene, view, projection, width, height,
                                          light, env=env, render=True, view_layer=layer)
            ends = moves[ocean.as_pointer()]  # a camera or an ocean moving in the shutter
            frame = frame if ends is None else replace(frame, view=ends[0],
                                                       view_start=ends[1])
            if antialiasing is not None or refine_cells is not None:
                frame = replace(frame, settings=glint_scene.overridden_settings(
                    frame.settings, antialiasing, refine_cells))
            frames.append(frame)
        out.append(frames)
        at += len(oceans)
    return out


def image_window(scene):
    """(width, height, window) of the image a bake writes: the render size and the border
    ((x0, y0, x1, y1) where the rendered pixels go), or the border's size and None when
    the image is cropped to it, as Cycles writes it."""
    _view, _projection, width, height = glint_scene.camera_matrices(scene)
    border = glint_scene.render_border(scene, width, height)
    if border is None:
        return width, height, None
    (x0, y0, x1, y1), crop = border
    return (x1 - x0, y1 - y0, None) if crop else (width, height, (x0, y0, x1, y1))


def placed(passes: dict, width: int, height: int, window) -> dict:
    """The passes of a render border inside a full frame: transparent black around it, and
    the background depth (Cycles leaves the pixels outside its border empty)."""
    if window is None:
        return passes
    x0, y0, x1, y1 = window
    full = {}
    for name, value in passes.items():
        canvas = np.full((height, width, *value.shape[2:]),
                         BACKGROUND_Z if name == "Z" else 0.0, value.dtype)
        canvas[y0:y1, x0:x1] = value
        full[name] = canvas
    return full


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


def layer_inputs(scene, frame_number: int, layers, antialiasing=None, refine_cells=None
                 ) -> dict:
    """Each view layer's renderer Frames at a frame (``frame_inputs``), by name in
    ``layers``' order; None for a layer that shows no ocean that renders there, whose
    passes are then empty (``empty_passes``), as Blender renders a layer that shows
    nothing.  A frame where no layer shows one is an error: a bake of nothing."""
    scene.frame_set(frame_number)
    oceans = {layer.name: glint_scene.visible_oceans(scene, layer, render=True)
              for layer in layers}
    shown = [(layer, oceans[layer.name]) for layer in layers if oceans[layer.name]]
    if not shown:
        raise GlintInputError(no_ocean_message(scene, layers[0] if len(layers) == 1 else None))
    frames = dict(zip((layer.name for layer, _ in shown),
                      shown_frames(scene, frame_number, shown, antialiasing, refine_cells),
                      strict=True))
    return {layer.name: frames.get(layer.name) for layer in layers}


def empty_passes(like: dict) -> dict:
    """The passes of a view layer without an ocean, shaped as ``like``: transparent black,
    at the background depth."""
    return {name: np.full_like(value, BACKGROUND_Z if name == "Z" else 0.0)
            for name, value in like.items()}


def no_ocean_message(scene, view_layer=None) -> str:
    """What a bake of nothing says: the view layer's name where the scene has several."""
    where = (f"view layer '{view_layer.name}' of scene" if view_layer is not None
             and len(scene.view_layers) > 1 else "scene")
    return (f"{where} '{scene.name}' has no Glint ocean that renders (hidden from renders, "
            "or in a collection excluded from the view layer?); add one with Add > Glint > "
            "Add Glint Ocean")


def parameter_hash(frames, backend: str, half: bool, passes=None, codec="ZIP",
                   window=None) -> str:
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
               "passes": list(passes or PASSES), "codec": codec,
               "window": list(window) if window else None}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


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
            start = (None if frame.view_start is None else
                     Camera(frame.view_start, frame.projection, frame.width, frame.height))
            out = numpy_render(frame.waves, cam, frame.light, frame.t0, frame.t1,
                               frame.settings, frame.frame_time, extent=frame.extent,
                               env=frame.env, water_color=frame.water_color,
                               camera_start=start)
        out["Z"] = np.where(out["alpha"] > 0, plane_depth(cam), BACKGROUND_Z)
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
    total["combined"] = (total["glint"] + total["env"] + total["water"] if "env" in total
                         else total["glint"])
    return total


def exr_channels(passes: dict, wanted=None, layer: str = "ViewLayer") -> dict:
    """The channels of the groups ``wanted`` (``PASSES``), named as Blender names a
    multilayer file's (``LAYOUT``) under the view layer's name: Combined is everything
    Glint draws (the glint, the World reflected and the water) with the ocean's coverage
    as alpha, as Blender's Combined is its whole render."""
    wanted = PASSES if wanted is None else wanted
    channels = {}
    for group in PASSES:
        if group not in wanted:
            continue
        for name, letters, source in LAYOUT[group]:
            if source not in passes:
                continue  # no World: no env and water passes
            value = passes[source]
            for i, letter in enumerate(letters):
                channels[f"{layer}.{name}.{letter}"] = (
                    passes["alpha"] if letter == "A" else value[..., i] if value.ndim == 3
                    else value)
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
    """Whether a file can be made in the folder: tried, for permission bits say nothing of
    /proc, a read-only mount or another user's quota."""
    import tempfile
    try:
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".glint-probe-")
    except OSError:
        return False
    os.close(fd)
    os.unlink(probe)
    return True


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


def start_up(scene, backend: str, report, layers=None) -> None:
    """The first seconds, each said before it is done: the GPU backend, the World's
    capture (once per World) and the line-integral table (computed once per machine)."""
    if backend == "gpu":
        from .render.context import ensure_gpu
        report("start-up: the GPU backend")
        try:
            name = ensure_gpu()
        except Exception as err:  # no GPU, and no Mesa either
            raise GlintInputError(f"the gpu backend is unavailable here ({err}); use "
                                  "--backend numpy") from err
        report(f"start-up: rendering on {name}")
    layer = layers[0] if layers else None
    if scene.world is not None and not glint_world.is_cached(scene, view_layer=layer):
        size = int(scene.glint.environment_resolution)
        report(f"start-up: capturing the World '{scene.world.name}' for its reflection "
               f"({2 * size} x {size}, once per World)")
    shape = line_table.DEFAULT_SHAPE
    if not line_table.is_cached(shape):
        report("start-up: computing the line-integral table (once on this machine, then "
               f"kept in {line_table.cache_dir()})")
    line_table.load_table(shape)


class Writer:
    """Each frame's EXR written on a thread while the next frame renders: one file at a
    time, so one frame's channels wait in memory at most.  ``finish`` waits for the file in
    flight and raises its error, if any."""

    def __init__(self):
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="glint-exr")
        self._pending = None

    def submit(self, done, *args) -> None:
        """Write ``exr.write(*args)`` after the file in flight; ``done(seconds)`` is called
        from ``finish`` (on bpy's thread) once it is complete."""
        self.finish()

        def timed():
            start = time.perf_counter()
            exr.write(*args)
            return time.perf_counter() - start
        self._pending = (self._pool.submit(timed), done)

    def finish(self) -> None:
        if self._pending is not None:
            future, done = self._pending
            self._pending = None
            done(future.result())

    def close(self) -> None:
        """Wait for the file in flight (a cancelled bake keeps its finished frames) and
        stop the thread; an error of that write is raised unless one is already on its
        way."""
        try:
            self.finish()
        finally:
            self._pool.shutdown(wait=True)


def bake_steps(scene, frames, pattern: str = DEFAULT_PATTERN, backend: str = "gpu",
               force: bool = False, half: bool = False, report=print,
               blend_path: str | None = None, result: BakeResult | None = None,
               passes=PASSES, antialiasing=None, refine_cells=None, codec: str = "ZIP",
               view_layer=None):
    """Bake frame by frame, yielding after each one is rendered (the UI operator steps
    this); its file is written while the next one renders (``Writer``).  ``passes`` names
    the groups of channels written (``PASSES``), ``codec`` the EXR compression
    (``exr.CODECS``).  Each file holds every view layer that renders and shows an ocean,
    under its name, as Blender's multilayer EXR does (``glint_scene.render_layers``:
    ``view_layer`` is the window's, for Render Single Layer; None from the command
    line)."""
    passes = parse_passes(",".join(passes) if not isinstance(passes, str) else passes)
    if backend not in BACKENDS:
        raise GlintInputError(f"unknown backend {backend!r}; use one of {', '.join(BACKENDS)}")
    if codec not in exr.CODECS:
        raise GlintInputError(f"unknown EXR codec {codec!r}; use one of "
                              f"{', '.join(exr.CODECS)}")
    exr.require()  # before any work: a platform without the wheel learns it at once
    blend_path = blend_path if blend_path is not None else bpy.data.filepath
    result = result if result is not None else BakeResult()
    paths = {f: output_path(pattern, f, blend_path) for f in frames}
    headers = {}
    for f, path in paths.items():
        check_output(path)
        headers[f] = exr.read_header(path) if path.exists() else None
        check_shot(path, headers[f], blend_path, scene, force)
    layers = glint_scene.render_layers(scene, view_layer)
    oceans, said = [], set()
    for layer in layers:
        for ocean in glint_scene.visible_oceans(scene, layer, render=True):
            name = glint_scene.fallback_light(ocean, scene, layer, render=True)
            line = name and (f"ocean '{ocean.name}' has no light of its own: it reflects "
                             f"'{name}', the scene's first sun or point light that renders"
                             + (f" in view layer '{layer.name}'" if len(layers) > 1 else ""))
            if line and line not in said:
                said.add(line)
                report(line)
            oceans += [ocean] if ocean not in oceans else []
    shutter_source = glint_scene.shutter(oceans[0], scene)[2] if oceans else ""
    start_up(scene, backend, report, layers)
    empty = set()  # the layers said to show no ocean
    writer = Writer()
    began = time.perf_counter()
    try:
        for i, f in enumerate(frames):
            path = paths[f]
            start = time.perf_counter()
            inputs = layer_inputs(scene, f, layers, antialiasing, refine_cells)
            for name in sorted(set(n for n, v in inputs.items() if v is None) - empty):
                empty.add(name)
                report(f"frame {f}: view layer '{name}' shows no Glint ocean that renders; "
                       "its passes are empty")
            width, height, window = image_window(scene)
            digest = parameter_hash(list(inputs.items()), backend, half, passes, codec, window)
            header = headers[f]
            if header is not None and header.get("glint.hash") == digest and not force:
                result.skipped.append(path)
                report(f"frame {f} ({i + 1}/{len(frames)}): up to date, skipped {path}")
                yield f
                continue
            prepared = time.perf_counter()
            drawn = {name: placed(render_frame(shown, backend), width, height, window)
                     for name, shown in inputs.items() if shown is not None}
            channels = {}
            for name in inputs:
                channels.update(exr_channels(drawn.get(name) or empty_passes(
                    next(iter(drawn.values()))), passes, name))
            rendered = time.perf_counter()
            first = next(shown for shown in inputs.values() if shown is not None)[0]
            attributes = {exr.MARK: __version__, "glint.frame": f, "glint.hash": digest,
                          "glint.backend": backend, "glint.t0": repr(first.t0),
                          "glint.t1": repr(first.t1),
                          "glint.oceans": max(len(v or ()) for v in inputs.values()),
                          "glint.view_layers": ",".join(inputs),
                          "glint.shutter": shutter_source, "glint.scene": scene.name,
                          "glint.source": source_name(blend_path),
                          "glint.passes": ",".join(passes), "glint.codec": codec}

            def done(write_seconds, f=f, i=i, path=path, render_seconds=rendered - prepared,
                     input_seconds=prepared - start):
                result.written.append(path)
                result.seconds.append({"inputs": input_seconds, "render": render_seconds,
                                       "write": write_seconds})
                finished = i + 1
                left = (len(frames) - finished) * (time.perf_counter() - began) / finished
                report(f"frame {f} ({finished}/{len(frames)}): render {render_seconds:.2f} s, "
                       f"write {write_seconds:.2f} s, ETA {int(left) // 60}:"
                       f"{int(left) % 60:02d} -> {path}")
            writer.submit(done, path, channels, attributes, half, codec)
            yield f
    finally:
        writer.close()


def bake(scene, frames, pattern: str = DEFAULT_PATTERN, backend: str = "gpu",
         force: bool = False, half: bool = False, report=print,
         blend_path: str | None = None, passes=PASSES, antialiasing=None,
         refine_cells=None, codec: str = "ZIP", view_layer=None) -> BakeResult:
    """Bake ``frames`` to EXRs; ``report`` gets the start-up's lines and one per frame
    (``bake_steps``)."""
    result = BakeResult()
    for _ in bake_steps(scene, frames, pattern, backend, force, half, report, blend_path,
                        result, passes, antialiasing, refine_cells, codec, view_layer):
        pass
    return result
