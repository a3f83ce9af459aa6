"""The scene's World as a prefiltered environment map, built once per World change.

Any World works because Cycles itself evaluates it: a World-only scene seen by
an equirectangular panorama camera (Blender's lat-long convention, the one
``core.environment`` uses) renders the World's radiance in every direction, a
Sky Texture or an HDRI as much as a node graph.  A World of one colour (no
nodes, or a Background node with nothing linked) skips the render.

The map is cached under a key of everything that shapes the World (its nodes,
their settings and links, images, the capture size), so a bake renders it once
and the viewport rebuilds it only after an edit, never from inside a draw
callback.  The viewport's rebuild runs in a background Blender (``Capture``): the
World is written to a scratch library, captured and prefiltered there, and the
map comes back as arrays, so an edit never holds up the UI; until it is back
the viewport keeps the last map.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import bpy
import numpy as np

from .core import environment

# the World maps built, oldest first: a World as each view layer shows it (the sun discs
# Glint draws are left out), its last edits and another scene's
MAPS_KEPT = 4
_CACHE: dict[str, environment.EnvMap] = {}
# scene name -> (key, sun discs left out) of the map a timer will build
_PENDING: dict[str, tuple[str, tuple[str, ...]]] = {}


def _plain(value):
    """A node setting or socket value as something hashable and stable."""
    if value is None or isinstance(value, (int, float, str, bool)):
        return value
    if isinstance(value, bpy.types.Image):
        return (value.name, value.filepath, value.is_dirty, tuple(value.size))
    if isinstance(value, bpy.types.ID):
        return value.name
    try:
        return tuple(value)
    except TypeError:
        return repr(value)


def _node_state(node):
    props = []
    for prop in node.bl_rna.properties:
        if prop.is_readonly or prop.identifier in {"name", "label", "location", "width",
                                                    "height", "select", "color"}:
            continue
        props.append((prop.identifier, _plain(getattr(node, prop.identifier, None))))
    mapping = getattr(node, "texture_mapping", None)
    if mapping is not None:  # a texture node's own rotation of an HDRI
        props.append(("mapping", tuple(mapping.translation), tuple(mapping.rotation),
                      tuple(mapping.scale), mapping.vector_type))
    image = getattr(node, "image", None)
    if image is not None:  # an image edited in place keeps its name: hash what it shows
        props.append(("image.colorspace", image.colorspace_settings.name))
    inputs = [(s.identifier, _plain(getattr(s, "default_value", None)))
              for s in node.inputs if not s.is_linked]
    return node.bl_idname, node.name, node.mute, props, inputs


def uses_nodes(world) -> bool:
    """Whether the World's node tree gives its radiance (before Blender 5.0 a World with
    Use Nodes off shows its plain colour, though its tree remains)."""
    if bpy.app.version >= (5, 0, 0):  # always nodes; use_nodes is deprecated there
        return world.node_tree is not None
    return world.node_tree is not None and world.use_nodes


# Sky Texture types that draw a sun disc (NISHITA: Blender 4.x; the others: 5.x)
DISC_SKIES = {"NISHITA", "SINGLE_SCATTERING", "MULTIPLE_SCATTERING"}


def sky_discs(world) -> list:
    """(node name, unit direction towards the disc, its angular diameter) of each Sky
    Texture of the World that draws a sun disc, as Cycles places it: ``sun_rotation``
    turns it from +Y towards +X, ``sun_elevation`` lifts it from the horizon.  A sky whose
    vector input or mapping moves it is left out: its disc is not where these say."""
    if world is None or not uses_nodes(world):
        return []
    discs = []
    for node in world.node_tree.nodes:
        if (node.bl_idname != "ShaderNodeTexSky" or node.mute or not node.sun_disc
                or node.sky_type not in DISC_SKIES or any(s.is_linked for s in node.inputs)):
            continue
        mapping = node.texture_mapping
        if (tuple(mapping.rotation) != (0.0, 0.0, 0.0) or tuple(mapping.scale) != (1, 1, 1)
                or mapping.vector_type not in {"POINT", "TEXTURE"}):
            continue
        e, r = float(node.sun_elevation), float(node.sun_rotation)
        direction = np.array([math.cos(e) * math.sin(r), math.cos(e) * math.cos(r),
                              math.sin(e)])
        discs.append((node.name, direction, float(node.sun_size)))
    return discs


def drawn_sun_discs(scene, render: bool = False, view_layer=None) -> tuple[str, ...]:
    """The Sky Texture nodes whose sun disc is a sun lamp that Glint draws (the light of
    an ocean shown in ``view_layer``'s 3D views, or that renders in it; default the
    scene's first): that disc is left out of the World's capture, so that the sun is
    counted once, by the glint.  A disc matches a lamp when the two disks overlap (their
    centres closer than the sum of their radii)."""
    from . import scene as glint_scene
    discs = sky_discs(scene.world)
    if not discs:
        return ()
    suns = []
    for ocean in glint_scene.visible_oceans(scene, view_layer, render):
        try:
            light = glint_scene.find_light(ocean, scene, view_layer, render)
        except glint_scene.GlintInputError:
            continue  # the panel and the bake report it
        if light.data.type == "SUN":
            axis = np.array(light.matrix_world.to_3x3().col[2], np.float64)
            norm = np.linalg.norm(axis)
            if norm > 0 and np.isfinite(norm):
                suns.append((axis / norm, float(light.data.angle)))
    return tuple(sorted(
        name for name, direction, size in discs
        if any(math.acos(min(1.0, float(direction @ axis))) < 0.5 * (size + angle)
               for axis, angle in suns)))


def world_key(world, height: int, discs_off=()) -> str:
    """A digest of everything that changes the World's radiance, the capture size and the
    sun discs left out (``drawn_sun_discs``)."""
    state = [height, tuple(discs_off)]
    if world is None:
        state.append(None)
    elif not uses_nodes(world):
        state.append(tuple(world.color))
    else:
        tree = world.node_tree
        state.append([_node_state(n) for n in sorted(tree.nodes, key=lambda n: n.name)])
        state.append(sorted((lk.from_node.name, lk.from_socket.identifier, lk.to_node.name,
                             lk.to_socket.identifier) for lk in tree.links))
    return hashlib.sha1(repr(state).encode()).hexdigest()


def constant_color(world):
    """The World's radiance when it is one colour everywhere, else None."""
    if world is None:
        return (0.0, 0.0, 0.0)
    if not uses_nodes(world):
        return tuple(world.color)
    outputs = [n for n in world.node_tree.nodes
               if n.bl_idname == "ShaderNodeOutputWorld" and n.is_active_output]
    if not outputs or not outputs[0].inputs["Surface"].is_linked:
        return (0.0, 0.0, 0.0)
    source = outputs[0].inputs["Surface"].links[0].from_node
    if source.bl_idname != "ShaderNodeBackground" or source.mute:
        return None
    color, strength = source.inputs["Color"], source.inputs["Strength"]
    if color.is_linked or strength.is_linked:
        return None
    return tuple(strength.default_value * c for c in tuple(color.default_value)[:3])


def linear_cycles(scene, samples: int) -> None:
    """Cycles on the CPU writing scene-linear float EXRs: no denoiser, no adaptive stop,
    a 1-pixel box filter, an opaque film and no view transform."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.pixel_filter_type = "BOX"
    scene.cycles.filter_width = 1.0
    scene.render.film_transparent = False
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0


def read_float_image(path: str) -> np.ndarray:
    """An EXR's (rows, columns, 3) float pixels, read by Blender itself, so that the
    viewport's World capture does not need the OpenEXR module."""
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        pixels = np.empty(width * height * image.channels, np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(height, width, image.channels)[..., :3].astype(np.float64)
    finally:
        bpy.data.images.remove(image)


def capture(world, height: int = 256, samples: int = 16, discs_off=()) -> np.ndarray:
    """The World's radiance as a (height, 2 height, 3) lat-long image, rendered by Cycles,
    with the sun discs of the Sky Texture nodes named in ``discs_off`` switched off for
    the while (``drawn_sun_discs``)."""
    switched = []  # (node, its own setting): whatever happens, each gets its own back
    scene = cam_data = cam = folder = None
    try:
        for name in discs_off:
            node = world.node_tree.nodes[name]
            switched.append((node, node.sun_disc))
            node.sun_disc = False
        scene = bpy.data.scenes.new("GlintWorldCapture")
        cam_data = bpy.data.cameras.new("GlintWorldCapture")
        cam = bpy.data.objects.new("GlintWorldCapture", cam_data)
        folder = tempfile.mkdtemp(prefix="glint_world_")
        cam_data.type = "PANO"
        # the camera's own setting since Blender 4.0; Cycles' before
        pano = cam_data if hasattr(cam_data, "panorama_type") else cam_data.cycles
        pano.panorama_type = "EQUIRECTANGULAR"
        # the panorama's centre column looks along +X, its top row at +Z
        cam.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)
        scene.collection.objects.link(cam)
        scene.camera = cam
        scene.world = world
        linear_cycles(scene, samples)
        scene.render.resolution_x, scene.render.resolution_y = 2 * height, height
        scene.render.resolution_percentage = 100
        bpy.ops.render.render(scene=scene.name)
        path = os.path.join(folder, "world.exr")
        bpy.data.images["Render Result"].save_render(path, scene=scene)
        return read_float_image(path)[::-1]  # Blender's rows are bottom-first
    finally:  # the user's settings first, before any clean-up that might fail
        for node, own in switched:
            node.sun_disc = own
        if scene is not None:
            bpy.data.scenes.remove(scene)
        if cam is not None:
            bpy.data.objects.remove(cam)
        if cam_data is not None:
            bpy.data.cameras.remove(cam_data)
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)


