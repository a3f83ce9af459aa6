"""The GLSL twin's source, assembled from ``shaders/``: no bpy or gpu.

The stages are the ``*_lib.glsl`` files in dependency order, then
``glint_vert.glsl`` or ``glint_frag.glsl``, after the parameters' macros and the
specialisation constants.  ``shader.py`` hands them to Blender's
GPUShaderCreateInfo; the benchmark's standalone GPU timing declares the same
interface itself (``tests/bench/gl_timing.py``).
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

from ..core import arc, display, environment, method, optics, rdf, supersample, table

LIBS = ("waves_lib.glsl", "geometry_lib.glsl", "optics_lib.glsl", "rdf_lib.glsl",
        "arc_lib.glsl", "table_lib.glsl", "env_lib.glsl", "method_lib.glsl",
        "supersample_lib.glsl")
VIEWPORT_LIBS = ("display_lib.glsl",)  # the viewport variant's own
# The per-draw parameters travel in one std140 uniform block (4,400 bytes: past the
# 128 bytes of push constants every backend guarantees, within the 16 KiB of a uniform
# block every one does; 4,096 of them are a supersampler's draw's Halton points).
# The macros keep the GLSL's names for them.
PARAMS_FIELDS = (("mat4", "inv_vp"), ("mat4", "mvp"), ("vec4", "size_count"), ("vec4", "times"),
                 ("vec4", "light_a"), ("vec4", "light_b"), ("vec4", "band"), ("vec4", "radiance"),
                 ("vec4", "grid"), ("vec4", "env_info"), ("vec4", "water"), ("vec4", "sky"),
                 ("vec4", "jitter"), ("vec4", "extent"), ("mat4", "inv_vp_start"),
                 ("vec4", f"points[{supersample.DRAW_SAMPLES}]"))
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
#define u_sample u_params.jitter
#define u_extent u_params.extent
#define u_inv_vp_start u_params.inv_vp_start
#define u_points u_params.points
"""
GENERIC = """
#define GLINT_GENERIC
#define u_wave_count int(u_params.size_count.z)
#define u_flags int(u_params.size_count.w)
"""


# The shader's feature bits (method_lib.glsl's FLAG_*), set per frame by the renderer.
FLAGS = {"classify": 1, "temporal": 2, "elliptical": 4, "footprint": 8, "fresnel": 16,
         "light_moves": 32, "env": 64, "combined": 128, "cull": 256, "static": 512,
         "early_out": 1024, "no_glint": 2048, "sun": 4096, "refine": 8192,
         "jitter": 16384,  # jitter: a pass of the supersampler (core.supersample)
         "extent": 32768,  # the ocean is a rectangle (u_extent), not the whole plane
         "view_moves": 65536,  # the view at the shutter's start differs (u_inv_vp_start)
         "view_spread": 131072,  # the view ray's spread over the pixel in the lobe
         "split": 262144,  # the shutter in two segments: two arcs, met at its middle
         "split3": 524288,  # with split: in three, met at its thirds
         "lobe_centre": 1048576,  # the lobe linearised where it meets the light
         "rim": 2097152,  # a sharp lobe's pixel cut where its box reaches the light
         "wide": 4194304,  # up to twice the cells across where the sweep stays wide
         "horizon": 8388608}  # part of the light below the horizon: only the rest counts

# Two vec4 a wave: 512 waves fill the 16 KiB block size every OpenGL guarantees.
WAVE_SLOTS_MAX = 512


def culls(flags) -> bool:
    """Whether a specialised shader's wave loop leaves early per pixel (classify and cull):
    its count then comes from the uniform block (``specialization``)."""
    return bool(flags & FLAGS["classify"] and flags & FLAGS["cull"])


def wave_slots(wave_count: int, flags=None) -> int:
    """Entries of the waves' uniform block: the maximum for the generic shader (``flags``
    None); the count where it is compiled in; for a culled loop, which reads its count at
    run time, the next power of two from 8, so that a changing count (a slider dragged)
    reuses one shader an octave instead of compiling one a count (a compile takes a
    visible moment); 0 (the texture) for more waves than fit."""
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
    pixel would pay for every wave; point sampling, which never leaves early, keeps its
    count compiled in and runs faster unrolled."""
    if flags is None:
        return GENERIC
    count = "int(u_params.size_count.z)" if culls(flags) else str(int(wave_count))
    return f"\n#define u_wave_count {count}\n#define u_flags {int(flags)}\n"


def constants() -> str:
    """The constants the GLSL shares with the core, as macros: one source, in Python
    (the feature bits as ``FLAG_<NAME>``)."""
    values = {"LUT_SIZE": display.LUT_SIZE, "SHAPER_TOE": display.SHAPER_TOE,
              "SHAPER_MAX": display.SHAPER_MAX, "SHAPER_SPAN": display.SPAN,
              "OVERLAY_GAMMA": display.OVERLAY_GAMMA,
              "REFINE_FROM": method.REFINE_FROM, "REFINE_FULL": method.REFINE_FULL,
              "COVARIANCE_EPS": method.COVARIANCE_EPS, "WATER_INDEX": optics.WATER_INDEX,
              "CENTRE_FROM": method.CENTRE_FROM, "CENTRE_FULL": method.CENTRE_FULL,
              "CENTRE_REACH_FULL": method.CENTRE_REACH_FULL,
              "CENTRE_REACH_NONE": method.CENTRE_REACH_NONE, "REACH_EPS": method.REACH_EPS,
              "RIM_REACH": method.RIM_REACH,
              "FAINT": method.FAINT, "SUPPORT_K": table.SUPPORT_K, "ZERO_ARC": arc.ZERO_ARC,
              "MAX_TAPS": environment.MAX_TAPS, "ROUND": rdf.ROUND,
              "REFINE_SWEEP": rdf.REFINE_SWEEP, "SHARP_LOBE": rdf.SHARP_LOBE,
              "WIDE_SWEEP": rdf.WIDE_SWEEP, "LOOP_BUDGET": rdf.LOOP_BUDGET,
              "PASS_STEPS": rdf.PASS_STEPS, "FIXED_STEPS": rdf.FIXED_STEPS,
              "SHARP_ALONG": rdf.SHARP_SHARES[0], "SHARP_ACROSS": rdf.SHARP_SHARES[1],
              "HASH_SCALE": supersample.HASH_SCALE,
              **{f"FLAG_{name.upper()}": bit for name, bit in FLAGS.items()}}
    arrays = {"HORIZON_NODES": method.HORIZON_NODES, "HORIZON_WEIGHTS": method.HORIZON_WEIGHTS}
    values["HORIZON_COUNT"] = len(method.HORIZON_NODES)
    values["HORIZON_WIDEST"] = method.HORIZON_WIDEST
    return ("".join(f"#define {name} {value!r}\n" for name, value in values.items())
            + "".join(f"const float {name}[{len(v)}] = float[{len(v)}]("
                      + ", ".join(repr(float(x)) for x in v) + ");\n"
                      for name, v in arrays.items()))


def stage_source(main: str, flags=None, wave_count=None, viewport=False) -> str:
    libs = LIBS + (VIEWPORT_LIBS if viewport else ())
    return (PARAMS_MACROS + constants() + specialization(flags, wave_count)
            + "\n".join(source(lib) for lib in libs) + "\n" + source(main))
