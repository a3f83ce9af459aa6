"""One renderer for the viewport, the offscreen bake and the tests.

Callers pass the view and projection matrices explicitly, in the ocean
object's local frame: the viewport takes them from ``region_data``, the bake
and the tests from the scene camera.  Everything else (the sea, the light, the
shutter interval, the settings) is the same core objects the numpy twin takes.
What a draw needs is computed on the CPU by ``frame.py`` (pure numpy); this
module binds it through Blender's ``gpu`` module and keeps the GPU resources.
"""

from __future__ import annotations

import atexit
from contextlib import contextmanager

import bpy  # noqa: F401  (with the bpy wheel, gpu exists only once bpy is imported)
import gpu
import numpy as np
from gpu_extras.batch import batch_for_shader

from ..core.table import load_table
from . import shader
from .frame import (  # noqa: F401  (the rest re-exported: renderer.Frame and so on)
    BLACK,
    DEVICE,
    FLAGS,
    FULL_SCREEN,
    GRID,
    SWITCHES,
    Frame,
    block_counts,
    covers_screen,
    frame_key,
    grid_cell,
    in_view,
    jitter_projection,
    jittered_frames,
    masks_branches,
    padded_atlas,
    samples_of,
    supersample_frames,
    surface_vertices,
    uniforms,
)


def remember(cache: dict, key, make, size=8):
    """``cache[key]``, made on a miss; the oldest of ``size`` entries makes way."""
    if key not in cache:
        if len(cache) >= size:
            cache.pop(next(iter(cache)))
        cache[key] = make()
    return cache[key]


@contextmanager
def switched(**changes):
    """``SWITCHES`` changed for the duration of a ``with`` block, then restored."""
    saved = dict(SWITCHES)
    SWITCHES.update(changes)
    try:
        yield
    finally:
        SWITCHES.clear()
        SWITCHES.update(saved)


def pass_framebuffer(width, height):
    """(framebuffer, its four RGBA32F textures) of the data variant's passes.  A
    GPUFrameBuffer does not own its textures: keep them referenced while it is used."""
    targets = [gpu.types.GPUTexture((width, height), format="RGBA32F") for _ in range(4)]
    return gpu.types.GPUFrameBuffer(color_slots=tuple(targets)), targets