def build(world, height: int = 256, discs_off=()) -> environment.EnvMap:
    from .scene import GlintInputError
    color = constant_color(world)
    if color is not None:
        return environment.constant(color)
    try:
        latlong = capture(world, height, discs_off=discs_off)
    except (RuntimeError, OSError) as err:  # no Cycles in this build, a full disk...
        raise GlintInputError(f"could not capture the World '{world.name}' with Cycles: "
                              f"{err}") from err
    try:
        return environment.prefilter(latlong)
    except ValueError as err:
        raise GlintInputError(f"World '{world.name}': {err}") from err


def is_cached(scene, height: int | None = None, render: bool = True,
              view_layer=None) -> bool:
    """Whether the scene World's map is built (``environment_map`` returns at once)."""
    height = int(scene.glint.environment_resolution) if height is None else height
    return world_key(scene.world, height,
                     drawn_sun_discs(scene, render, view_layer)) in _CACHE


def _keep(key: str, env: environment.EnvMap) -> environment.EnvMap:
    """Cache a map, the oldest one leaving beyond ``MAPS_KEPT`` (the maps are megabytes)."""
    _CACHE.pop(key, None)
    _CACHE[key] = env
    while len(_CACHE) > MAPS_KEPT:
        del _CACHE[next(iter(_CACHE))]
    return env


