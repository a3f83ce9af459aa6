"""What a bake writes, as Blender and a pipeline see it: Blender's multilayer naming, the
render border, the EXR codec, the frame written beside the next one's render, the first
seconds' messages, and a disk that takes no more."""

import resource
import signal

import bpy
import numpy as np
import OpenEXR
import pytest

from addon import bake, exr
from tests.bake.cycles_ref import render_alpha
from tests.support.blender import (
    CHANNELS,
    build_blend,
    read_bake,
    run_cli,
    sky_world,
    wavy_sea,
)


@pytest.fixture
def sea(registered, gpu_ready):
    scene, ocean, light, cam = wavy_sea((64, 36), 8)
    scene.world = sky_world()
    return scene, ocean, light, cam


def compositor_outputs(path):
    """(the layer, the output sockets) of a Compositor Image node showing the file."""
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        image.reload()
        scene = bpy.context.scene
        if hasattr(scene, "compositing_node_group"):  # Blender 5
            tree = bpy.data.node_groups.new("GlintCheck", "CompositorNodeTree")
        else:  # Blender 4.2
            scene.use_nodes = True
            tree = scene.node_tree
        node = tree.nodes.new("CompositorNodeImage")
        node.image = image
        outputs = [o.name for o in node.outputs if o.enabled]
        return image.type, node.layer, outputs
    finally:
        bpy.data.images.remove(image)


def test_the_compositor_shows_the_passes_by_blenders_names(sea, tmp_path):
    """The Image node lists each pass under the view layer's name, and its Combined is
    everything Glint draws, with the ocean's coverage as Alpha."""
    scene = sea[0]
    result = bake.bake(scene, [240], str(tmp_path / "c_####.exr"), report=lambda _: None)
    path = result.written[0]
    kind, layer, outputs = compositor_outputs(path)
    assert kind == "MULTILAYER" and layer == scene.view_layers[0].name == "ViewLayer"
    assert outputs[:3] == ["Combined", "Alpha", "Depth"], outputs
    assert set(outputs) == {"Combined", "Alpha", "Depth", "Glint", "GlintCoverage",
                            "GlintVariance", "Env", "Water"}
    channels, _ = read_bake(path)
    assert set(channels) == CHANNELS
    for c in "RGB":
        np.testing.assert_allclose(channels[f"Combined.{c}"], channels[f"Glint.{c}"]
                                   + channels[f"Env.{c}"] + channels[f"Water.{c}"],
                                   rtol=1e-5, atol=1e-7)
    assert channels["Combined.A"].sum() > 0.3 * channels["Combined.A"].size


def cycles_alpha(scene):
    """Cycles' alpha of the scene as it is set (one sample): where its render border leaves
    pixels, and the image's size."""
    render = scene.render
    saved = (render.engine, render.filepath)
    render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.device = 1, "CPU"
    try:
        return render_alpha(scene, "glint_border")
    finally:
        render.engine, render.filepath = saved


@pytest.mark.parametrize("crop", [False, True])
def test_the_render_border_is_followed_as_cycles_follows_it(sea, tmp_path, crop):
    scene = sea[0]
    render = scene.render
    full = bake.render_frame(bake.frame_inputs(scene, 240), "gpu")
    render.use_border, render.use_crop_to_border = True, crop
    # below the horizon (the sea fills it), edges between pixels as Blender rounds them
    render.border_min_x, render.border_max_x = 0.1, 0.63
    render.border_min_y, render.border_max_y = 0.05, 0.41
    scene.render.image_settings.file_format = "OPEN_EXR"
    cycles = cycles_alpha(scene) > 0.5
    path = bake.bake(scene, [240], str(tmp_path / f"b{int(crop)}_####.exr"),
                     report=lambda _: None).written[0]
    channels, header = read_bake(path)
    glint = channels["Combined.A"] > 0.5
    assert glint.shape == cycles.shape == ((13, 34) if crop else (36, 64))
    np.testing.assert_array_equal(glint, cycles)
    # the same pixels as the whole frame's, rendered alone (to float32 rounding: another
    # projection matrix; a lit pixel's cell counts are a ceiling, and its half-arcs short,
    # so a few move more: measured 6 of 1,326 values, by up to 1.2 %); x from
    # int(0.1 * 64) = 6 to int(0.63 * 64) = 40, y 1 to 14
    inside = full["combined"][1:14, 6:40]
    window = (slice(0, 13), slice(0, 34)) if crop else (slice(1, 14), slice(6, 40))
    assert inside.max() > 10.0  # the glint is in the border
    np.testing.assert_allclose(np.stack([channels[f"Combined.{c}"] for c in "RGB"], -1)[window],
                               inside, rtol=2e-2, atol=3e-3 * inside.max())
    if not crop:
        outside = np.ones((36, 64), bool)
        outside[window] = False
        assert not channels["Combined.A"][outside].any()
        assert (channels["Depth.Z"][outside] == bake.BACKGROUND_Z).all()
    # another border is another image: not "up to date"
    render.border_max_x = 0.7
    assert bake.bake(scene, [240], str(tmp_path / f"b{int(crop)}_####.exr"),
                     report=lambda _: None).written == [path]
    assert header["glint.frame"] == "240"


