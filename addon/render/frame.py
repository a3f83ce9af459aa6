"""What a draw needs, computed on the CPU: pure numpy, no bpy or gpu.

``uniforms`` turns a ``Frame`` (core objects and the camera's matrices) into the
uniform block, the packed waves and the surface's vertices that the GLSL reads;
``jittered_frames`` turns one frame into the draws of the strongest plain
supersampler (``core.supersample``: a run of its passes each), ``supersample_frames``
into the passes of a regular grid of offsets crossed with fixed times.
The renderer (``renderer.py``) binds them through Blender's ``gpu`` module; the
benchmark's standalone GPU timing (``tests/bench/gl_timing.py``) binds the very
same arrays through moderngl on a machine without Blender.

Precision: the camera's position on the plane is the local origin x0.  Phases
are folded at x0 and the reference time in float64 on the CPU
(``core.waves.fold_phases``), and the matrices are rebased on x0, so the GPU's
float32 only sees local coordinates and times within the shutter interval.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..core import environment, rdf, supersample
from ..core.method import BLEND_SIGMA, COARSE, Settings, sample_times
from ..core.waves import Waves, fold_phases
from . import source
from .source import FLAGS

# The renderer's own skips (the method's are in core.method.Settings); each keeps the
# image, and the benchmark turns them off one at a time to measure them.
SWITCHES = {
    "specialize": True,      # flags and wave count compiled in, one shader per combination
    "static": True,          # both shutter ends at one time: one wave sum, not two
    "reuse_uniforms": True,  # an unchanged frame: no CPU set-up, no upload, re-bind only
    "skip_hidden": True,     # glint-only drawing with the light below the horizon: no draw
    "skip_unseen": True,     # an ocean wholly outside the view: no set-up, no draw
    "early_out_on_cpu": False,  # keep the early-outs where branches are masks (DEVICE)
}

# What the drawing device does with a branch.  Mesa's llvmpipe and the other CPU
# rasterisers run both sides of every branch under a mask, so a per-pixel early-out
# (Settings.early_out: the unreachable-lobe and faint-lookup tests) only adds its test
# there, and the image moves by under 1e-5 in coverage without them (docs/performance.md,
# skips).  A GPU skips a branch that no thread of a warp takes, and keeps them.  The
# renderer sets this from the GL renderer's name (``masks_branches``); None until then,
# which keeps the early-outs.
DEVICE = {"masks_branches": None}
CPU_RASTERISERS = ("llvmpipe", "softpipe", "lavapipe", "swiftshader", "swrast")


def masks_branches(renderer_name: str) -> bool:
    """Whether a GL renderer (its GL_RENDERER string) is a CPU rasteriser."""
    name = str(renderer_name).lower()
    return any(cpu in name for cpu in CPU_RASTERISERS)


def device_settings(settings: Settings) -> Settings:
    """The settings the shader runs on this device (``early_out``): the numpy twin's, to
    compare like with like."""
    return replace(settings, early_out=early_out(settings))


def early_out(settings: Settings) -> bool:
    """Whether the shader compiles the early-outs in: as the settings ask, except on a
    device whose branches are masks (``DEVICE``), unless ``SWITCHES`` keeps them."""
    return settings.early_out and (not DEVICE["masks_branches"]
                                   or SWITCHES["early_out_on_cpu"])


@dataclass
class Frame:
    """What one draw needs, in the ocean's local frame."""

    waves: Waves
    light: object          # core.geometry.Light
    t0: float
    t1: float
    settings: Settings
    view: np.ndarray       # 4x4 world(local) -> camera
    projection: np.ndarray
    width: int
    height: int
    frame_time: float | None = None
    extent: tuple | None = None   # (x0, y0, x1, y1) of the ocean quad; None: the whole plane
    displacement: float = 0.0
    env: environment.EnvMap | None = None   # the World, prefiltered; None: no env/water
    water_color: tuple = (0.0, 0.0, 0.0)    # the body's albedo
    display: str = "GLINT"                  # viewport variant: COMBINED or GLINT
    jitter: tuple | None = None  # a supersampler's draw: (first pass, passes), core.supersample
    view_start: np.ndarray | None = None  # the view at the shutter's start, when it moves