def _cached_build(world, height: int, discs_off) -> environment.EnvMap:
    key = world_key(world, height, discs_off)
    return _CACHE[key] if key in _CACHE else _keep(key, build(world, height, discs_off))


def environment_map(scene, height: int | None = None, render: bool = True,
                    view_layer=None) -> environment.EnvMap:
    """The scene World's prefiltered map, built now if it is not cached (bake, tests);
    ``height`` defaults to the scene's World Map setting.  The sun discs that Glint draws
    as the glint of a lamp that renders in ``view_layer`` (``render``; else one shown in
    its 3D views; default the scene's first view layer) are left out."""
    height = int(scene.glint.environment_resolution) if height is None else height
    return _cached_build(scene.world, height, drawn_sun_discs(scene, render, view_layer))


def viewport_map(scene, view_layer=None) -> environment.EnvMap:
    """The map for drawing ``view_layer`` (default the scene's first): the cached one, a
    one-colour World at once, or else the last map (the first time: the World's viewport
    colour) while a background Blender captures the new one (a Cycles render cannot run
    inside a draw, and would hold up the UI for seconds on the main thread)."""
    height = int(scene.glint.environment_resolution)
    discs_off = drawn_sun_discs(scene, view_layer=view_layer)
    key = world_key(scene.world, height, discs_off)
    if key in _CACHE:
        return _CACHE[key]
    color = constant_color(scene.world)
    if color is not None:
        return _cached_build(scene.world, height, discs_off)
    if _PENDING.get(scene.name, (None,))[0] != key:
        _PENDING[scene.name] = (key, discs_off)
        bpy.app.timers.register(lambda name=scene.name: _capture_later(name),
                                first_interval=0.0)
    last = next(reversed(_CACHE.values()), None)  # the newest
    return last if last is not None else environment.constant(tuple(scene.world.color))


