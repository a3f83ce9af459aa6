"""The bake through its real command line: files, channels, headers, resumption, errors."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import OpenEXR
import pytest

from addon import __version__, cli, exr
from addon.bake import output_path, parse_frames
from addon.scene import GlintInputError
from tests.support.blender import CHANNELS, ROOT, build_blend, read_bake, run_cli


def test_bake_writes_every_frame_with_its_channels_and_header(blend, tmp_path):
    out = run_cli("bake", blend, "--frames", "2-3", "--out", tmp_path / "f_####.exr")
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stdout + out.stderr
    lines = [li for li in out.stdout.splitlines() if li.startswith("frame ")]
    assert len(lines) == 2 and all("render" in li and "write" in li and "ETA" in li
                                   for li in lines)
    for frame in (2, 3):
        path = tmp_path / f"f_{frame:04d}.exr"
        channels, header = read_bake(path)
        assert set(channels) == CHANNELS
        assert channels["Glint.R"].shape == (36, 64) and channels["Glint.R"].dtype == np.float32
        assert header["glint.version"] == __version__ and header["glint.frame"] == str(frame)
        assert header["glint.backend"] == "gpu" and len(header["glint.hash"]) == 64
        assert float(header["glint.t0"]) == pytest.approx((frame - 1) / 24)
        assert float(header["glint.t1"]) == pytest.approx(frame / 24)
        cov = channels["GlintCoverage.X"]
        assert 0 <= cov.min() and cov.max() <= 1 and cov.sum() > 0.05
        assert (channels["Combined.A"] >= 0).all() and (channels["Combined.A"] <= 1).all()
        assert (channels["Depth.Z"][channels["Combined.A"] == 0] == 1e10).all()
        # the water passes: the World's blue sky in the sea, the body's colour, their sum
        sea = channels["Combined.A"] > 0
        assert (channels["Env.B"][sea] > channels["Env.R"][sea]).mean() > 0.9
        assert (channels["Water.B"][sea] > 0).mean() > 0.95  # 0 where Fresnel is 1
        for c in "RGB":
            np.testing.assert_allclose(channels[f"Combined.{c}"], channels[f"Glint.{c}"]
                                       + channels[f"Env.{c}"] + channels[f"Water.{c}"],
                                       rtol=1e-5, atol=1e-7)
        np.testing.assert_array_equal(channels["Combined.A"], channels["Glint.A"])
        with OpenEXR.File(str(path)) as raw:
            assert raw.header()["compression"] == OpenEXR.ZIP_COMPRESSION
            # top-first rows: the sea (alpha 1) fills the bottom of the file's rows
            alpha = np.array(raw.channels()["ViewLayer.Combined"].pixels)[..., 3]
        assert alpha[-1].all() and not alpha[0].any()
    assert not list(tmp_path.glob("*.tmp"))


def test_rerun_skips_force_redoes_and_changes_rewrite(blend, tmp_path):
    pattern = tmp_path / "r_####.exr"
    assert run_cli("bake", blend, "--frames", "1-2", "--out", pattern).returncode == 0
    stamp = {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.exr")}
    time.sleep(0.01)
    again = run_cli("bake", blend, "--frames", "1-2", "--out", pattern)
    assert again.returncode == 0 and again.stdout.count("up to date, skipped") == 2
    assert {p: p.stat().st_mtime_ns for p in tmp_path.glob("*.exr")} == stamp
    forced = run_cli("bake", blend, "--frames", "1-2", "--out", pattern, "--force")
    assert forced.returncode == 0 and "2 written" in forced.stdout
    assert all(p.stat().st_mtime_ns != stamp[p] for p in stamp)
    changed = run_cli("bake", blend, "--frames", "1", "--out", pattern, "--antialiasing", "OFF")
    assert changed.returncode == 0 and "1 written" in changed.stdout
    for cells, says in (("2", "1 written"), ("2", "1 up to date"), ("3", "1 written")):
        cut = run_cli("bake", blend, "--frames", "1", "--out", pattern, "--refine-cells", cells)
        assert cut.returncode == 0 and says in cut.stdout, (cells, cut.stdout)  # in the hash


def test_the_hash_covers_the_code_so_an_update_never_leaves_a_stale_frame(tmp_path,
                                                                         monkeypatch):
    """A frame baked by other code is not up to date, even at the same version: the
    parameter hash holds a digest of the add-on's Python and GLSL."""
    import shutil

    from addon import bake
    shaders = tmp_path / "shaders"
    shutil.copytree(bake.shader_dir(), shaders)
    monkeypatch.setattr(bake, "shader_dir", lambda: shaders)
    before = bake.code_digest.__wrapped__()
    assert before == bake.code_digest()  # the cached one reads the same files
    lib = shaders / "method_lib.glsl"
    text = lib.read_text()
    assert "#define SHUTTER_END 0.0" in text
    lib.write_text(text.replace("#define SHUTTER_END 0.0", "#define SHUTTER_END 1e-3"))
    assert bake.code_digest.__wrapped__() != before
    base = bake.parameter_hash([], "gpu", False)
    monkeypatch.setattr(bake, "code_digest", lambda: "other code")
    assert bake.parameter_hash([], "gpu", False) != base