def padded_atlas(env_map) -> np.ndarray:
    """The map's atlas as the GPU samples it (``env_lib.glsl``): every level framed by one
    wrap column on each side, so that the sampler's own bilinear filter wraps in u."""
    atlas = env_map.atlas
    out = np.zeros((atlas.shape[0], atlas.shape[1] + 2, 4), np.float32)
    for level in range(env_map.levels):
        row, h = env_map.offset(level), env_map.height0 >> level
        block = atlas[row:row + h, :2 * h]
        out[row:row + h, 1:2 * h + 1] = block
        out[row:row + h, 0] = block[:, -1]
        out[row:row + h, 2 * h + 1] = block[:, 0]
    return out


BLACK = environment.constant((0.0, 0.0, 0.0))


def rebase(view, origin):
    """View matrix acting on coordinates relative to (x0, y0, 0)."""
    shift = np.eye(4)
    shift[0, 3], shift[1, 3] = origin
    return view @ shift


def pack_waves(waves: Waves, origin, t_ref, turn_time=0.0, segments=2) -> np.ndarray:
    """(3, N, 4) float32 rows, in the loop's order: (k.x, k.y, a, phase0), the turn
    (tan(d / 2), tan(d' / 2), omega, tan(d'' / 2)) with d = omega ``turn_time`` the phase
    the wave advances from the shutter's start to its end, d' and d'' the phase from the
    shutter's inner ends to its end (``segments`` 2: d' = d / 2 from the middle, d'' = 0;
    3: d' = 2 d / 3 and d'' = d / 3 from its thirds), and the suffix covariance
    (xx, xy, yy, 0).

    The turn is one number, not (cos d, sin d): the GLSL rotates by it rationally
    (``wave_turn``), and a culled wave loop reads each float of a wave lane by lane on
    llvmpipe, so every float read costs (``tests/bench/ir_profile.py`` counts it).  d and
    d' are each reduced to [-pi, pi] in float64 first (d / 2 is not the reduced d's half),
    and the half-angle tangent held within 1e18, whose square float32 still holds (at
    |t| = 1e18, near d = pi, it gives cos d = -1 and sin d = 2e-18)."""
    if segments not in (1, 2, 3):
        raise ValueError(f"the GPU renderer splits the shutter into 1 to 3 segments, not "
                         f"{segments}")
    n = max(len(waves), 1)
    packed = np.zeros((3, n, 4), np.float32)
    if len(waves):
        def half_tangent(d):
            return np.clip(np.tan(0.5 * (np.remainder(d + np.pi, 2.0 * np.pi) - np.pi)),
                           -1e18, 1e18)
        d = waves.omega * float(turn_time)
        # the shares of the shutter left after its inner ends: equal segments, as
        # core.method.sample_times cuts it (and the GLSL's inner_fraction)
        left = 1.0 - np.linspace(0.0, 1.0, max(segments, 2) + 1)[1:-1]
        inner = (left[0], left[1] if len(left) > 1 else 0.0)
        packed[0, :, :2] = waves.k
        packed[0, :, 2] = waves.amplitude
        packed[0, :, 3] = fold_phases(waves, origin, t_ref)
        packed[1] = np.stack([half_tangent(d), half_tangent(inner[0] * d), waves.omega,
                              half_tangent(inner[1] * d)], -1)
        packed[2, :, :3] = rdf.aliasing_suffix(waves.k, waves.amplitude)[:-1]
    return packed


def wave_block(packed: np.ndarray, slots: int) -> np.ndarray:
    """The waves' uniform block (``source.waves_typedef``): ``slots`` wave rows, then as
    many turn rows, zero past the last wave."""
    block = np.zeros((2, slots, 4), np.float32)
    block[:, :packed.shape[1]] = packed[:2]
    return block.ravel()