def test_a_border_without_pixels_is_refused(sea, tmp_path):
    scene = sea[0]
    scene.render.use_border = True
    scene.render.border_min_x, scene.render.border_max_x = 0.5, 0.51  # under one pixel
    with pytest.raises(bake.GlintInputError, match="render border holds no pixel"):
        bake.bake(scene, [240], str(tmp_path / "e_####.exr"), report=lambda _: None)
    assert not list(tmp_path.iterdir())


def test_each_codec_is_blenders_and_the_lossless_ones_keep_every_value(sea, tmp_path):
    scene = sea[0]
    kept = {}
    for codec in ("ZIP", "RLE", "PIZ", "NONE", "DWAA"):
        path = bake.bake(scene, [240], str(tmp_path / f"{codec}_####.exr"), codec=codec,
                         report=lambda _: None).written[0]
        with OpenEXR.File(str(path), header_only=True) as raw:
            assert raw.header()["compression"] == getattr(OpenEXR, exr.CODECS[codec][0])
            assert raw.header()["glint.codec"] == codec
        kept[codec] = read_bake(path)[0]
    for codec in ("RLE", "PIZ", "NONE"):
        for name, value in kept["ZIP"].items():
            np.testing.assert_array_equal(kept[codec][name], value, err_msg=f"{codec} {name}")
    # DWAA is lossy: close, not equal
    assert any(not np.array_equal(kept["DWAA"][n], v) for n, v in kept["ZIP"].items())
    # another codec is another file: rewritten, not "up to date"
    path = tmp_path / "ZIP_0240.exr"
    again = bake.bake(scene, [240], str(tmp_path / "ZIP_####.exr"), codec="RLE",
                      report=lambda _: None)
    assert again.written == [path] and exr.read_header(path)["glint.codec"] == "RLE"
    with pytest.raises(bake.GlintInputError, match="unknown EXR codec"):
        bake.bake(scene, [240], str(tmp_path / "x_####.exr"), codec="JPEG")


def test_a_frame_is_written_beside_the_next_render_and_a_cancel_keeps_it(sea, tmp_path):
    scene = sea[0]
    lines = []
    result = bake.BakeResult()
    steps = bake.bake_steps(scene, [238, 239, 240], str(tmp_path / "w_####.exr"),
                            report=lines.append, result=result)
    assert next(steps) == 238
    assert next(steps) == 239  # frame 238's file is complete once 239 is rendered
    assert result.written == [tmp_path / "w_0238.exr"]
    steps.close()  # a cancel: the frame in flight is finished, nothing is half-written
    assert result.written == [tmp_path / "w_0238.exr", tmp_path / "w_0239.exr"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w_0238.exr", "w_0239.exr"]
    for path in result.written:
        assert read_bake(path)[1]["glint.frame"] == path.stem[-3:]
    assert [s.keys() for s in result.seconds] == [{"inputs", "render", "write"}] * 2
    frames = [li for li in lines if li.startswith("frame")]
    assert frames[0].startswith("frame 238 (1/3): render") and "ETA" in frames[0]
    starts = [li for li in lines if li.startswith("start-up")]
    assert lines.index(starts[-1]) < lines.index(frames[0])
    assert any("capturing the World 'Sky'" in li for li in starts)
    assert any("rendering on" in li for li in starts)


def test_the_start_up_says_when_it_computes_the_table(tmp_path):
    from addon.core import table
    shape = (4, 9, 17)
    assert not table.is_cached(shape, tmp_path)
    table.load_table(shape, tmp_path)
    table._MEMO.pop(shape)
    assert table.is_cached(shape, tmp_path)


def limited_file_size(limit):
    """A child process whose files cannot grow past ``limit`` bytes: a disk that is full
    (its writes fail with EFBIG instead of the signal)."""
    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_a_full_disk_gives_one_line_and_leaves_nothing(tmp_path):
    blend = build_blend(tmp_path / "sea.blend")
    out = tmp_path / "frames"
    done = run_cli("bake", blend, "--frames", "1-2", "--out", out / "f_####.exr",
                   preexec_fn=limited_file_size(20_000))
    assert done.returncode == 2, done.stderr
    lines = [li for li in done.stderr.splitlines() if not li.startswith("EGL Error")]  # Mesa's
    assert len(lines) == 1 and "Traceback" not in done.stderr
    assert lines[0].startswith(f"glint: error: cannot write {out / 'f_0001.exr'}: ")
    assert "File too large" in lines[0]
    assert not list(out.iterdir())  # no frame, no temporary


def test_an_output_that_takes_no_files_is_refused_before_any_render(tmp_path):
    blend = build_blend(tmp_path / "sea.blend")
    done = run_cli("bake", blend, "--frames", "1", "--out", "/proc/glint_####.exr")
    assert done.returncode == 2
    assert [li for li in done.stderr.splitlines() if not li.startswith("EGL Error")] == [
        "glint: error: cannot write to /proc; choose another output"]
    assert "start-up" not in done.stdout