# Run by a background Blender (or a Python with the bpy module): this add-on's own
# capture and prefilter, on the World read from a scratch library; the map is
# written as arrays, complete or not at all.
CAPTURE_SCRIPT = """
import importlib, os, sys
import bpy
root, numpy_root, package, blend, name, height, discs, out = sys.argv[sys.argv.index("--") + 1:]
sys.path[:0] = [root, numpy_root]
import numpy as np
world = importlib.import_module(package + ".world")
environment = importlib.import_module(package + ".core.environment")
with bpy.data.libraries.load(blend) as (_, into):
    into.worlds = [name]
discs_off = [n for n in discs.split("\t") if n]
env = environment.prefilter(world.capture(into.worlds[0], int(height), discs_off=discs_off))
np.save(out + ".atlas.npy", env.atlas)
np.save(out + ".irradiance.npy", env.irradiance)
with open(out + ".tmp", "w") as handle:
    handle.write(str(env.levels))
os.replace(out + ".tmp", out)
"""


def capture_command(args) -> list[str]:
    """The command that runs ``CAPTURE_SCRIPT``: this Blender in the background, or this
    Python where Blender is a module (``bpy.app.binary_path`` is then empty)."""
    if bpy.app.binary_path:
        return [bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1",
                "--python-expr", CAPTURE_SCRIPT, "--", *args]
    return [sys.executable, "-c", CAPTURE_SCRIPT, "--", *args]


def _self_contained(world) -> bool:
    """Whether a scratch library holds everything the World shows: an image generated or
    edited in this session and never saved exists only here."""
    for node in world.node_tree.nodes:
        image = getattr(node, "image", None)
        if image is not None and image.packed_file is None and (
                image.is_dirty or image.source == "GENERATED" or not image.filepath):
            return False
    return True


