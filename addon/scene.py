"""From Blender data to the core's objects, with every input checked.

Nothing here draws: it turns an ocean object, its light and the scene's time
into ``core`` values, and names the object and the field when something is
wrong (a .blend written by a script can hold values no property limit allows).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .core.geometry import Light, point_light_radiance, sun_radiance
from .core.method import MODES, MOST_CELLS, Settings
from .core.waves import Waves
from .render.frame import Frame


class GlintInputError(ValueError):
    """A problem with the user's data, phrased for the user."""


def _finite_matrix(matrix, what) -> np.ndarray:
    """A 4x4 transform as float64, every entry finite and its 3x3 part invertible."""
    m = np.array(matrix, np.float64)
    if not np.all(np.isfinite(m)):
        raise GlintInputError(f"{what} is not finite (a NaN or infinite location, "
                              "rotation or scale)")
    norms = np.linalg.norm(m[:3, :3], axis=0)
    if norms.min() <= 0.0 or abs(np.linalg.det(m[:3, :3])) <= 1e-12 * norms.prod() \
            or norms.max() > 1e15:
        raise GlintInputError(f"{what} cannot be inverted (a scale of 0, or one past 1e15)")
    return m


MAX_ANGLE = 1e5  # radians: beyond, float32 holds an angle to worse than half a degree


def check_rotation(obj, what) -> None:
    """An object's own Euler rotation: finite and within ``MAX_ANGLE`` of zero (a script's
    1e30 is a valid-looking matrix of no meaning)."""
    if obj.rotation_mode in {"QUATERNION", "AXIS_ANGLE"}:
        return
    for angle in (*obj.rotation_euler, *obj.delta_rotation_euler):
        if not math.isfinite(angle) or abs(angle) > MAX_ANGLE:
            raise GlintInputError(f"{what}: rotation {angle!r} is not a finite angle within "
                                  f"{MAX_ANGLE:g} radians")


def _finite(value, what):
    if not math.isfinite(value):
        raise GlintInputError(f"{what} is not a finite number")
    return value


def ocean_waves(obj, scene=None) -> Waves:
    """The ocean's waves, in Blender units of ``scene`` (default: the first scene the
    object is in; a draw and a bake pass their own)."""
    props = obj.glint
    rows = [(w.amplitude, w.wavelength, w.direction, w.phase) for w in props.waves]
    for i, (a, lam, th, ph) in enumerate(rows):
        for name, value in (("amplitude", a), ("wavelength", lam), ("direction", th),
                            ("phase", ph)):
            _finite(value, f"Ocean '{obj.name}': wave {i + 1} {name}")
        if a < 0:
            raise GlintInputError(f"Ocean '{obj.name}': wave {i + 1} amplitude is negative")
        if lam <= 0:
            raise GlintInputError(f"Ocean '{obj.name}': wave {i + 1} wavelength must be > 0")
    gravity = _finite(props.gravity, f"Ocean '{obj.name}': gravity") / unit_scale(obj, scene)
    if gravity <= 0:
        raise GlintInputError(f"Ocean '{obj.name}': gravity must be > 0")
    if not rows:
        return Waves.empty(gravity)
    a, lam, th, ph = (np.array(col, np.float64) for col in zip(*rows, strict=True))
    return Waves.from_lists(a, lam, th, ph, gravity)


def unit_scale(obj, scene=None) -> float:
    """Metres per Blender unit (``scale_length``) of ``scene``, or of the first scene the
    object is in: the wave properties are lengths in Blender units, gravity a physical
    9.81 m/s^2, so the waves keep their real speed whatever the unit scale."""
    if scene is None:
        scenes = getattr(obj, "users_scene", ()) or ()
        scene = scenes[0] if len(scenes) else None
    scale = 1.0 if scene is None else float(scene.unit_settings.scale_length)
    if not math.isfinite(scale) or scale <= 0.0:
        raise GlintInputError(f"scene '{scene.name}': unit scale must be positive")
    return scale


def renders(obj, view_layer) -> bool:
    """Whether a render of ``view_layer`` shows the object: not hidden from renders
    itself, and reached through a collection path that is neither excluded from the view
    layer nor hidden from renders (Blender's own rule, the camera icon and the checkbox)."""
    if obj.hide_render:
        return False

    def paths(layer_collection):
        if layer_collection.exclude or layer_collection.collection.hide_render:
            return False
        if obj.name in layer_collection.collection.objects:
            return True
        return any(paths(child) for child in layer_collection.children)

    return paths(view_layer.layer_collection)


