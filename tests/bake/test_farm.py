"""The Open Job Description job bundle (``python -m addon job-bundle``), run by the real
engine: ``openjd check`` and ``openjd run`` (openjd-cli, pinned in requirements.txt)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from addon import farm
from tests.support.blender import CHANNELS, ROOT, build_blend, read_bake, run_cli

OPENJD = [sys.executable, "-c", "import sys; from openjd.cli import main; sys.exit(main())"]


def openjd(*args, timeout=600, **kwargs):
    return subprocess.run([*OPENJD, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, check=False, **kwargs)


@pytest.fixture(scope="module")
def shot(tmp_path_factory):
    folder = tmp_path_factory.mktemp("farm")
    return build_blend(folder / "shot.blend")  # frames 1-4


def bundle(shot, out, *extra):
    result = run_cli("job-bundle", shot, "--out", out, "--host", "python", *extra)
    assert result.returncode == 0, result.stderr
    return Path(out)


def frames_complete(folder, frames):
    for f in frames:
        channels, header = read_bake(folder / f"glint_{f:04d}.exr")
        assert set(channels) == CHANNELS and header["glint.frame"] == str(f)
        assert channels["GlintCoverage.X"].sum() > 0.05
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def test_the_bundle_is_valid_for_both_hosts(shot, tmp_path):
    for host in farm.HOSTS:
        out = tmp_path / host
        result = run_cli("job-bundle", shot, "--out", out, "--host", host, "--chunk", "3")
        assert result.returncode == 0, result.stderr
        assert {p.name for p in out.iterdir()} == {"template.yaml", "parameter_values.yaml",
                                                   "job_parameters.json"}
        check = openjd("check", out / "template.yaml")
        assert check.returncode == 0 and "passes validation" in check.stdout, check.stderr
        text = (out / "template.yaml").read_text()
        assert "specificationVersion: jobtemplate-2023-09" in text
        assert "TASK_CHUNKING" in text and "type: CHUNK[INT]" in text
        assert text.count("type: PATH") == 2  # the .blend and the output: path-mapped
        values = json.loads((out / "job_parameters.json").read_text())
        assert values["Frames"] == "1-4" and values["ChunkSize"] == 3
        assert values["BlendFile"] == str(Path(shot).resolve())
    assert '"-b", "-c", "glint", "bake"' in (tmp_path / "blender" / "template.yaml").read_text()


def test_openjd_runs_every_chunk_and_every_frame_comes_out_whole(shot, tmp_path):
    out = bundle(shot, tmp_path / "bundle", "--chunk", "2", "--output-dir", tmp_path / "exr")
    run = openjd("run", out / "template.yaml", "--job-param",
                 f"file://{out / 'job_parameters.json'}")
    assert run.returncode == 0, run.stdout[-3000:]
    assert "Chunks run: 2" in run.stdout
    frames_complete(tmp_path / "exr", range(1, 5))


def test_a_task_killed_in_its_chunk_is_rerun_and_completes(tmp_path):
    # frames big enough (a few tenths of a second each) that the kill lands mid-chunk
    shot = build_blend(tmp_path / "big.blend", size=(960, 540))
    out = bundle(shot, tmp_path / "bundle", "--output-dir", tmp_path / "exr")
    args = [*OPENJD, "run", out / "template.yaml", "--job-param",
            f"file://{out / 'job_parameters.json'}", "--task-param", "Frame=1-4"]
    task = subprocess.Popen(list(map(str, args)), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    first = tmp_path / "exr" / "glint_0001.exr"
    deadline = time.monotonic() + 120
    while not first.exists() and time.monotonic() < deadline and task.poll() is None:
        time.sleep(0.05)
    os.killpg(task.pid, signal.SIGKILL)  # the engine and its bake, mid-chunk
    task.wait()
    assert first.exists()
    written = sorted(p.name for p in (tmp_path / "exr").glob("glint_*.exr"))
    assert len(written) < 4, "the chunk finished before it could be killed"
    for path in (tmp_path / "exr").glob("glint_*.exr"):
        read_bake(path)  # every file there is whole
    rerun = openjd(*args[3:])
    assert rerun.returncode == 0, rerun.stdout[-3000:]
    frames_complete(tmp_path / "exr", range(1, 5))


def test_two_chunks_at_once_do_not_step_on_each_other(shot, tmp_path):
    out = bundle(shot, tmp_path / "bundle", "--output-dir", tmp_path / "exr")
    base = [*OPENJD, "run", out / "template.yaml", "--job-param",
            f"file://{out / 'job_parameters.json'}", "--task-param"]
    tasks = [subprocess.Popen(list(map(str, [*base, chunk])), stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
             for chunk in ("Frame=1-2", "Frame=3-4")]
    outputs = [t.communicate(timeout=600)[0] for t in tasks]
    assert [t.returncode for t in tasks] == [0, 0], [o[-2000:] for o in outputs]
    frames_complete(tmp_path / "exr", range(1, 5))


@pytest.mark.parametrize("extra,message", [
    (("--chunk", "0"), "chunk size 0 must be"),
    (("--frames", "3-9"), "frames 5-9 lie outside scene"),
])
def test_bad_input_is_refused_when_the_bundle_is_written(shot, tmp_path, extra, message):
    result = run_cli("job-bundle", shot, "--out", tmp_path / "b", *extra)
    assert result.returncode == 2 and message in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "b").exists()


def test_a_missing_blend_and_a_full_folder_are_refused(shot, tmp_path):
    result = run_cli("job-bundle", tmp_path / "nope.blend", "--out", tmp_path / "b")
    assert result.returncode == 2 and "no such .blend file" in result.stderr
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    result = run_cli("job-bundle", shot, "--out", tmp_path / "full")
    assert result.returncode == 2 and "not empty" in result.stderr
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine"


def test_frame_lists_become_range_expressions():
    assert farm.frame_expression([1, 2, 3, 4]) == "1-4"
    assert farm.frame_expression([1, 3, 5, 7, 20]) == "1-7:2,20"
    assert farm.frame_expression([5]) == "5" and farm.frame_expression([4, 5]) == "4-5"
    from addon.bake import parse_frames
    for frames in ([1, 2, 3, 4], [1, 3, 5, 7, 20], [-3, -2, 0, 9, 10, 11], [2, 9]):
        assert parse_frames(farm.frame_expression(frames)) == frames
    assert np.all(np.diff(parse_frames("1-240:2")) == 2)


FLAMENCO = ROOT / "tools" / "flamenco" / "glint-bake.js"
HARNESS = Path(__file__).with_name("flamenco_harness.js")


def compile_flamenco(tmp_path, **settings):
    (tmp_path / "settings.json").write_text(json.dumps(settings))
    return subprocess.run(["node", str(HARNESS), str(FLAMENCO), str(tmp_path / "settings.json")],
                          capture_output=True, text=True, timeout=60, check=False)


def test_the_flamenco_job_type_chunks_as_the_bundle_does(tmp_path):
    """Its compileJob under Node (no Flamenco Manager was run here): one task a chunk, each
    a blender-render command whose arguments are Glint's own command line."""
    from addon.bake import parse_frames
    from addon.cli import parser
    out = compile_flamenco(tmp_path, frames="1-25, 40", chunk_size=10,
                           output="//glint/glint_####.exr", blendfile="/shots/sea.blend")
    assert out.returncode == 0, out.stderr
    job = json.loads(out.stdout)
    assert job["label"] == "Glint Bake"
    assert {"frames", "chunk_size", "output", "blendfile"} <= set(job["settings"])
    frames = []
    for task in job["tasks"]:
        (command,) = task["commands"]
        assert task["type"] == "blender" and command["type"] == "blender-render"
        p = command["parameters"]
        assert p["argsBefore"] == ["-c", "glint", "bake"] and p["blendfile"] == "/shots/sea.blend"
        # what blender -b -y -c glint hands Glint: bake FILE --frames ... --out ...
        args = parser().parse_args(["bake", p["blendfile"], *p["args"]])
        assert args.out == "//glint/glint_####.exr"
        frames += parse_frames(args.frames)
    assert len(job["tasks"]) == 3 and frames == [*range(1, 26), 40]


def test_the_flamenco_job_type_refuses_a_bad_chunk_size(tmp_path):
    out = compile_flamenco(tmp_path, frames="1-4", chunk_size=0, output="//x_####.exr",
                           blendfile="/s.blend")
    assert out.returncode == 3 and "chunk_size must be a whole number" in out.stderr