class Resources:
    """GPU textures created lazily, reused while their inputs are unchanged, and freed."""

    def __init__(self):
        self._table = None
        self._table_shape = None
        self._waves = None
        self._waves_key = None
        self._batch = None
        self._batch_key = None
        self._env = None
        self._env_key = None
        self._lut = None
        self._lut_key = None
        self._ubos: dict = {}

    def uniform_block(self, params: np.ndarray):
        """The uniform block of these parameters, uploaded once and kept while recent (one
        block per distinct frame: a block is never rewritten under a queued draw)."""
        def make():
            return gpu.types.GPUUniformBuf(gpu.types.Buffer("FLOAT", params.size, params))
        if not SWITCHES["reuse_uniforms"]:
            return make()
        return remember(self._ubos, params.tobytes(), make)

    def env(self, env_map):
        """The environment atlas, re-uploaded only when the map changes (a black texel
        stands in when there is none: the sampler must be bound)."""
        env_map = env_map if env_map is not None else BLACK
        if self._env is None or self._env_key is not env_map.atlas:
            atlas = padded_atlas(env_map)
            data = gpu.types.Buffer("FLOAT", atlas.size, atlas.ravel())
            self._env = gpu.types.GPUTexture((atlas.shape[1], atlas.shape[0]),
                                             format="RGBA32F", data=data)
            self._env_key = env_map.atlas
        return self._env

    def lut(self, values):
        """The view transform's table ((n, n, n, 3), ``core.display``) as a 3-D texture,
        uploaded again only when the table changes."""
        if self._lut is None or self._lut_key is not values:
            size = values.shape[0]
            rgba = np.concatenate([values, np.ones((*values.shape[:3], 1))], -1)
            rgba = np.ascontiguousarray(rgba, np.float32).ravel()
            self._lut = gpu.types.GPUTexture((size, size, size), format="RGBA32F",
                                             data=gpu.types.Buffer("FLOAT", rgba.size, rgba))
            self._lut_key = values
        return self._lut

    def table(self, shape):
        if self._table is None or self._table_shape != tuple(shape):
            values = load_table(shape).values  # (N_s, N_h, N_u)
            n_s, n_h, n_u = values.shape
            data = gpu.types.Buffer("FLOAT", values.size, values.ravel())
            self._table = gpu.types.GPUTexture((n_u, n_h, n_s), format="R32F", data=data)
            self._table_shape = tuple(shape)
        return self._table

    def waves(self, packed: np.ndarray):
        key = packed.tobytes()
        if self._waves is None or key != self._waves_key:
            width = packed.shape[1]
            data = gpu.types.Buffer("FLOAT", packed.size, packed.ravel())
            self._waves = gpu.types.GPUTexture((width, packed.shape[0]), format="RGBA32F",
                                               data=data)
            self._waves_key = key
        return self._waves

    def batch(self, sh, variant, vertices: np.ndarray):
        """The surface's batch, rebuilt only when its vertices change."""
        key = (variant, vertices.shape, vertices.tobytes())
        if key != self._batch_key:
            kind = "TRI_STRIP" if len(vertices) == 4 else "TRIS"
            self._batch = batch_for_shader(sh, kind, {"pos": vertices})
            self._batch_key = key
        return self._batch

    @property
    def table_bytes(self) -> int:
        return 0 if self._table_shape is None else 4 * int(np.prod(self._table_shape))

    @property
    def env_bytes(self) -> int:
        return 0 if self._env is None else 16 * self._env.width * self._env.height

    def free(self):
        self._table = self._waves = self._batch = self._env = self._lut = None
        self._table_shape = self._waves_key = self._batch_key = self._env_key = None
        self._lut_key = None
        self._ubos = {}


RESOURCES = Resources()


@atexit.register
def release():
    """Free GPU objects while the GPU context still exists: left to the interpreter's
    final garbage collection, they would be destroyed after it (a crash at exit)."""
    RESOURCES.free()
    shader.free()
    _UNIFORMS.clear()


_UNIFORMS: dict = {}  # frame_key -> uniforms(), the few most recent


def know_device():
    """Set ``DEVICE`` from the GPU backend's renderer, once (it cannot change while
    Blender runs)."""
    if DEVICE["masks_branches"] is None:
        DEVICE["masks_branches"] = masks_branches(gpu.platform.renderer_get())


def cached_uniforms(frame: Frame):
    """``uniforms``, computed once per distinct frame (a still viewport redraws the same)."""
    if not SWITCHES["reuse_uniforms"]:
        return uniforms(frame)
    return remember(_UNIFORMS, frame_key(frame), lambda: uniforms(frame))


def copy_under(framebuffer, width, height):
    """What the bound framebuffer holds now (a 3D view's overlays), as a texture that
    the viewport variant composites the water under."""
    buf = framebuffer.read_color(0, 0, width, height, 4, 0, "FLOAT")
    buf.dimensions = width * height * 4
    return gpu.types.GPUTexture((width, height), format="RGBA16F", data=buf)