def shown(obj, scene, view_layer=None, render=False) -> bool:
    """Visible in a 3D view of ``view_layer`` (the eye), or in its render (``renders``)."""
    layer = view_layer or scene.view_layers[0]
    return renders(obj, layer) if render else obj.visible_get(view_layer=layer)


def find_light(obj, scene, view_layer=None, render=False):
    """The ocean's light object or, when it has none, the scene's first sun or point light
    that is shown (``shown``): the panel and the bake say which one that is
    (``fallback_light``)."""
    light = obj.glint.light
    if light is not None:
        if light.type != "LIGHT" or light.data.type not in {"POINT", "SUN"}:
            raise GlintInputError(f"Ocean '{obj.name}': light '{light.name}' is not a point "
                                  "or sun light")
        if render and not renders(light, view_layer or scene.view_layers[0]):
            raise GlintInputError(f"Ocean '{obj.name}': its light '{light.name}' is hidden "
                                  "from renders; show it or choose another light")
        return light
    for candidate in scene.objects:
        if (candidate.type == "LIGHT" and candidate.data.type in {"SUN", "POINT"}
                and shown(candidate, scene, view_layer, render)):
            return candidate
    raise GlintInputError(f"Ocean '{obj.name}': no light; add a sun or point light or set "
                          "the ocean's Light")


def fallback_light(obj, scene, view_layer=None, render=False) -> str | None:
    """The name of the light an ocean without one of its own reflects, else None."""
    if obj.glint.light is not None:
        return None
    try:
        return find_light(obj, scene, view_layer, render).name
    except GlintInputError:
        return None


def light_radiance_scale(light_obj) -> np.ndarray:
    """RGB factor of a light's radiance beside its power: its colour, 2^exposure, and its
    blackbody colour where it uses a temperature (Blender's own ``temperature_color``)."""
    data = light_obj.data
    color = np.array(data.color, np.float64)
    exposure = _finite(float(getattr(data, "exposure", 0.0)),
                       f"Light '{light_obj.name}': exposure")
    color = color * 2.0 ** exposure
    if getattr(data, "use_temperature", False):
        color = color * np.array(data.temperature_color, np.float64)
    for c in color:
        _finite(float(c), f"Light '{light_obj.name}': color")
    return color


def light_state(obj, light_obj):
    """(position or sun direction, size, radiance) in the ocean's local frame."""
    check_scale(obj)
    to_local = np.linalg.inv(_finite_matrix(obj.matrix_world, f"Ocean '{obj.name}': transform"))
    check_rotation(light_obj, f"Light '{light_obj.name}'")
    world = _finite_matrix(light_obj.matrix_world, f"Light '{light_obj.name}': transform")
    data = light_obj.data
    energy = _finite(float(data.energy), f"Light '{light_obj.name}': power")
    color = light_radiance_scale(light_obj)
    if data.type == "SUN":
        towards = world[:3, 2]  # a sun shines along its local -Z
        direction = to_local[:3, :3] @ towards
        size = _finite(float(data.angle), f"Light '{light_obj.name}': angle")
        radiance = sun_radiance(energy, max(size, 1e-6)) * color
        return direction / np.linalg.norm(direction), size, radiance
    position = (to_local @ world[:, 3])[:3]
    radius = _finite(float(data.shadow_soft_size), f"Light '{light_obj.name}': radius")
    scale = float(np.cbrt(abs(np.linalg.det(to_local[:3, :3]))))
    radiance = point_light_radiance(energy, max(radius, 1e-6)) * color
    return position, radius * scale, radiance


def ocean_light(obj, scene, light_obj=None, end_state=None, start_state=None) -> Light:
    """The core Light for an ocean, now or from ``start_state``; ``end_state`` (both from
    ``light_state``) makes it move over the interval."""
    light_obj = light_obj or find_light(obj, scene)
    position, size, radiance = start_state or light_state(obj, light_obj)
    kind = "SUN" if light_obj.data.type == "SUN" else "POINT"
    end = None if end_state is None else tuple(end_state[0])
    return Light(kind, tuple(position), float(size), tuple(radiance), end)


def frame_rate(scene) -> float:
    fps = _finite(float(scene.render.fps), f"scene '{scene.name}': frame rate")
    base = _finite(float(scene.render.fps_base), f"scene '{scene.name}': frame rate base")
    if fps <= 0 or base <= 0:
        raise GlintInputError(f"scene '{scene.name}': the frame rate must be positive")
    return fps / base


