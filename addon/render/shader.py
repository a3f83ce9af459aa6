"""Load the GLSL twin through GPUShaderCreateInfo, compile lazily, cache, free.

The stages come from ``source.py`` (the ``*_lib.glsl`` files of ``shaders/`` in
dependency order, then ``glint_vert.glsl`` or ``glint_frag.glsl``).  The variants:
``viewport`` (what the display shows, composited under the overlays already
drawn), ``viewport_srgb`` (the same into an sRGB-encoded target, as a 3D view's
overlay buffer is) and ``data`` (the bake's passes in four colour attachments).

The waves' parameters reach the per-pixel loop through a uniform block (read
once per wave for all pixels alike: a constant-cache broadcast on a GPU, one
scalar load on llvmpipe, where the same data as texels cost a gather each and
took two thirds of point sampling's frame).  Past ``WAVE_SLOTS_MAX`` waves they
come from the waves texture instead (``WAVES_IN_TEXTURE``).
"""

from __future__ import annotations

import bpy  # noqa: F401  (with the bpy wheel, gpu exists only once bpy is imported)
import gpu

from .source import PARAMS_TYPEDEF, culls, source, stage_source, wave_slots, waves_typedef

# Compiled shaders kept: every flag combination of the default modes fits many times over.
CACHE_SIZE = 32


_CACHE: dict = {}


def get(variant: str = "viewport", flags=None, wave_count=0):
    """The compiled shader of a variant for ``wave_count`` waves, built on first use; with
    ``flags`` a variant specialised for them and the count, cached per combination (a
    culled loop's shader serves every count of its octave, ``wave_slots``); the
    ``CACHE_SIZE`` most recently used are kept."""
    slots = wave_slots(wave_count, flags)
    compiled_count = None if flags is None or culls(flags) else int(wave_count)
    key = (variant, flags, compiled_count, slots)
    if key in _CACHE:
        _CACHE[key] = _CACHE.pop(key)  # the most recently used last
    else:
        if len(_CACHE) >= CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))  # the least recently used; Blender frees it
        info = gpu.types.GPUShaderCreateInfo()
        info.typedef_source(PARAMS_TYPEDEF + waves_typedef(slots))
        info.uniform_buf(0, "GlintParams", "u_params")
        if slots:
            info.uniform_buf(1, "GlintWaves", "u_wavebuf")
        else:
            info.define("WAVES_IN_TEXTURE")
        info.sampler(0, "FLOAT_2D", "u_waves")
        info.sampler(1, "FLOAT_3D", "u_table")
        info.sampler(2, "FLOAT_2D", "u_env")
        if variant == "viewport_srgb":
            info.define("GLINT_SRGB_TARGET")
        if variant.startswith("viewport"):  # the view transform's table, and what goes over
            info.sampler(3, "FLOAT_3D", "u_lut")
            info.sampler(4, "FLOAT_2D", "u_under")
        info.vertex_in(0, "VEC2", "pos")
        info.fragment_out(0, "VEC4", "out_glint")
        if variant == "data":
            info.fragment_out(1, "VEC4", "out_data")
            info.fragment_out(2, "VEC4", "out_env")
            info.fragment_out(3, "VEC4", "out_water")
            info.define("GLINT_DATA")
        viewport = variant.startswith("viewport")
        info.vertex_source(stage_source("glint_vert.glsl", flags, wave_count, viewport))
        info.fragment_source(stage_source("glint_frag.glsl", flags, wave_count, viewport))
        _CACHE[key] = gpu.shader.create_from_info(info)
    return _CACHE[key]


def free() -> None:
    """Drop every compiled shader (Blender frees them with the last reference)."""
    _CACHE.clear()
    source.cache_clear()