def test_a_file_glint_did_not_write_is_never_overwritten(blend, tmp_path):
    victim = tmp_path / "v_0001.exr"
    victim.write_bytes(b"precious")
    for extra in ((), ("--force",)):
        out = run_cli("bake", blend, "--frames", "1", "--out", tmp_path / "v_####.exr", *extra)
        assert out.returncode == 2
        assert "not written by Glint" in out.stderr and "Traceback" not in out.stderr
        assert victim.read_bytes() == b"precious"


def test_backends_agree_and_chunks_are_independent(blend, tmp_path):
    assert run_cli("bake", blend, "--frames", "1-3", "--out", tmp_path / "g_####.exr"
                   ).returncode == 0
    assert run_cli("bake", blend, "--frames", "3", "--out", tmp_path / "c_####.exr"
                   ).returncode == 0
    assert run_cli("bake", blend, "--frames", "3", "--backend", "numpy", "--out",
                   tmp_path / "n_####.exr").returncode == 0
    whole, _ = read_bake(tmp_path / "g_0003.exr")
    chunk, _ = read_bake(tmp_path / "c_0003.exr")
    numpy_, header = read_bake(tmp_path / "n_0003.exr")
    for name in CHANNELS:
        np.testing.assert_array_equal(whole[name], chunk[name])
    assert header["glint.backend"] == "numpy"
    assert np.abs(whole["GlintCoverage.X"] - numpy_["GlintCoverage.X"]).max() <= 1e-3
    for name in ("Env.R", "Env.G", "Env.B", "Water.R", "Water.G", "Water.B"):
        assert np.abs(whole[name] - numpy_[name]).max() <= 2e-3, name  # the twins' bound
    # the ocean's share of each pixel, to the float32 rounding of its edges (test_glsl)
    np.testing.assert_allclose(whole["Combined.A"], numpy_["Combined.A"], rtol=0, atol=1e-3)


def test_half_floats_on_request(blend, tmp_path):
    assert run_cli("bake", blend, "--frames", "1", "--half", "--out", tmp_path / "h_####.exr"
                   ).returncode == 0
    channels, _ = read_bake(tmp_path / "h_0001.exr")
    assert channels["Glint.R"].dtype == np.float16
    # depth stays 32-bit, as Blender writes it: the background's 1e10 is no half's inf
    assert channels["Depth.Z"].dtype == np.float32 and np.isfinite(channels["Depth.Z"]).all()


@pytest.fixture(scope="module")
def broken(tmp_path_factory):
    folder = tmp_path_factory.mktemp("broken")
    files = {name: build_blend(folder / f"{name}.blend", **{name: False})
             for name in ("camera", "ocean", "light", "waves")}
    garbage = folder / "garbage.blend"
    garbage.write_bytes(b"BLENDER but not really" * 10)
    files["garbage"] = garbage
    return files