def shutter(obj, scene) -> tuple[float, str, str]:
    """(length in frames, position, source) of the ocean's shutter.  With ``use_scene_
    shutter`` and the scene's motion blur on, the scene's shutter and position (Render
    Properties > Motion Blur), as Cycles and EEVEE take them; otherwise the ocean's own,
    so that the glint stays filtered over time when the render has no motion blur."""
    props, render = obj.glint, scene.render
    if props.use_scene_shutter and render.use_motion_blur:
        length, position, source = render.motion_blur_shutter, render.motion_blur_position, \
            "scene"
        what = f"scene '{scene.name}': motion blur shutter"
    else:
        length, position, source = props.shutter, props.shutter_position, "ocean"
        what = f"Ocean '{obj.name}': shutter"
    length = _finite(float(length), what)
    if length < 0:
        raise GlintInputError(f"{what} must be >= 0 frames")
    return length, position, source


def shutter_interval(obj, scene, frame=None):
    """(t0, t1, frame_time) in seconds for the ocean's shutter around a frame."""
    f = scene.frame_current + scene.frame_subframe if frame is None else frame
    s, position, _source = shutter(obj, scene)
    start = {"START": f, "CENTER": f - 0.5 * s, "END": f - s}[position]
    fps = frame_rate(scene)
    return start / fps, (start + s) / fps, f / fps


def interval_lights(oceans, scene, frame_number: int, render=False, view_layer=None) -> list:
    """Each ocean's Light (``find_light`` in ``view_layer``, or in its own where
    ``view_layer`` is a list, one for each ocean) with its state at both ends of its shutter
    interval.  The scene moves once to each distinct end (oceans that share an interval
    share the moves: three frame changes a frame however many oceans, each one a depsgraph
    evaluation), then back to the frame."""
    fps = frame_rate(scene)
    layers = (view_layer if isinstance(view_layer, (list, tuple))
              else [view_layer] * len(oceans))
    light_objs = [find_light(ocean, scene, layer, render)
                  for ocean, layer in zip(oceans, layers, strict=True)]
    ends = [shutter_interval(ocean, scene, frame=frame_number)[:2]
            for ocean in oceans]
    states = {}
    try:
        for t in sorted({t for pair in ends for t in pair}):
            f = t * fps
            scene.frame_set(math.floor(f), subframe=f - math.floor(f))
            for i, ocean in enumerate(oceans):
                if t in ends[i]:
                    states[i, t] = light_state(ocean, light_objs[i])
    finally:  # a bad light's error leaves the scene at its frame, not at a subframe
        scene.frame_set(frame_number)
    lights = []
    for i, ocean in enumerate(oceans):
        start, end = (states[i, t] for t in ends[i])
        moving = not np.allclose(start[0], end[0], rtol=0.0, atol=1e-9)
        lights.append(ocean_light(ocean, scene, light_objs[i], end if moving else None,
                                  start_state=start))
    return lights


def interval_views(oceans, scene, frame_number: int) -> list:
    """For each ocean, (view at the shutter's end, view at its start) in its local frame
    when the camera or the ocean itself moves within the shutter (a pan, a boat-borne
    camera, an animated ocean), else None: the renderer then takes one view.  As with the
    lights, the scene moves to each distinct end and back; nothing moves it where no
    object can move (``may_move``)."""
    cam = scene.camera
    if cam is None or not (may_move(cam) or any(may_move(o) for o in oceans)):
        return [None] * len(oceans)
    fps = frame_rate(scene)
    ends = [shutter_interval(ocean, scene, frame=frame_number)[:2] for ocean in oceans]
    views = {}
    try:
        for t in sorted({t for pair in ends for t in pair}):
            f = t * fps
            scene.frame_set(math.floor(f), subframe=f - math.floor(f))
            camera = _finite_matrix(cam.matrix_world, f"Camera '{cam.name}': transform")
            for i, ocean in enumerate(oceans):
                if t in ends[i]:
                    world = _finite_matrix(ocean.matrix_world,
                                           f"Ocean '{ocean.name}': transform")
                    views[i, t] = np.linalg.inv(camera) @ world
    finally:
        scene.frame_set(frame_number)
    out = []
    for i in range(len(oceans)):
        start, end = (views[i, t] for t in ends[i])
        out.append(None if np.allclose(start, end, rtol=0.0, atol=1e-9) else (end, start))
    return out


def may_move(obj) -> bool:
    """Whether an object can be elsewhere at another time: animated, driven or
    constrained, itself or through a parent (a light that cannot is never re-evaluated
    at the shutter's ends)."""
    while obj is not None:
        if obj.animation_data is not None or len(obj.constraints):
            return True
        obj = obj.parent
    return False