class Capture:
    """One World captured by a background process, polled from a timer."""

    def __init__(self, world, height: int, key: str, discs_off=()):
        self.key = key
        self.folder = Path(tempfile.mkdtemp(prefix="glint_world_"))
        blend, self.out = self.folder / "world.blend", self.folder / "map"
        package = Path(__file__).resolve().parent
        # numpy where this process found it (a Blender with no numpy of its own)
        numpy_root = Path(np.__file__).resolve().parent.parent
        args = [str(package.parent), str(numpy_root), package.name, str(blend), world.name,
                str(height), "\t".join(discs_off), str(self.out)]
        # its output goes to a file: a pipe nobody reads while it runs would fill and stall it
        self.log = self.folder / "log.txt"
        try:
            bpy.data.libraries.write(str(blend), {world}, path_remap="ABSOLUTE",
                                     fake_user=True)
            with open(self.log, "w") as log:
                self.process = subprocess.Popen(capture_command(args), stdout=log,
                                                stderr=subprocess.STDOUT)
        except BaseException:  # nothing started: no scratch folder left behind
            shutil.rmtree(self.folder, ignore_errors=True)
            raise

    def result(self) -> environment.EnvMap | None:
        """The map once the process is done (None while it runs); GlintInputError if it
        failed."""
        from .scene import GlintInputError
        if self.process.poll() is None:
            return None
        try:
            if self.process.returncode != 0 or not self.out.exists():
                lines = [li for li in self.log.read_text(errors="replace").splitlines()
                         if li.strip() and not li.startswith("Blender quit")]
                raise GlintInputError(f"the background capture failed ("
                                      f"{lines[-1] if lines else self.process.returncode})")
            return environment.EnvMap(np.load(f"{self.out}.atlas.npy"),
                                      int(self.out.read_text()),
                                      np.load(f"{self.out}.irradiance.npy"))
        finally:
            shutil.rmtree(self.folder, ignore_errors=True)

    def cancel(self):
        self.process.kill()
        self.process.wait()
        shutil.rmtree(self.folder, ignore_errors=True)


_JOBS: dict[str, Capture] = {}  # scene name -> its running capture


def _capture_later(scene_name):
    """Start the scene World's capture in the background (one a scene: a newer edit
    replaces a capture still running), or capture here where a library cannot hold it."""
    scene = bpy.data.scenes.get(scene_name)
    key, discs_off = _PENDING.get(scene_name, (None, ()))
    if scene is None or key is None or key in _CACHE:
        _PENDING.pop(scene_name, None)
        return None
    running = _JOBS.get(scene_name)
    if running is not None and running.key == key:
        return None
    if running is not None:
        running.cancel()
    if not _self_contained(scene.world):
        return _build_later(scene_name)
    try:
        _JOBS[scene_name] = Capture(scene.world, int(scene.glint.environment_resolution), key,
                                    discs_off)
    except (OSError, RuntimeError) as err:  # no scratch folder, no process
        from .status import report_viewport_error
        report_viewport_error(f"Glint could not capture the World: {err}")
        _PENDING.pop(scene_name, None)
        return None
    if not bpy.app.timers.is_registered(poll_captures):
        bpy.app.timers.register(poll_captures, first_interval=0.1)
    return None


def poll_captures():
    """Collect finished captures (a timer, every 0.1 s while any runs)."""
    from .status import report_viewport_error, tag_redraw
    for scene_name, job in list(_JOBS.items()):
        try:
            env = job.result()
        except Exception as err:  # a timer must not raise into Blender's event loop
            # the key stays pending: the same World is not captured again until edited
            report_viewport_error(f"Glint could not capture the World: {err}")
        else:
            if env is None:
                continue
            _keep(job.key, env)
            if _PENDING.get(scene_name, (None,))[0] == job.key:
                _PENDING.pop(scene_name)
        del _JOBS[scene_name]
        tag_redraw()
    return 0.1 if _JOBS else None


def _build_later(scene_name):
    _key, discs_off = _PENDING.pop(scene_name, (None, ()))
    scene = bpy.data.scenes.get(scene_name)
    if scene is not None:
        try:
            _cached_build(scene.world, int(scene.glint.environment_resolution), discs_off)
        except Exception as err:  # a timer must not raise into Blender's event loop
            from .status import report_viewport_error
            report_viewport_error(f"Glint could not capture the World: {err}")
        from .status import tag_redraw
        tag_redraw()
    return None


def free():
    for job in _JOBS.values():
        job.cancel()
    _JOBS.clear()
    _CACHE.clear()
    _PENDING.clear()
