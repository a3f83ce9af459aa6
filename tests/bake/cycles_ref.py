"""Cycles as an independent reference for the bake's units.

The same flat ocean becomes a Cycles mirror: a Glossy BSDF at roughness 0
whose shading normal is a math-node graph of the same sines, times the exact
Fresnel term of water, under the same light, averaged over subframes of the
shutter interval with a 1-pixel box filter.
"""

import bpy
import numpy as np

from addon.world import linear_cycles


def _math(nodes, links, op, a, b=None):
    node = nodes.new("ShaderNodeMath")
    node.operation = op
    for slot, value in ((0, a), (1, b)):
        if value is None:
            continue
        if isinstance(value, (int, float)):
            node.inputs[slot].default_value = float(value)
        else:
            links.new(value, node.inputs[slot])
    return node.outputs[0]


def mirror_material(waves, origin_phase_node_value, fresnel=True):
    """A material whose normal is normalize(-dh/dx, -dh/dy, 1) of ``waves`` at a time.

    Returns (material, time-offset setter): the phase of wave i is
    k.x - w_i t + phi_i, with ``t`` set per subframe through a Value node.
    """
    mat = bpy.data.materials.new("GlintCyclesMirror")
    if mat.node_tree is None:  # Blender 4.x; 5.x gives every new material its nodes
        mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    geo = nodes.new("ShaderNodeNewGeometry")
    sep = nodes.new("ShaderNodeSeparateXYZ")
    links.new(geo.outputs["Position"], sep.inputs[0])
    time = nodes.new("ShaderNodeValue")
    time.outputs[0].default_value = origin_phase_node_value
    sx = sy = None
    for kx, ky, om, a, ph in zip(waves.k[:, 0], waves.k[:, 1], waves.omega, waves.amplitude,
                                 waves.phase, strict=True):
        phase = _math(nodes, links, "ADD", _math(nodes, links, "MULTIPLY", sep.outputs[0], kx),
                      _math(nodes, links, "MULTIPLY", sep.outputs[1], ky))
        phase = _math(nodes, links, "ADD", phase, _math(nodes, links, "MULTIPLY", time.outputs[0],
                                                        -om))
        cos = _math(nodes, links, "COSINE", _math(nodes, links, "ADD", phase, float(ph)))
        tx = _math(nodes, links, "MULTIPLY", cos, float(a * kx))
        ty = _math(nodes, links, "MULTIPLY", cos, float(a * ky))
        sx = tx if sx is None else _math(nodes, links, "ADD", sx, tx)
        sy = ty if sy is None else _math(nodes, links, "ADD", sy, ty)
    comb = nodes.new("ShaderNodeCombineXYZ")
    links.new(_math(nodes, links, "MULTIPLY", sx, -1.0), comb.inputs[0])
    links.new(_math(nodes, links, "MULTIPLY", sy, -1.0), comb.inputs[1])
    comb.inputs[2].default_value = 1.0
    norm = nodes.new("ShaderNodeVectorMath")
    norm.operation = "NORMALIZE"
    links.new(comb.outputs[0], norm.inputs[0])
    glossy = nodes.new("ShaderNodeBsdfGlossy")
    glossy.distribution = "GGX"
    glossy.inputs["Roughness"].default_value = 0.0
    glossy.inputs["Color"].default_value = (1, 1, 1, 1)
    links.new(norm.outputs[0], glossy.inputs["Normal"])
    fresnel_node = nodes.new("ShaderNodeFresnel")
    fresnel_node.inputs["IOR"].default_value = 1.333
    links.new(norm.outputs[0], fresnel_node.inputs["Normal"])
    black = nodes.new("ShaderNodeBsdfTransparent")
    black.inputs[0].default_value = (0, 0, 0, 1)
    mix = nodes.new("ShaderNodeMixShader")
    links.new(fresnel_node.outputs[0], mix.inputs[0])
    links.new(black.outputs[0], mix.inputs[1])
    links.new(glossy.outputs[0], mix.inputs[2])
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new((mix if fresnel else glossy).outputs[0], out.inputs["Surface"])
    return mat, time


def render_cycles(scene, ocean, waves, t0, t1, subframes=8, samples=256, fresnel=True,
                  world=None):
    """Mean of ``subframes`` Cycles renders across [t0, t1]: (H, W, 3), bottom row first.
    The World is black unless ``world`` is given (then lights are switched off)."""
    mat, time = mirror_material(waves, t0, fresnel)
    ocean.data.materials.clear()
    ocean.data.materials.append(mat)
    linear_cycles(scene, samples)
    scene.cycles.max_bounces = 1
    if world is None:
        world = bpy.data.worlds.new("Black")
        if world.node_tree is None:
            world.use_nodes = True
        world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    else:
        for obj in scene.objects:
            if obj.type == "LIGHT":
                obj.hide_render = True
    scene.world = world
    for obj in scene.objects:
        if obj.type == "LIGHT":
            obj.visible_camera = False
    width = int(scene.render.resolution_x * scene.render.resolution_percentage / 100)
    height = int(scene.render.resolution_y * scene.render.resolution_percentage / 100)
    total = np.zeros((height, width, 3))
    for j in range(subframes):
        time.outputs[0].default_value = t0 + (t1 - t0) * (j + 0.5) / subframes
        scene.cycles.seed = j
        bpy.ops.render.render()
        result = bpy.data.images["Render Result"]
        # the Render Result only exposes pixels once saved or through a viewer;
        # read it through a float copy
        path = bpy.app.tempdir + f"glint_cycles_{j}.exr"
        result.save_render(path)
        img = bpy.data.images.load(path)
        px = np.array(img.pixels[:], np.float64).reshape(height, width, 4)[..., :3]
        bpy.data.images.remove(img)
        total += px
    return total / subframes


def render_alpha(scene, name="glint_alpha"):
    """Cycles' alpha of ``scene`` as its render settings stand, through a transparent film
    (its own setting restored after): (H, W), bottom row first, at the size Cycles wrote
    (a cropped render border gives a smaller image)."""
    saved = scene.render.film_transparent
    scene.render.film_transparent = True
    try:
        bpy.ops.render.render(scene=scene.name)
        path = bpy.app.tempdir + f"{name}.exr"
        bpy.data.images["Render Result"].save_render(path, scene=scene)
        image = bpy.data.images.load(path, check_existing=False)
        w, h = image.size
        px = np.empty(w * h * 4, np.float32)
        image.pixels.foreach_get(px)
        bpy.data.images.remove(image)
        return px.reshape(h, w, 4)[..., 3].astype(np.float64)
    finally:
        scene.render.film_transparent = saved