def water_color(obj) -> tuple:
    rho = tuple(float(c) for c in obj.glint.water_color)
    for c in rho:
        _finite(c, f"Ocean '{obj.name}': water color")
    if min(rho) < 0.0 or max(rho) > 1.0:
        raise GlintInputError(f"Ocean '{obj.name}': water color must be within 0 and 1 (an "
                              "albedo)")
    return rho


def ocean_settings(obj, render=False) -> Settings:
    """The method's settings of an ocean: a bake's (``render``) or a 3D view's cells."""
    mode = obj.glint.antialiasing
    cells = obj.glint.render_refine_cells if render else obj.glint.refine_cells
    return Settings(mode=mode, refine=cells if mode == "FULL_ELLIPTICAL" else None)


def overridden_settings(settings: Settings, antialiasing=None, refine_cells=None) -> Settings:
    """An ocean's settings with a bake's overrides (None: the ocean's own): the mode, and
    the cells per lit pixel, which only FULL_ELLIPTICAL cuts."""
    mode = antialiasing or settings.mode
    if mode not in MODES:
        raise GlintInputError(f"unknown antialiasing mode {mode!r}; use one of "
                              f"{', '.join(MODES)}")
    cells = settings.refine_cells if refine_cells is None else int(refine_cells)
    if not 1 <= cells <= MOST_CELLS:
        raise GlintInputError(f"cells per lit pixel must be 1 to {MOST_CELLS}, not {cells}")
    return Settings(mode=mode, refine=cells if mode == "FULL_ELLIPTICAL" else None)


def ocean_extent(obj):
    """(x0, y0, x1, y1) of the object's local bounding box on the plane."""
    corners = np.array([tuple(c) for c in obj.bound_box], np.float64)
    return (float(corners[:, 0].min()), float(corners[:, 1].min()),
            float(corners[:, 0].max()), float(corners[:, 1].max()))


def render_layers(scene, active=None) -> list:
    """The view layers a render of ``scene`` renders, by Blender's rule: every one with Use
    for Rendering on, or under Render Single Layer only ``active`` (the window's; Blender
    ignores the setting from the command line, as a bake does where ``active`` is None)."""
    if active is not None and scene.render.use_single_layer:
        return [active]
    layers = [layer for layer in scene.view_layers if layer.use]
    if not layers:
        raise GlintInputError(f"scene '{scene.name}' renders no view layer; tick Use for "
                              "Rendering in a view layer's properties")
    return layers


def visible_oceans(scene, view_layer=None, render=False):
    """The ocean objects shown in ``view_layer`` (default the scene's first): in its 3D
    views, or in its render (``render``: a bake, which follows render visibility)."""
    return [obj for obj in scene.objects
            if obj.glint.is_ocean and shown(obj, scene, view_layer, render)]


def check_scale(obj) -> None:
    """The waves live in the ocean's local space, which must be the world's up to a
    rotation, a move and one scale: a non-uniform or negative scale would stretch the
    normals (Cycles takes them through the inverse transpose), so it is refused."""
    check_rotation(obj, f"Ocean '{obj.name}'")
    m = _finite_matrix(obj.matrix_world, f"Ocean '{obj.name}': transform")[:3, :3]
    scales = np.linalg.norm(m, axis=0)
    if scales.min() <= 0.0:
        raise GlintInputError(f"Ocean '{obj.name}': its scale is zero")
    uniform = scales.max() - scales.min() <= 1e-6 * scales.max()
    similar = np.allclose(m.T @ m, scales.mean() ** 2 * np.eye(3), rtol=0.0,
                          atol=1e-6 * scales.max() ** 2)
    if not (uniform and similar) or np.linalg.det(m) < 0.0:
        shown = ", ".join(f"{v:g}" for v in scales)
        raise GlintInputError(f"Ocean '{obj.name}': its scale ({shown}) is not uniform, or "
                              "is mirrored or sheared; give it one positive scale and set "
                              "the waves' lengths and heights instead")


