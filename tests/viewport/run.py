"""``make test-viewport``: Glint drawn in a real Blender window, measured on screenshots.

Runs ``window_checks.py`` inside Blender (Debian's ``blender`` package is enough:
Blender 3.4 has the GPU module Glint draws with) under ``xvfb-run``, then judges its
figures against the targets below and prints each one.  ``--probe`` only says
whether the window tests can run here, and why not (``make test`` prints it).

Exit status: 0 every target met, 1 a target missed or the run failed, 2 cannot run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCREEN = "-screen 0 1280x800x24"
PACKAGES = "blender xvfb xauth"  # Debian's, which .ci/run installs

# Two redraws of one state differ on 0.25 % of the ocean's pixels by more than 2/255
# (the toggle's off and on again): the bound on a picture that is the same.
SAME = 0.01

# Each target: (what it is, the figure's path in results.json, the test it must pass).
TARGETS = [
    ("colour: pixels within 3/255 of the colour-managed bake (Standard)",
     "colour.Standard.within_3", lambda v: v >= 0.99),
    ("colour: pixels within 3/255 of the colour-managed bake (Filmic, exposure 0.5)",
     "colour.Filmic.within_3", lambda v: v >= 0.99),
    ("colour: a light moving over the shutter, as the bake integrates it",
     "colour.moving_light.within_3", lambda v: v >= 0.99),
    ("depth: a box at 30 m keeps its pixels above the waterline", "depth.box_30m.kept",
     lambda v: v >= 0.99),
    ("depth: a box at 100 m keeps its pixels above the waterline", "depth.box_100m.kept",
     lambda v: v >= 0.99),
    ("depth: a box at 300 m keeps its pixels above the waterline", "depth.box_300m.kept",
     lambda v: v >= 0.99),
    ("depth: the ocean's own mesh never shows through (pixels)", "depth.mesh_showing.pixels",
     lambda v: v <= 10),
    ("overlays: visible over the water as over the plain mesh (ratio)", "overlays.ratio",
     lambda v: v >= 0.9),
    ("interaction: switching Glint off redraws (share changed)", "interaction.toggle_off",
     lambda v: v >= 0.95),
    ("interaction: switching it on again gives the same picture (share changed)",
     "interaction.toggle_on", lambda v: v <= SAME),
    ("world: Glint's longest time on the main thread after a World edit (ms)",
     "world.glint_main_thread_max_ms", lambda v: v <= 100.0),
    ("world: the new map arrives (seconds)", "world.edit_map_s", lambda v: v is not None),
    ("world: the picture stays the same until it does (share unchanged)",
     "world.kept_while_pending", lambda v: v >= 1 - SAME),
    ("world: then the sky in the water changes (share changed)", "world.changed_after",
     lambda v: v >= 0.05),
] + [(f"interaction: {what} redraws to the new state (share {label})",
       f"interaction.{key}{suffix}", test)
      for key, what in (("wave_edit", "editing a wave"), ("light_move", "moving the light"),
                        ("frame_change", "a frame change"))
      for suffix, label, test in (("", "changed", lambda v: v >= 0.001),
                                  ("_stale", "a forced redraw still changes",
                                   lambda v: v <= SAME))]


def blocker() -> str | None:
    """Why the window tests cannot run here, or None."""
    missing = [tool for tool in ("blender", "xvfb-run", "xauth") if shutil.which(tool) is None]
    if missing:
        return (f"{', '.join(missing)} not found; install Debian's packages with "
                f"'apt-get install -y {PACKAGES}' (.ci/run does)")
    return None


def lookup(results, path):
    """``results`` at a dotted path whose keys may themselves hold dots ('colour.Filmic')."""
    head, _, rest = path.partition(".")
    while head not in results and rest:
        part, _, rest = rest.partition(".")
        head = f"{head}.{part}"
    value = results.get(head)
    return lookup(value, rest) if rest and isinstance(value, dict) else value


def run(out: Path, timeout: int) -> dict:
    config = out / "config"
    config.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, BLENDER_USER_CONFIG=str(config), GLINT_ROOT=str(ROOT),
               GLINT_OUT=str(out), GLINT_SITE=sysconfig.get_paths()["purelib"])
    # a saved preference keeps the splash screen off the view
    subprocess.run(["blender", "-b", "--factory-startup", "--python-expr",
                    "import bpy; bpy.context.preferences.view.show_splash = False; "
                    "bpy.ops.wm.save_userpref()"], env=env, capture_output=True,
                   timeout=120, check=False)
    command = ["xvfb-run", "-a", "-s", SCREEN, "blender", "--python",
               str(ROOT / "tests" / "viewport" / "window_checks.py")]
    done = subprocess.run(command, env=env, capture_output=True, text=True,
                          timeout=timeout, check=False)
    (out / "blender.log").write_text(done.stdout + done.stderr)
    path = out / "results.json"
    if not path.exists():
        raise SystemExit(f"test-viewport: Blender wrote no results (exit {done.returncode}); "
                         f"see {out / 'blender.log'}")
    return json.loads(path.read_text())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.viewport.run")
    parser.add_argument("--probe", action="store_true",
                        help="only say whether the window tests can run here")
    parser.add_argument("--out", default=None, help="folder for screenshots and results")
    parser.add_argument("--timeout", type=int, default=600)
    args = parser.parse_args(argv)
    why = blocker()
    if args.probe:
        print("window tests (make test-viewport): "
              + (f"not run here: {why}" if why else "can run here; run make test-viewport"))
        return 0
    if why:
        print(f"test-viewport: cannot run: {why}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="glint_viewport_"))
    results = run(out, args.timeout)
    print(f"test-viewport: Blender {results.get('blender')} on {results.get('gpu')}; "
          f"screenshots in {out}")
    if "error" in results:
        print(results["error"], file=sys.stderr)
        return 1
    failed = 0
    for what, path, passes in TARGETS:
        value = lookup(results, path)
        ok = value is not None and passes(value)
        shown = f"{value:.4g}" if isinstance(value, float) else value
        failed += not ok
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {shown}")
    if "world" in results:
        print(f"  world: Glint's longest draws while the map is captured "
              f"{results['world']['draw_ms']} ms (llvmpipe)")
    for key in sorted(k for k in results if k.startswith("speed.")):
        print(f"  speed {key[6:]}: median {results[key]['median_ms']:.1f} ms, "
              f"95th percentile {results[key]['p95_ms']:.1f} ms at {results[key]['size']}")
    (out / "summary.txt").write_text(json.dumps(results, indent=1))
    write_timing(results)
    return 1 if failed else 0


def write_timing(results, folder=ROOT / "tests" / "bench" / "results"):
    """The redraw figures for the benchmark's report (its next run or retime shows them)."""
    speed = {k[len("speed."):]: v for k, v in results.items() if k.startswith("speed.")}
    if not speed:
        return
    from tests.bench.methods import code_digest
    timing = {"blender": results.get("blender"), "gpu": results.get("gpu"),
              "size": next(iter(speed.values()))["size"], "redraw_ms": speed,
              "code": {"digest": code_digest()}}
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / "viewport_timing.json.tmp"
    tmp.write_text(json.dumps(timing, indent=1))
    tmp.replace(folder / "viewport_timing.json")


if __name__ == "__main__":
    sys.exit(main())
