"""The command line: ``python -m addon bake FILE.blend ...`` and ``blender -c glint bake ...``.

Every expected failure ends with one line on stderr naming the problem and the
fix, and exit status 2; no traceback reaches the user (``--debug`` shows one).
"""

from __future__ import annotations

import argparse
import os
import sys

from . import scene as glint_scene
from .core.method import MOST_CELLS
from .exr import CODECS
from .scene import GlintInputError

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

BAKE_EPILOG = """\
channels of each EXR, a multilayer file as Blender writes one (LAYER.PASS.CHANNEL for
each view layer with Use for Rendering that shows an ocean, as Blender renders from the
command line, and as the compositor's Image node shows them; rows top first):
  Combined.R, G, B, A   everything Glint draws: glint + Env + Water; A: the ocean's coverage
  Glint.R, G, B, A      the glint alone, in Cycles' units, premultiplied
  GlintCoverage.X       share of pixel area x shutter whose reflection hits the light
  GlintVariance.X       the reflection lobe's variance (rad^2)
  Env.R, G, B           the World reflected, Fresnel included
  Water.R, G, B         the water body's colour
  Depth.Z               depth along the camera's axis (1e10 where there is no ocean)

backends:
  gpu    the add-on's GLSL through Blender's gpu module (a GPU, or Mesa's llvmpipe)
  numpy  the numpy core: the executable specification, slower, no GPU needed

exit status:
  0  every frame written or already up to date
  1  an unexpected failure (rerun with --debug for the traceback), or interrupted
  2  bad input, one line on stderr: nothing is written for it
"""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        print(f"glint: error: {message} (see --help)", file=sys.stderr)
        raise SystemExit(EXIT_USAGE)


def parser(prog="python -m addon") -> argparse.ArgumentParser:
    top = _Parser(prog=prog, description="Glint: antialiased ocean glints for Blender")
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    bake = sub.add_parser(
        "bake", help="bake per-frame EXRs of a .blend's Glint oceans",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=BAKE_EPILOG)
    bake.add_argument("blend", nargs="?", default=None,
                      help="the .blend file to open (default: the one Blender has open)")
    bake.add_argument("--frames", default="",
                      help="A-B, A, A-B:STEP or a comma list of them; negative frames as "
                           "--frames=-3--1 (default: the scene's range and step)")
    bake.add_argument("--out", default=None,
                      help="output pattern; '#' is the padded frame, '//' the .blend's folder "
                           "(default //glint/glint_####.exr)")
    bake.add_argument("--backend", choices=("gpu", "numpy"), default="gpu")
    bake.add_argument("--force", action="store_true", help="redo frames that are up to date")
    bake.add_argument("--half", action="store_true", help="write half floats (default float)")
    bake.add_argument("--passes", default="",
                      help="comma list of the channel groups to write: combined, glint "
                           "(Glint*), env, water, depth; default all")
    bake.add_argument("--codec", default="ZIP", type=str.upper, metavar="CODEC",
                      choices=tuple(CODECS),
                      help="EXR compression, Blender's names: " + "; ".join(
                          f"{name} {what}" for name, (_, what) in CODECS.items())
                      + " (default ZIP)")
    bake.add_argument("--scene", default=None, help="scene name (default: the file's active)")
    bake.add_argument("--antialiasing", default=None,
                      choices=("OFF", "SPATIAL", "TEMPORAL", "FULL", "FULL_ELLIPTICAL"),
                      help="override every ocean's antialiasing mode (for comparisons)")
    bake.add_argument("--refine-cells", type=cell_count, default=None, metavar="N",
                      help="override every ocean's render cells per lit pixel (Full "
                           f"Elliptical; 1 to {MOST_CELLS}, 1: none)")
    bake.add_argument("--debug", action="store_true", help="show tracebacks")
    job = sub.add_parser("job-bundle", help="write an Open Job Description job bundle that "
                         "bakes a .blend in chunks of frames (openjd run, deadline bundle "
                         "submit)")
    job.add_argument("blend", help="the .blend file to bake")
    job.add_argument("--out", required=True, help="the bundle's folder (created)")
    job.add_argument("--frames", default="", help="as for bake (default: the scene's range "
                     "and step)")
    job.add_argument("--chunk", type=int, default=10, help="frames a task bakes (default 10)")
    job.add_argument("--host", choices=("blender", "python"), default="blender",
                     help="blender: a worker runs 'blender -b -c glint bake' (Blender 4.2+ with "
                          "the extension installed); python: this Python with the bpy module "
                          "runs this checkout's 'addon' package")
    job.add_argument("--output-dir", default=None,
                     help="where the EXRs go (default: 'glint' beside the .blend)")
    job.add_argument("--output-name", default="glint_####.exr",
                     help="the EXRs' name; '#' is the padded frame (default glint_####.exr)")
    job.add_argument("--scene", default=None, help="scene name (default: the file's active)")
    job.add_argument("--force", action="store_true", help="write into a folder that is not "
                     "empty")
    job.add_argument("--debug", action="store_true", help="show tracebacks")
    return top