def draw(frame: Frame, variant="viewport", resources=RESOURCES, lut=None, under=None):
    """Issue the draw into the bound framebuffer (the viewport's, or an offscreen's).
    Nothing is drawn (or computed) for an ocean outside the view: its pixels keep the
    cleared target's zeros, which is what drawing it would leave there.  The viewport
    variant takes the view transform's table (``lut``) and the bound framebuffer
    (``under``), whose content it copies (``copy_under``) only once it draws."""
    if SWITCHES["skip_unseen"] and not in_view(frame):
        return
    know_device()
    params, packed, block, quad = cached_uniforms(frame)
    wave_count, flags = block_counts(params)
    if (variant.startswith("viewport") and frame.env is None and flags & FLAGS["no_glint"]
            and SWITCHES["skip_hidden"]):
        return  # the glint alone, and there is none
    specialized = SWITCHES["specialize"]
    sh = shader.get(variant, flags if specialized else None, wave_count)
    batch = resources.batch(sh, variant, FULL_SCREEN if covers_screen(frame, variant) else quad)
    # held until the draws are issued: a bound block does not keep its buffer alive
    ubo = resources.uniform_block(params)
    wave_ubo = None if block is None else resources.uniform_block(block)
    sh.bind()
    sh.uniform_block("u_params", ubo)
    if wave_ubo is not None:
        sh.uniform_block("u_wavebuf", wave_ubo)
    sh.uniform_sampler("u_waves", resources.waves(packed))
    sh.uniform_sampler("u_table", resources.table(frame.settings.table_shape))
    sh.uniform_sampler("u_env", resources.env(frame.env))
    if variant.startswith("viewport"):
        # held until the draws are issued, as the blocks are
        under_copy = copy_under(under, int(frame.width), int(frame.height))
        sh.uniform_sampler("u_lut", resources.lut(lut))
        sh.uniform_sampler("u_under", under_copy)
    if variant.startswith("viewport") and grid_cell(frame) > 0.0:
        # A displaced grid can fold over itself on screen; additive blending
        # would count each layer.  A depth-only pass keeps the nearest layer.
        gpu.state.color_mask_set(False, False, False, False)
        gpu.state.depth_mask_set(True)
        batch.draw(sh)
        gpu.state.color_mask_set(True, True, True, True)
        gpu.state.depth_mask_set(False)
    batch.draw(sh)


def read_rgba(framebuffer, width, height, slot=0) -> np.ndarray:
    """(height, width, 4) float32 of a colour attachment, row 0 at the bottom."""
    buf = framebuffer.read_color(0, 0, width, height, 4, slot, "FLOAT")
    buf.dimensions = width * height * 4  # a flat view exports correct strides
    return np.array(buf, dtype=np.float32).reshape(height, width, 4)


def render_offscreen(frame: Frame, resources=RESOURCES) -> dict:
    """Render the data variant into float textures; the passes as numpy arrays."""
    return render_accumulated([frame], resources)


def draw_summed(frames, resources=RESOURCES) -> None:
    """Draws ``frames``' data passes into the bound framebuffer, adding up: a list of
    several is summed (ONE, ONE: "ADDITIVE_PREMULT"; "ADDITIVE" would weigh each colour
    by its alpha and keep the framebuffer's), one is drawn as it is.  The blend is
    "NONE" again afterwards."""
    gpu.state.blend_set("ADDITIVE_PREMULT" if len(frames) > 1 else "NONE")
    try:
        for frame in frames:
            draw(frame, "data", resources)
    finally:
        gpu.state.blend_set("NONE")


def render_accumulated(frames, resources=RESOURCES) -> dict:
    """The mean of several frames' passes, summed on the GPU and read back once.

    All frames share a size; supersampling passes them with jittered
    projections and frame times (``supersample_frames``), or as draws that each sum a
    run of the Halton supersampler's passes (``jittered_frames``): the mean is over
    every draw's samples (``samples_of``).
    """
    w, h = int(frames[0].width), int(frames[0].height)
    samples = sum(samples_of(frame) for frame in frames)
    fb, _targets = pass_framebuffer(w, h)
    with fb.bind():
        fb.clear(color=(0.0, 0.0, 0.0, 0.0))
        gpu.state.depth_test_set("NONE")
        draw_summed(frames, resources)
        glint, data = (read_rgba(fb, w, h, slot) / samples for slot in (0, 1))
        passes = {"glint": glint[..., :3].astype(np.float64),
                  "alpha": glint[..., 3].astype(np.float64),
                  "coverage": data[..., 0].astype(np.float64),
                  "variance": data[..., 1].astype(np.float64),
                  "fresnel": data[..., 2].astype(np.float64)}
        if frames[0].env is not None:
            for slot, name in ((2, "env"), (3, "water")):
                passes[name] = (read_rgba(fb, w, h, slot)[..., :3] / samples).astype(
                    np.float64)
            passes["combined"] = passes["glint"] + passes["env"] + passes["water"]
    return passes