@pytest.mark.parametrize("case,message", [
    ("missing", "no such .blend"), ("garbage", "cannot read it as a .blend"),
    ("camera", "no camera"), ("ocean", "no Glint ocean that renders"), ("light", "no light"),
    ("waves", "has no waves"), ("frames", "bad frame range"), ("output", "cannot"),
    ("backend", "invalid choice"), ("cells", "not a whole number from 1 to 32"),
])
def test_each_error_is_one_clear_line(blend, broken, tmp_path, case, message):
    args = ["bake", blend, "--frames", "1", "--out", tmp_path / "e_####.exr"]
    if case == "missing":
        args[1] = tmp_path / "nowhere.blend"
    elif case in broken:
        args[1] = broken[case]
    elif case == "frames":
        args[3] = "9-2"
    elif case == "output":
        (tmp_path / "afile").write_text("x")
        args[5] = tmp_path / "afile" / "e_####.exr"
    elif case == "backend":
        args += ["--backend", "cuda"]
    elif case == "cells":
        args += ["--refine-cells", "33"]
    out = run_cli(*args)
    assert out.returncode == 2, out.stdout + out.stderr
    errors = [li for li in out.stderr.splitlines() if li.startswith("glint: error")]
    assert len(errors) == 1 and message in errors[0], out.stderr
    assert "Traceback" not in out.stderr + out.stdout


def test_unavailable_gpu_backend_is_reported(blend, tmp_path, monkeypatch, capsys):
    import addon.render.context as context

    def no_gpu():
        raise SystemError("GPU functions for drawing are not available")
    monkeypatch.setattr(context, "ensure_gpu", no_gpu)
    status = cli.main(["bake", str(blend), "--frames", "1", "--out",
                       str(tmp_path / "u_####.exr")])
    assert status == 2
    assert "gpu backend is unavailable" in capsys.readouterr().err


def test_blender_command_line_entry(blend, tmp_path):
    import addon
    if addon._CLI["handle"] is None:
        addon.register()
    assert addon._CLI["handle"] is not None  # what `blender -c glint` dispatches to
    status = cli.blender_command(["--", "bake", str(blend), "--frames", "1", "--backend",
                                  "numpy", "--out", str(tmp_path / "b_####.exr")])
    assert status == 0 and (tmp_path / "b_0001.exr").exists()
    # the file Blender already has open (blender -b FILE.blend -c glint -- bake ...)
    status = cli.blender_command(["bake", "--frames", "2", "--backend", "numpy", "--out",
                                  str(tmp_path / "b_####.exr")])
    assert status == 0 and (tmp_path / "b_0002.exr").exists()


def test_operator_bakes(blend, tmp_path):
    import bpy

    import addon
    from addon.props import GlintOcean
    if not GlintOcean.is_registered:
        addon.register()
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    assert bpy.ops.glint.bake(frames="1-2", filepath=str(tmp_path / "o_####.exr"),
                              backend="numpy") == {"FINISHED"}
    assert sorted(p.name for p in tmp_path.glob("*.exr")) == ["o_0001.exr", "o_0002.exr"]


def test_output_path_rules(tmp_path):
    blend = str(tmp_path / "shot.blend")
    assert output_path("//glint/f_####.exr", 7, blend) == tmp_path / "glint" / "f_0007.exr"
    assert output_path("/x/f_##", 123, blend).name == "f_123.exr"
    assert output_path("/x/f_", 5, blend).name == "f_0005.exr"
    assert output_path("/x/f_####.exr", -3, blend).name == "f_-0003.exr"
    # no '#': the frame goes before the extension, not after it
    assert output_path("/x/single.exr", 1, blend).name == "single0001.exr"
    assert output_path("/x/single.EXR", 12, blend).name == "single0012.EXR"
    assert output_path("/x/v1.5/f_##", 3, blend) == Path("/x/v1.5/f_03.exr")
    for other in ("/x/f_####.png", "/x/f.jpg"):
        with pytest.raises(GlintInputError, match="multilayer OpenEXR"):
            output_path(other, 1, blend)
    with pytest.raises(GlintInputError, match="never been saved"):
        output_path("//f_####.exr", 1, "")
    assert list(parse_frames("3-5")) == [3, 4, 5] and list(parse_frames("8")) == [8]
    # the range expressions of Open Job Description and Deadline, and negative frames
    assert parse_frames("1-10:3,20,4") == [1, 4, 7, 10, 20]
    assert parse_frames("-3--1") == [-3, -2, -1] and parse_frames("-2..1") == [-2, -1, 0, 1]
    assert parse_frames("5-5") == [5]
    for bad in ("5-3", "a-b", "1-", "1e3", "1-4:0", "1,,2", "0-2000000"):
        with pytest.raises(GlintInputError, match="bad frame range"):
            parse_frames(bad)