GRID = 192  # vertices per side of the displaced surface


def in_view(frame: Frame) -> bool:
    """Whether any of the ocean's box (its extent, raised and lowered by the displaced
    waves' height) can be inside the view frustum: False when all eight corners lie
    outside one clip plane."""
    if frame.extent is None:
        return True
    x0, y0, x1, y1 = frame.extent
    z = frame.displacement * float(np.sum(frame.waves.amplitude)) + 1e-6
    corners = np.array([(x, y, h, 1.0) for x in (x0, x1) for y in (y0, y1) for h in (-z, z)])
    clip = corners @ (np.asarray(frame.projection) @ np.asarray(frame.view)).T
    x, y, zc, w = clip.T
    return not any(np.all(side < 0.0) for side in (w + x, w - x, w + y, w - y, w + zc, w - zc))


def grid_cell(frame: Frame) -> float:
    """Vertex spacing of the displaced surface (0 when the surface is flat)."""
    if frame.displacement <= 0 or frame.extent is None:
        return 0.0
    x0, y0, x1, y1 = frame.extent
    return max(x1 - x0, y1 - y0) / (GRID - 1)


FULL_SCREEN = np.array([(-1, -1), (1, -1), (-1, 1), (1, 1)], np.float32)


def covers_screen(frame: Frame, variant: str) -> bool:
    """Whether the draw covers the whole target, the ocean's edges found per pixel
    (``core.geometry.ocean_coverage``, which antialiases them): the data variant of a flat
    surface.  The viewport draws the ocean's own quad, tested against the scene's depth; a
    displaced grid is drawn where its waves put it."""
    return variant == "data" and grid_cell(frame) == 0.0


def surface_vertices(frame: Frame, origin) -> np.ndarray:
    """Triangle-strip-free vertex list of the drawn surface: a quad, or a grid when displaced."""
    if frame.extent is None:
        return FULL_SCREEN
    x0, y0, x1, y1 = frame.extent
    if grid_cell(frame) == 0.0:
        quad = np.array([(x0, y0), (x1, y0), (x0, y1), (x1, y1)], np.float64)
    else:  # two triangles per cell
        xs, ys = np.linspace(x0, x1, GRID), np.linspace(y0, y1, GRID)
        gx, gy = np.meshgrid(xs, ys)
        a = np.stack([gx[:-1, :-1], gy[:-1, :-1]], -1)
        b = np.stack([gx[:-1, 1:], gy[:-1, 1:]], -1)
        c = np.stack([gx[1:, :-1], gy[1:, :-1]], -1)
        d = np.stack([gx[1:, 1:], gy[1:, 1:]], -1)
        quad = np.stack([a, b, d, a, d, c], axis=2).reshape(-1, 2)
    return (quad - np.asarray(origin)).astype(np.float32)


# Where the uniform block holds the wave count and the flags: z and w of size_count, the
# vec4 after the two mat4s (source.PARAMS_FIELDS).
WAVE_COUNT_SLOT, FLAGS_SLOT = 34, 35


def block_counts(params) -> tuple[int, int]:
    """(wave count, flags) of a uniform block made by :func:`uniforms`."""
    return int(params[WAVE_COUNT_SLOT]), int(params[FLAGS_SLOT])