def frame_for(obj, scene, view_world, projection, width, height, light=None, env=None,
              display="GLINT", render=False, view_layer=None) -> Frame:
    """The renderer's Frame for an ocean seen through a view (world-space matrices);
    ``light`` defaults to the ocean's light as it is now (its fallback found as
    ``view_layer`` shows it); ``env`` is the World's map (None: the glint alone);
    ``render``: a bake's settings and render visibility, not a 3D view's."""
    check_scale(obj)
    waves = ocean_waves(obj, scene)
    light = light or ocean_light(obj, scene, find_light(obj, scene, view_layer, render))
    t0, t1, frame_time = shutter_interval(obj, scene)
    world = np.array(obj.matrix_world, np.float64)
    view_local = np.asarray(view_world, np.float64) @ world
    if env is not None:  # the map is in world space, the ocean's frame turned about Z
        env = replace(env, yaw=float(np.arctan2(world[1, 0], world[0, 0])))
    return Frame(waves, light, t0, t1, ocean_settings(obj, render), view_local,
                 np.asarray(projection, np.float64), int(width), int(height), frame_time,
                 ocean_extent(obj), obj.glint.displacement, env, water_color(obj), display)


def open_blend(path: str):
    """Open a .blend for a bake or a job bundle: one clear error when it is missing or is
    not a .blend."""
    from pathlib import Path

    import bpy
    blend = Path(path)
    if not blend.is_file():
        raise GlintInputError(f"{path}: no such .blend file")
    try:
        bpy.ops.wm.open_mainfile(filepath=str(blend.resolve()), load_ui=False)
    except RuntimeError as err:
        raise GlintInputError(
            f"{path}: cannot read it as a .blend file ({_first_line(err)})") from err


def _first_line(err) -> str:
    text = str(err).strip().splitlines()
    return text[-1] if text else type(err).__name__


def problems(obj, scene) -> list[str]:
    """Every reason the ocean would not draw or bake, for the panel."""
    found = []
    for check in (lambda: check_scale(obj), lambda: ocean_waves(obj, scene),
                  lambda: find_light(obj, scene),
                  lambda: shutter_interval(obj, scene), lambda: water_color(obj)):
        try:
            check()
        except (GlintInputError, ValueError) as err:
            found.append(str(err))
    if not len(obj.glint.waves):
        found.append(f"Ocean '{obj.name}' has no waves: add some or generate them")
    spec = obj.glint.spectrum
    if spec.wave_scale_min >= spec.wave_scale_max:
        found.append("Spectrum: the smallest wave must be shorter than the largest")
    return found


def camera_matrices(scene, depsgraph=None):
    """(view, projection, width, height) of the scene camera at its render resolution."""
    cam = scene.camera
    if cam is None:
        raise GlintInputError(f"Scene '{scene.name}' has no camera; add one and make it active")
    pct = scene.render.resolution_percentage / 100.0
    width = max(1, int(scene.render.resolution_x * pct))
    height = max(1, int(scene.render.resolution_y * pct))
    import bpy  # only here: the rest of this module is plain data access
    if cam.type == "CAMERA":
        for name in ("lens", "ortho_scale", "sensor_width", "sensor_height", "shift_x",
                     "shift_y", "clip_start", "clip_end"):
            _finite(float(getattr(cam.data, name)), f"Camera '{cam.name}': {name}")
    check_rotation(cam, f"Camera '{cam.name}'")
    world = _finite_matrix(cam.matrix_world, f"Camera '{cam.name}': transform")
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    projection = np.array(cam.calc_matrix_camera(depsgraph, x=width, y=height,
                                                 scale_x=scene.render.pixel_aspect_x,
                                                 scale_y=scene.render.pixel_aspect_y))
    if not np.all(np.isfinite(projection)):
        raise GlintInputError(f"Camera '{cam.name}': its projection is not finite")
    view = np.linalg.inv(world)
    return view, projection, width, height


def render_border(scene, width: int, height: int):
    """The render border as Cycles takes it: (x0, y0, x1, y1) pixels from the bottom left,
    the ends exclusive (each edge ``int(border * size)``, as Blender rounds), and whether
    the image is cropped to it; None when the border is off or holds the whole frame."""
    render = scene.render
    if not render.use_border:
        return None
    edges = [float(getattr(render, f"border_{n}")) for n in ("min_x", "min_y", "max_x",
                                                             "max_y")]
    for value, name in zip(edges, ("min_x", "min_y", "max_x", "max_y"), strict=True):
        _finite(value, f"scene '{scene.name}': border_{name}")
    x0, y0 = int(edges[0] * width), int(edges[1] * height)
    x1, y1 = int(edges[2] * width), int(edges[3] * height)
    if x1 <= x0 or y1 <= y0:
        raise GlintInputError(f"scene '{scene.name}': the render border holds no pixel "
                              f"({x1 - x0} x {y1 - y0}); widen it or turn it off")
    if (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return (x0, y0, x1, y1), bool(render.use_crop_to_border)