def kill_at_random_instants(blend, tmp_path, kills, seed):
    """Start a bake, SIGKILL it at a random moment, repeat; then let it finish."""
    rng = np.random.default_rng(seed)
    pattern = tmp_path / "k_####.exr"
    # gpu frames take about 0.1 s here, a third of it writing: kills land in both
    args = [sys.executable, "-m", "addon", "bake", str(blend), "--frames", "1-40", "--out",
            str(pattern)]
    for _ in range(kills):
        proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(float(rng.uniform(1.0, 3.5)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for path in tmp_path.glob("k_*.exr"):
            channels, header = read_bake(path)  # complete and readable
            assert set(channels) == CHANNELS and header["glint.frame"]
    done = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600,
                          check=False)
    assert done.returncode == 0, done.stderr
    assert len(list(tmp_path.glob("k_*.exr"))) == 40
    # a kill mid-write leaves only a hidden temporary, which the rerun cleans up
    assert not [p for p in tmp_path.iterdir() if p.suffix == ".tmp"]


def test_a_killed_bake_leaves_no_partial_file(tmp_path):
    blend = build_blend(tmp_path / "big.blend", size=(320, 180))
    (tmp_path / "out").mkdir()
    kill_at_random_instants(blend, tmp_path / "out", kills=3, seed=1)


@pytest.mark.slow
def test_twenty_kills_never_corrupt_a_frame(tmp_path):
    blend = build_blend(tmp_path / "big.blend", size=(320, 180))
    (tmp_path / "out").mkdir()
    kill_at_random_instants(blend, tmp_path / "out", kills=20, seed=2)


def test_an_animated_light_moves_within_the_shutter(registered):
    import bpy
    if bpy.app.version < (5, 0, 0):
        pytest.skip("the demo .blend files are saved by Blender 5.0, which 4.x cannot read")
    from addon.bake import frame_inputs
    bpy.ops.wm.open_mainfile(filepath=str(ROOT / "blend_files" / "moving_light.blend"))
    frame = frame_inputs(bpy.context.scene, 24)[0]
    start, end = np.array(frame.light.position), np.array(frame.light.position_end)
    # keyed linearly from y = -30 at frame 1 to y = +30 at frame 48: 60/47 m a frame
    assert frame.light.moves
    assert end[1] - start[1] == pytest.approx(60.0 / 47.0, rel=1e-3)
    assert start[1] == pytest.approx(-30.0 + 60.0 * (23 - 1) / 47.0, rel=1e-3)


def test_oceans_sharing_a_shutter_share_the_scenes_moves(registered):
    """Two oceans, the second with half the shutter: the bake moves the scene once to each
    distinct end of their intervals (each one's start, the shared end) and back, not twice
    per ocean, and each ocean's light is the animated light at its own ends."""
    import bpy

    from addon.bake import frame_inputs
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    for x in (0.0, 300.0):
        bpy.ops.glint.add_ocean(size=200.0)
        bpy.context.active_object.location.x = x
    oceans = sorted((o for o in scene.objects if o.glint.is_ocean), key=lambda o: o.location.x)
    oceans[1].glint.shutter = 0.5
    lamp = bpy.data.objects.new("Lamp", bpy.data.lights.new("Lamp", "POINT"))
    scene.collection.objects.link(lamp)
    for frame, y in ((1, -30.0), (48, 30.0)):
        lamp.location = (200.0, y, 10.0)
        lamp.keyframe_insert("location", frame=frame)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location, cam.rotation_euler = (0.0, 0.0, 8.0), (1.4, 0.0, -1.5708)
    scene.collection.objects.link(cam)
    scene.camera = cam
    moves = []

    def moved(scene_, *_):
        moves.append(round(scene_.frame_current + scene_.frame_subframe, 6))
    bpy.app.handlers.frame_change_pre.append(moved)
    try:
        frames = frame_inputs(scene, 24)
    finally:
        bpy.app.handlers.frame_change_pre.remove(moved)
    assert moves == [24, 23, 23.5, 24, 24]  # the frame, the two starts, the end, back
    for ocean, frame, start in zip(oceans, frames, (23.0, 23.5), strict=True):
        expected = []
        for f in (start, 24.0):
            scene.frame_set(int(f), subframe=f - int(f))
            expected.append(np.array(lamp.matrix_world.translation) - np.array(ocean.location))
        assert frame.light.moves
        np.testing.assert_allclose(frame.light.position, expected[0], atol=1e-6)
        np.testing.assert_allclose(frame.light.position_end, expected[1], atol=1e-6)
    lamp.data.shadow_soft_size = float("nan")  # slipped past the property's limits
    with pytest.raises(GlintInputError, match="radius"):
        frame_inputs(scene, 24)
    assert (scene.frame_current, scene.frame_subframe) == (24, 0.0)  # not left mid-shutter


def test_a_scene_that_is_not_the_active_one_is_evaluated_and_baked(tmp_path):
    """--scene names a scene the file does not show: it is made active, so its objects
    are evaluated; the frame equals the one baked with that scene active."""
    import bpy
    build_blend(tmp_path / "sea.blend")
    sea = bpy.context.scene
    sea.name = "Sea"
    for obj in sea.objects:  # animated, so that only an evaluated scene finds them right
        obj.keyframe_insert("location", frame=1)
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "sea.blend"))
    front = bpy.data.scenes.new("Titles")
    bpy.context.window.scene = front
    bpy.ops.wm.save_as_mainfile(filepath=str(tmp_path / "two.blend"))
    for name, blend in (("one", tmp_path / "sea.blend"), ("two", tmp_path / "two.blend")):
        out = run_cli("bake", blend, "--scene", "Sea", "--frames", "2",
                      "--out", tmp_path / f"{name}_####.exr")
        assert out.returncode == 0, out.stderr
    one, _ = read_bake(tmp_path / "one_0002.exr")
    two, _ = read_bake(tmp_path / "two_0002.exr")
    assert one["GlintCoverage.X"].sum() > 0.05
    np.testing.assert_array_equal(two["GlintCoverage.X"], one["GlintCoverage.X"])