def uniforms(frame: Frame):
    """The uniform block (float32, std140 order of ``source.PARAMS_FIELDS``), the packed
    waves, their uniform block (None past ``source.WAVE_SLOTS_MAX``) and the quad's
    vertices for a frame.  Pure numpy: testable alone."""
    settings = frame.settings
    inv_view = np.linalg.inv(frame.view)
    origin = (float(inv_view[0, 3]), float(inv_view[1, 3]))
    times, fractions = sample_times(frame.t0, frame.t1, settings, frame.frame_time)
    t_ref = float(times[-1])
    t_a, t_b = float(times[0]) - t_ref, 0.0  # t_b = 0: the GLSL loops' SHUTTER_END
    s_a, s_b = float(fractions[0]), float(fractions[-1])
    view = rebase(frame.view, origin)
    vp = frame.projection @ view
    light = frame.light
    start = np.asarray(light.at(0.0), np.float64)
    end = np.asarray(light.at(1.0), np.float64)
    if light.kind == "POINT":
        start[:2] -= origin
        end[:2] -= origin
    flags = 0
    flags |= FLAGS["classify"] * settings.classify
    flags |= FLAGS["temporal"] * settings.temporal
    flags |= FLAGS["elliptical"] * settings.use_elliptical
    flags |= FLAGS["footprint"] * settings.use_footprint
    flags |= FLAGS["fresnel"] * settings.fresnel
    flags |= FLAGS["view_spread"] * settings.view_spread
    flags |= FLAGS["lobe_centre"] * settings.use_lobe_centre
    flags |= FLAGS["rim"] * settings.rim
    flags |= FLAGS["wide"] * settings.wide
    flags |= FLAGS["light_moves"] * light.moves
    flags |= FLAGS["horizon"] * (settings.horizon and light.crosses_horizon)
    flags |= FLAGS["sun"] * (light.kind == "SUN")
    flags |= FLAGS["env"] * (frame.env is not None)
    flags |= FLAGS["combined"] * (frame.env is not None and frame.display == "COMBINED")
    env_map = frame.env if frame.env is not None else BLACK
    waves = frame.waves
    if settings.cull:  # the loop's order, as the numpy twin's
        waves = waves.subset(np.argsort(waves.wavenumber, kind="stable"))
    flags |= FLAGS["cull"] * settings.cull
    flags |= FLAGS["static"] * (SWITCHES["static"] and t_a == t_b)
    flags |= FLAGS["early_out"] * early_out(settings)
    flags |= FLAGS["no_glint"] * (settings.hidden_light and light.below_horizon)
    flags |= FLAGS["refine"] * (settings.refine_cells > 1)
    flags |= FLAGS["jitter"] * (frame.jitter is not None)
    flags |= FLAGS["extent"] * (frame.extent is not None)
    flags |= FLAGS["view_moves"] * (frame.view_start is not None)
    # two or three segments: the inner ends' reflections (split3: the shutter's thirds)
    flags |= FLAGS["split"] * (len(times) >= 3)
    flags |= FLAGS["split3"] * (len(times) == 4)
    vp_start = (vp if frame.view_start is None
                else frame.projection @ rebase(frame.view_start, origin))
    extent = (0.0, 0.0, 0.0, 0.0) if frame.extent is None else (
        frame.extent[0] - origin[0], frame.extent[1] - origin[1], frame.extent[2] - origin[0],
        frame.extent[3] - origin[1])
    mvp = np.eye(4) if frame.extent is None else vp
    quad = surface_vertices(frame, origin)
    params = np.concatenate([
        np.linalg.inv(vp).T.ravel(), mvp.T.ravel(),  # column-major, as GLSL reads a mat4
        [frame.width, frame.height, len(waves), flags],
        [t_a, t_b, s_a, s_b],
        [*start, 1.0 if light.kind == "SUN" else 0.0],
        [*end, light.size],
        [settings.nyquist_lo, settings.nyquist_hi, BLEND_SIGMA, frame.displacement],
        [*light.radiance, 1.0],
        [grid_cell(frame), settings.refine_cells, settings.refine_across,
         COARSE * settings.coarse],
        [env_map.levels, env_map.sigma0, env_map.yaw, 0.0],
        [*frame.water_color, 0.0],
        [*env_map.irradiance, 0.0],
        [samples_of(frame), 0.0, 0.0, frame.t1 - frame.t0],
        extent,
        np.linalg.inv(vp_start).T.ravel(),
        pass_points(frame).ravel(),
    ]).astype(np.float32)
    packed = pack_waves(waves, origin, t_ref, t_b - t_a, max(len(times) - 1, 1))
    slots = source.wave_slots(len(waves), flags if SWITCHES["specialize"] else None)
    return params, packed, wave_block(packed, slots) if slots else None, quad