def cell_count(text: str) -> int:
    try:
        cells = int(text)
    except ValueError:
        cells = 0
    if not 1 <= cells <= MOST_CELLS:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a whole number from 1 to {MOST_CELLS}")
    return cells


def run_bake(args) -> int:
    import bpy

    from . import register, unregister
    from .props import GlintOcean
    if GlintOcean.is_registered:
        return _bake(args, bpy)
    register()
    try:
        return _bake(args, bpy)
    finally:
        unregister()  # leave bpy as we found it


def _bake(args, bpy) -> int:
    from . import bake
    if args.blend is not None:
        glint_scene.open_blend(args.blend)
    elif not bpy.data.filepath:
        raise GlintInputError("no .blend file given: bake FILE.blend --frames A-B ...")
    scene = bpy.data.scenes.get(args.scene) if args.scene else bpy.context.scene
    if scene is None:
        raise GlintInputError(f"{args.blend}: no scene named {args.scene!r}")
    window = bpy.context.window
    if scene != bpy.context.scene and window is not None:
        window.scene = scene  # evaluated, as Blender's own -S makes a scene active
    if scene != bpy.context.scene:
        raise GlintInputError(f"scene {scene.name!r} cannot be made the active one here; "
                              "make it active in the .blend, or bake inside Blender with -S")
    frames = bake.parse_frames(args.frames, scene)
    passes = bake.parse_passes(args.passes)
    result = bake.bake(scene, frames, args.out or bake.DEFAULT_PATTERN, args.backend,
                       args.force, args.half, report=lambda line: print(line, flush=True),
                       passes=passes, antialiasing=args.antialiasing,
                       refine_cells=args.refine_cells, codec=args.codec)
    print(f"glint: {len(result.written)} written, {len(result.skipped)} up to date",
          flush=True)
    return EXIT_OK


def run_job_bundle(args) -> int:
    from . import farm
    folder = farm.job_bundle(args.blend, args.out, args.frames, args.chunk, args.host,
                             args.output_dir, args.output_name, args.scene, force=args.force)
    print(f"glint: job bundle in {folder}: openjd run {folder / 'template.yaml'} "
          f"--job-param file://{folder / 'job_parameters.json'}", flush=True)
    return EXIT_OK


def main(argv=None, prog="python -m addon") -> int:
    args = parser(prog).parse_args(argv)
    try:
        if args.command == "bake":
            return run_bake(args)
        if args.command == "job-bundle":
            return run_job_bundle(args)
    except GlintInputError as err:
        print(f"glint: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("glint: interrupted; finished frames are kept, rerun to complete",
              file=sys.stderr)
        return EXIT_FAILED
    except Exception as err:
        if args.debug:
            raise
        print(f"glint: error: {type(err).__name__}: {err} (rerun with --debug for details)",
              file=sys.stderr)
        return EXIT_FAILED
    return EXIT_USAGE


def run_and_exit(entry=main, *args):
    """``entry(*args)`` (the command line's ``main`` by default), then leave with its
    exit status without the interpreter's teardown: ``python -m addon``, a farm's
    python-host task and ``make demo`` end this way.

    The bpy 4.2 wheel crashes in that teardown (SIGSEGV: exit status 139, or -11 to a
    parent) once anything has registered an operator, a panel, a handler or a timer, as
    the add-on does; bpy 5.0 does not.  A farm would take the crash for a failed task,
    a usage error for one too.  Every frame is complete on disk (written, fsynced,
    renamed) when ``main`` returns, so nothing is lost; stdout and stderr are flushed
    first.  argparse's own exits (--help: 0, a usage error: 2) leave the same way."""
    try:
        status = entry(*args)
    except SystemExit as stop:
        status = stop.code
        if isinstance(status, str):  # as the interpreter does with a message
            print(status, file=sys.stderr)
            status = EXIT_FAILED
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(EXIT_OK if status is None else int(status))


def blender_command(argv) -> int:
    """``blender -b -c glint bake FILE.blend ...`` (bpy.utils.register_cli_command).

    A leading ``--`` is dropped, so ``blender -b -c glint -- bake ...`` works too,
    and without FILE.blend the file Blender already opened is baked."""
    argv = list(argv)
    if argv[:1] == ["--"]:
        argv = argv[1:]
    return main(argv, prog="blender -c glint")