def test_help_lists_the_channels_the_backends_and_the_exit_codes():
    out = run_cli("bake", "--help")
    assert out.returncode == 0
    for channel in CHANNELS:
        assert channel.split(".")[0] in out.stdout, channel
    assert "LAYER.PASS.CHANNEL" in out.stdout and "numpy" in out.stdout and "gpu" in out.stdout
    assert "exit status" in out.stdout and "  2  bad input" in out.stdout


def test_a_stale_temporary_goes_and_another_bakes_in_flight_one_stays(tmp_path):
    """The cleanup before a frame removes temporaries of processes that are gone, never
    one that another bake is writing (two bakes to one output)."""
    import os

    from addon.bake import check_output
    path = tmp_path / "f_0001.exr"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                              capture_output=True, text=True, check=True).stdout.strip()
        stale = tmp_path / f".f_0001.exr.{gone}.tmp"
        live = tmp_path / f".f_0001.exr.{sleeper.pid}.tmp"
        mine = tmp_path / f".f_0001.exr.{os.getpid()}.tmp"
        for p in (stale, live, mine):
            p.write_bytes(b"partial")
        check_output(path)
        assert not stale.exists() and not mine.exists() and live.exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def test_only_the_passes_asked_for_are_written(blend, tmp_path):
    out = run_cli("bake", blend, "--frames", "1", "--out", tmp_path / "p_####.exr",
                  "--passes", "depth,glint")
    assert out.returncode == 0, out.stderr
    channels, header = read_bake(tmp_path / "p_0001.exr")
    assert set(channels) == {"Glint.R", "Glint.G", "Glint.B", "Glint.A", "GlintCoverage.X",
                             "GlintVariance.X", "Depth.Z"}
    assert header["glint.passes"] == "glint,depth"
    again = run_cli("bake", blend, "--frames", "1", "--out", tmp_path / "p_####.exr")
    assert "up to date, skipped" not in again.stdout  # all passes asked: not the same frame
    assert set(read_bake(tmp_path / "p_0001.exr")[0]) == CHANNELS
    bad = run_cli("bake", blend, "--frames", "1", "--out", tmp_path / "q_####.exr",
                  "--passes", "glint,sky")
    assert bad.returncode == 2 and "bad passes" in bad.stderr