def frame_key(frame: Frame) -> tuple:
    """Everything ``uniforms`` reads, as a dictionary key."""
    w, env = frame.waves, frame.env
    return (w.amplitude.tobytes(), w.wavelength.tobytes(), w.direction.tobytes(),
            w.phase.tobytes(), w.gravity, repr(frame.light), frame.t0, frame.t1,
            frame.settings, np.asarray(frame.view).tobytes(),
            np.asarray(frame.projection).tobytes(), frame.width, frame.height,
            frame.frame_time, frame.extent, frame.displacement, frame.water_color,
            frame.display, frame.jitter,
            None if frame.view_start is None else np.asarray(frame.view_start).tobytes(),
            SWITCHES["static"], SWITCHES["specialize"],
            early_out(frame.settings),
            None if env is None else (env.levels, env.sigma0, env.yaw,
                                      tuple(env.irradiance)))


def jitter_projection(projection, dx, dy, width, height):
    """The projection with the image shifted by (dx, dy) pixels."""
    shift = np.eye(4)
    shift[0, 3], shift[1, 3] = 2.0 * dx / width, 2.0 * dy / height
    return shift @ projection


def samples_of(frame: Frame) -> int:
    """The point samples a pixel of a draw sums: its passes for a supersampler's draw
    (``jittered_frames``), one for any other."""
    return 1 if frame.jitter is None else int(frame.jitter[1])


def pass_points(frame: Frame) -> np.ndarray:
    """A supersampler's draw's Halton points (``core.supersample.pass_point``), a row
    (x, y, s, 0) each, zero past its passes: the uniform block's ``points``."""
    points = np.zeros((supersample.DRAW_SAMPLES, 4), np.float32)
    if frame.jitter is not None:
        first, count = frame.jitter
        for row, index in enumerate(range(first, first + count)):
            points[row, :3] = supersample.pass_point(index)
    return points


def jittered_frames(frame: Frame, samples: int, first: int = 0,
                    per_draw: int | None = None) -> list:
    """The passes ``first`` .. ``first + samples - 1`` of the strongest plain supersampler
    (``core.supersample``), ``per_draw`` a draw (``supersample.samples_per_draw`` of the
    frame's waves where None): every pass a point sample at each pixel's own position
    and time, from the pass's Halton point turned by the pixel's shift, and a draw's
    pixel sums its passes.  The point samples are evaluated over the frame's whole
    shutter, its phases folded at the end."""
    most = supersample.samples_per_draw(len(frame.waves))
    per_draw = most if per_draw is None else per_draw
    if not 1 <= per_draw <= most:
        raise ValueError(f"a draw takes 1 to {most} passes of these waves, not {per_draw}")
    point = replace(frame.settings, mode="OFF", elliptical=None, footprint=None)
    return [replace(frame, settings=point, frame_time=None,
                    jitter=(index, min(per_draw, first + samples - index)))
            for index in range(first, first + samples, per_draw)]


def supersample_frames(frame: Frame, spatial: int, temporal: int) -> list:
    """Point-sampled passes on a regular spatial x spatial grid of sub-pixel offsets, each
    at ``temporal`` frame times spread over the shutter interval (stratum midpoints): the
    weaker supersampler, one offset for every pixel of a pass, kept as a second row."""
    point = replace(frame.settings, mode="OFF", elliptical=None, footprint=None)
    frames = []
    for b in range(temporal):
        time = frame.t0 + (frame.t1 - frame.t0) * (b + 0.5) / temporal
        for j in range(spatial):
            for i in range(spatial):
                dx, dy = (i + 0.5) / spatial - 0.5, (j + 0.5) / spatial - 0.5
                frames.append(replace(frame, settings=point, frame_time=time,
                                      projection=jitter_projection(frame.projection, -dx, -dy,
                                                                   frame.width, frame.height)))
    return frames
