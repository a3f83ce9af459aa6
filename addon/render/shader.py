"""Load the GLSL twin through GPUShaderCreateInfo, compile lazily, cache, free.

The stages are assembled from ``shaders/``: the ``*_lib.glsl`` files in
dependency order, then ``glint_vert.glsl`` or ``glint_frag.glsl``.  Two variants
exist: ``viewport`` (one premultiplied output for additive blending) and
``data`` (the bake's passes in four colour attachments).

The waves' parameters reach the per-pixel loop through a uniform block (read
once per wave for all pixels alike: a constant-cache broadcast on a GPU, one
scalar load on llvmpipe, where the same data as texels cost a gather each and
took two thirds of point sampling's frame).  Past ``WAVE_SLOTS_MAX`` waves they
come from the waves texture instead (``WAVES_IN_TEXTURE``).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import bpy  # noqa: F401  (with the bpy wheel, gpu exists only once bpy is imported)
import gpu

LIBS = ("waves_lib.glsl", "rdf_lib.glsl", "arc_lib.glsl", "table_lib.glsl", "env_lib.glsl",
        "method_lib.glsl")
# The per-draw parameters travel in one std140 uniform block (288 bytes, past
# the 128 bytes of push constants every backend guarantees).  The macros keep
# the GLSL's names for them.
PARAMS_FIELDS = (("mat4", "inv_vp"), ("mat4", "mvp"), ("vec4", "size_count"), ("vec4", "times"),
                 ("vec4", "light_a"), ("vec4", "light_b"), ("vec4", "band"), ("vec4", "radiance"),
                 ("vec4", "grid"), ("vec4", "env_info"), ("vec4", "water"), ("vec4", "sky"))
PARAMS_TYPEDEF = "struct GlintParams {\n" + "".join(
    f"  {kind} {name};\n" for kind, name in PARAMS_FIELDS) + "};\n"
PARAMS_MACROS = """
#define u_inv_vp u_params.inv_vp
#define u_mvp u_params.mvp
#define u_size u_params.size_count.xy
#define u_times u_params.times
#define u_light_a u_params.light_a
#define u_light_b u_params.light_b
#define u_band u_params.band
#define u_radiance u_params.radiance
#define u_grid u_params.grid
#define u_env_info u_params.env_info
#define u_water u_params.water
#define u_sky u_params.sky
"""
GENERIC = """
#define GLINT_GENERIC
#define u_wave_count int(u_params.size_count.z)
#define u_flags int(u_params.size_count.w)
"""


# The shader's feature bits (method_lib.glsl's FLAG_*), set per frame by the renderer.
FLAGS = {"classify": 1, "temporal": 2, "elliptical": 4, "footprint": 8, "fresnel": 16,
         "light_moves": 32, "env": 64, "combined": 128, "cull": 256, "static": 512,
         "early_out": 1024, "no_glint": 2048, "sun": 4096, "refine": 8192}

# Two vec4 a wave: 512 waves fill the 16 KiB block size every OpenGL guarantees.
WAVE_SLOTS_MAX = 512


# Compiled shaders kept: every flag combination of the default modes fits many times over.
CACHE_SIZE = 32


def culls(flags) -> bool:
    """Whether a specialised shader's wave loop leaves early per pixel (classify and cull):
    its count then comes from the uniform block (``specialization``)."""
    return bool(flags & FLAGS["classify"] and flags & FLAGS["cull"])


def wave_slots(wave_count: int, flags=None) -> int:
    """Entries of the waves' uniform block: the maximum for the generic shader (``flags``
    None); the count where it is compiled in; for a culled loop, which reads its count at
    run time, the next power of two from 8, so that a changing count (a slider dragged)
    reuses one shader an octave instead of compiling one a count (250-380 ms each on
    llvmpipe); 0 (the texture) for more waves than fit."""
    n = max(int(wave_count), 1)
    if n > WAVE_SLOTS_MAX:
        return 0
    if flags is None:
        return WAVE_SLOTS_MAX
    if culls(flags):
        return min(max(8, 1 << (n - 1).bit_length()), WAVE_SLOTS_MAX)
    return n


def waves_typedef(slots: int) -> str:
    return (f"struct GlintWaves {{\n  vec4 wave[{slots}];\n  vec4 turn[{slots}];\n}};\n"
            if slots else "")


def shader_dir() -> Path:
    """``shaders/`` beside the package when installed, or at the repository's top."""
    here = Path(__file__).resolve().parent.parent
    for candidate in (here / "shaders", here.parent / "shaders"):
        if (candidate / "glint_frag.glsl").is_file():
            return candidate
    raise FileNotFoundError("Glint's shaders/ folder is missing from the installation")


@cache
def source(name: str) -> str:
    return (shader_dir() / name).read_text()


def specialization(flags=None, wave_count=None) -> str:
    """The feature flags and the wave count as compile-time constants (the compiler drops
    the branches and sizes the loop), or read from the uniform block (None).

    A culled loop keeps its count in the uniform block: with a known trip count the
    compiler unrolls it, and an unrolled loop's early exits are only masks, so every
    pixel pays for every wave (llvmpipe, 1280x720, grazing scene: 110 ms a frame
    unrolled against 75 ms as a loop; point sampling, which never leaves early, runs
    12 % faster unrolled)."""
    if flags is None:
        return GENERIC
    count = "int(u_params.size_count.z)" if culls(flags) else str(int(wave_count))
    return f"\n#define u_wave_count {count}\n#define u_flags {int(flags)}\n"


def stage_source(main: str, flags=None, wave_count=None) -> str:
    return (PARAMS_MACROS + specialization(flags, wave_count)
            + "\n".join(source(lib) for lib in LIBS) + "\n" + source(main))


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
        info.vertex_in(0, "VEC2", "pos")
        info.fragment_out(0, "VEC4", "out_glint")
        if variant == "data":
            info.fragment_out(1, "VEC4", "out_data")
            info.fragment_out(2, "VEC4", "out_env")
            info.fragment_out(3, "VEC4", "out_water")
            info.define("GLINT_DATA")
        info.vertex_source(stage_source("glint_vert.glsl", flags, wave_count))
        info.fragment_source(stage_source("glint_frag.glsl", flags, wave_count))
        _CACHE[key] = gpu.shader.create_from_info(info)
    return _CACHE[key]


def free() -> None:
    """Drop every compiled shader (Blender frees them with the last reference)."""
    _CACHE.clear()
    source.cache_clear()