def test_a_frame_of_another_shot_is_kept_unless_forced(blend, tmp_path):
    import shutil
    other = tmp_path / "other.blend"
    shutil.copy(blend, other)
    assert run_cli("bake", blend, "--frames", "1", "--out", tmp_path / "s_####.exr").returncode == 0
    before = (tmp_path / "s_0001.exr").read_bytes()
    out = run_cli("bake", other, "--frames", "1", "--out", tmp_path / "s_####.exr")
    assert out.returncode == 2 and "another shot (sea.blend, scene 'Scene')" in out.stderr
    assert (tmp_path / "s_0001.exr").read_bytes() == before
    forced = run_cli("bake", other, "--frames", "1", "--out", tmp_path / "s_####.exr",
                     "--force")
    assert forced.returncode == 0, forced.stderr
    assert exr.read_header(tmp_path / "s_0001.exr")["glint.source"] == "other.blend"


# what the interpreter's teardown prints, where it runs (cli.run_and_exit skips it: the bpy
# 4.2 wheel crashes there once the add-on has registered)
TEARDOWN = "import atexit; atexit.register(lambda: print('TEARDOWN', flush=True)); "


def probed(code, *args, cwd=ROOT):
    """``python -c code args``, with ``TEARDOWN`` registered before ``code`` runs."""
    return subprocess.run([sys.executable, "-c", TEARDOWN + code, *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120, check=False)


def leave(call, *args):
    return probed(f"import sys; sys.path.insert(0, {str(ROOT)!r}); "
                  f"from addon.cli import main, run_and_exit; {call}", *args)


@pytest.mark.parametrize("call, args, status, err", [
    ("run_and_exit(main, sys.argv[1:])", ["--help"], 0, ""),
    ("run_and_exit(main, sys.argv[1:])", ["bake", "--bogus"], 2,
     "glint: error: unrecognized arguments: --bogus"),
    ("run_and_exit(lambda: None)", [], 0, ""),
    ("run_and_exit(lambda: 5)", [], 5, ""),
    ("run_and_exit(lambda: sys.exit('stopped here'))", [], 1, "stopped here"),
])
def test_the_command_line_leaves_without_the_interpreters_teardown(call, args, status, err):
    """``cli.run_and_exit``: the entry's status, argparse's exits included, its output
    flushed, and no teardown after it (which a plain exit runs: the control)."""
    out = leave(call, *args)
    assert out.returncode == status, out.stderr
    assert "TEARDOWN" not in out.stdout
    assert err in out.stderr
    if args == ["--help"]:
        assert out.stdout.startswith("usage: python -m addon")  # flushed before leaving
        control = leave("sys.exit(main(sys.argv[1:]))", *args)
        assert control.returncode == 0 and control.stdout.rstrip().endswith("TEARDOWN")


def test_the_farms_python_task_leaves_without_the_interpreters_teardown(tmp_path):
    """The python host's task command as the job template writes it: a usage error is
    exit status 2, with no teardown to crash in on the bpy 4.2 wheel (farm.template)."""
    import yaml

    from addon import farm
    template = yaml.safe_load(farm.template("python", sys.executable, str(ROOT)))
    args = template["steps"][0]["script"]["actions"]["onRun"]["args"]
    assert args[0] == "-c" and args[2] == "bake"
    out = probed(args[1], "bake", "--bogus", cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert "TEARDOWN" not in out.stdout and "glint: error" in out.stderr
