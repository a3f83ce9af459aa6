"""A Glint bake as an Open Job Description job: the job format of AWS Deadline Cloud, which
``openjd run`` also runs on one machine.

``job_bundle`` writes a job bundle, a folder with ``template.yaml`` and
``parameter_values.yaml`` (Deadline Cloud's bundle), and the same values as the plain
mapping that ``openjd run --job-param file://job_parameters.json`` reads.  The template
has one step whose task parameter is a ``CHUNK[INT]`` of frames (the ``TASK_CHUNKING``
extension): each task bakes a chunk of frames with the command line a user types,
``blender -b -c glint bake`` on a host with the extension installed, or this checkout's
``addon`` package under a Python with the bpy module.  The .blend and the output folder
are ``PATH`` parameters, so that a farm's path mapping applies to them.  A bake is atomic
per frame and skips frames that are up to date, so a task that fails or is killed is
simply run again; chunks never write each other's files.

Everything is checked when the bundle is written, not later on the farm.
"""

from __future__ import annotations

import json
from pathlib import Path

from .scene import GlintInputError

HOSTS = ("blender", "python")
MAX_CHUNK = 150  # Deadline Cloud's largest defaultTaskCount


def frame_expression(frames) -> str:
    """A list of frames as an Open Job Description range expression ('1-9:2,20')."""
    items, frames = [], list(frames)
    i = 0
    while i < len(frames):
        j = i + 1
        step = frames[j] - frames[i] if j < len(frames) else 1
        while step > 0 and j < len(frames) and frames[j] - frames[j - 1] == step:
            j += 1
        if j - i >= 3 or (j - i == 2 and step == 1):
            items.append(f"{frames[i]}-{frames[j - 1]}" + (f":{step}" if step > 1 else ""))
            i = j
        else:
            items.append(str(frames[i]))
            i += 1
    return ",".join(items)


def _quoted(text: str) -> str:
    return json.dumps(text)  # a JSON string is a YAML double-quoted scalar


def template(host: str, python: str | None = None, root: str | None = None) -> str:
    """The job template (YAML) for ``host``: 'blender' runs ``blender -b -c glint bake``,
    'python' runs this repository's ``addon`` package with the interpreter ``python``,
    from ``root`` (both written into the template: they are the worker's, like a
    Blender install's path)."""
    if host not in HOSTS:
        raise GlintInputError(f"unknown host {host!r}: use one of {', '.join(HOSTS)}")
    bake_args = ['"{{Param.BlendFile}}"', '"--frames"', '"{{Task.Param.Frame}}"', '"--out"',
                 '"{{Param.OutputDir}}/{{Param.OutputName}}"']
    scene = '"--scene", "{{Param.Scene}}"'
    if host == "blender":
        command = '"{{Param.Blender}}"'
        head = '"-b", "-c", "glint", "bake"'
        extra = """  - name: Blender
    type: STRING
    description: The Blender executable on a worker (4.2 or newer, Glint installed)
    default: blender
"""
    else:
        command = _quoted(python or "python3")
        head = ('"-c", ' + _quoted(f"import sys; sys.path.insert(0, {str(root)!r}); "
                                   "from addon.cli import main, run_and_exit; "
                                   "run_and_exit(main, sys.argv[1:])")
                + ', "bake"')
        extra = ""
    return f"""specificationVersion: jobtemplate-2023-09
extensions:
  - TASK_CHUNKING
name: "Glint bake {{{{Param.BlendName}}}}"
description: Antialiased ocean glints baked to multilayer EXR, a chunk of frames a task.
parameterDefinitions:
  - name: BlendFile
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The .blend to bake
  - name: BlendName
    type: STRING
    description: The .blend's name, for the job's name
  - name: Scene
    type: STRING
    description: The scene to bake
  - name: Frames
    type: STRING
    description: The frames, as a range expression (1-240, 1-240:2, 1,5,9-12)
  - name: ChunkSize
    type: INT
    minValue: 1
    maxValue: {MAX_CHUNK}
    description: Frames a task bakes
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: The folder the EXRs go to
  - name: OutputName
    type: STRING
    default: glint_####.exr
    description: The file name; a run of '#' is the padded frame number
{extra}steps:
  - name: Bake
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: "{{{{Param.Frames}}}}"
          chunks:
            defaultTaskCount: "{{{{Param.ChunkSize}}}}"
            rangeConstraint: NONCONTIGUOUS
    script:
      actions:
        onRun:
          command: {command}
          args: [{head}, {", ".join(bake_args)}, {scene}]
"""


def job_bundle(blend: str, out: str, frames=None, chunk: int = 10, host: str = "blender",
               output_dir: str | None = None, output_name: str = "glint_####.exr",
               scene_name: str | None = None, python: str | None = None,
               force: bool = False) -> Path:
    """Write a job bundle into the folder ``out`` for baking ``blend``; every input is
    checked against the .blend here (it is opened: this needs bpy).  ``frames`` is a
    range expression (default: the scene's range and step); the output folder defaults to
    'glint' beside the .blend."""
    import bpy

    from . import bake
    from .scene import open_blend
    if not 1 <= int(chunk) <= MAX_CHUNK:
        raise GlintInputError(f"chunk size {chunk} must be a whole number from 1 to "
                              f"{MAX_CHUNK} frames")
    if host not in HOSTS:
        raise GlintInputError(f"unknown host {host!r}: use one of {', '.join(HOSTS)}")
    open_blend(blend)
    scene = bpy.data.scenes.get(scene_name) if scene_name else bpy.context.scene
    if scene is None:
        raise GlintInputError(f"{blend}: no scene named {scene_name!r}")
    wanted = bake.parse_frames(frames or "", scene)
    outside = [f for f in wanted if not scene.frame_start <= f <= scene.frame_end]
    if outside:
        raise GlintInputError(f"frames {frame_expression(outside)} lie outside scene "
                              f"'{scene.name}''s range {scene.frame_start}-{scene.frame_end}")
    folder = Path(out)
    if folder.exists() and any(folder.iterdir()) and not force:
        raise GlintInputError(f"{folder} exists and is not empty; choose another folder or "
                              "give --force")
    blend_path = Path(blend).resolve()
    root = Path(__file__).resolve().parent.parent
    values = {"BlendFile": str(blend_path), "BlendName": blend_path.stem,
              "Scene": scene.name, "Frames": frame_expression(wanted),
              "ChunkSize": int(chunk),
              "OutputDir": str(Path(output_dir).resolve() if output_dir
                               else blend_path.parent / "glint"),
              "OutputName": output_name}
    bake.output_path(str(Path(values["OutputDir"]) / output_name), wanted[0], str(blend_path))
    folder.mkdir(parents=True, exist_ok=True)
    files = {"template.yaml": template(host, python or _python(), str(root)),
             "parameter_values.yaml": "parameterValues:\n" + "".join(
                 f"  - name: {name}\n    value: "
                 f"{value if isinstance(value, int) else _quoted(str(value))}\n"
                 for name, value in values.items()),
             "job_parameters.json": json.dumps(values, indent=2) + "\n"}
    for name, text in files.items():
        tmp = folder / f".{name}.tmp"
        tmp.write_text(text)
        tmp.replace(folder / name)
    return folder


def _python() -> str:
    import sys
    return sys.executable
