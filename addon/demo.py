"""``make demo``: bake a demo scene to EXRs, point sampling next to Glint, with PNG previews.

Bakes frames of ``blend_files/sunset_glitter.blend`` twice through the bake's
own command line (Glint, then point sampling for comparison), then writes:

    out/demo/glint/glint_####.exr   the Glint frames (the product)
    out/demo/point/point_####.exr   point sampling, for comparison
    out/demo/compare.png            point sampling | Glint, first frame: the water
                                    (combined pass: glint, sky reflection, water colour)
    out/demo/glint.png              the same, the glint pass alone
    out/demo/frames.png             contact sheet of the water: each row a frame
    out/demo/glint_frames.png       the same, the glint pass alone

A rerun skips frames that are up to date.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from . import cli, exr
from .preview import side_by_side, stack, tone_map, write_png

ROOT = Path(__file__).resolve().parent.parent


def pass_rgb(channels, prefix):
    return np.stack([channels[prefix + c] for c in "RGB"], -1)


def sky_behind():
    """The World as the scene camera sees it (bottom-first), to fill the previews where
    there is no sea: the bake leaves those pixels transparent, as it should."""
    import bpy

    from . import scene as glint_scene
    from . import world
    from .core.environment import env_sample
    from .core.geometry import Camera, normalize, pixel_rays
    scene = bpy.context.scene
    view, projection, width, height = glint_scene.camera_matrices(scene)
    rays = pixel_rays(Camera(view, projection, width, height))
    env = world.environment_map(scene, height=256)  # the add-on is unregistered by now
    return env_sample(env, normalize(rays.direction), 0.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m addon.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--blend", default=str(ROOT / "blend_files" / "sunset_glitter.blend"))
    parser.add_argument("--frames", default="1-8")
    parser.add_argument("--out", default="out/demo")
    parser.add_argument("--backend", choices=("gpu", "numpy"), default="gpu")
    parser.add_argument("--exposure", type=float, default=0.6,
                        help="exposure of the water previews")
    parser.add_argument("--glint-exposure", type=float, default=0.05,
                        help="exposure of the glint-only preview")
    args = parser.parse_args(argv)
    out = Path(args.out).resolve()
    runs = (("glint", "FULL_ELLIPTICAL"), ("point", "OFF"))
    for name, mode in runs:
        status = cli.main(["bake", args.blend, "--frames", args.frames, "--backend",
                           args.backend, "--antialiasing", mode,
                           "--out", str(out / name / f"{name}_####.exr")])
        if status != cli.EXIT_OK:
            return status
    rows, glint_rows = [], []
    background = sky_behind()
    for glint_path in sorted((out / "glint").glob("glint_*.exr")):
        point_path = out / "point" / glint_path.name.replace("glint_", "point_")
        if not point_path.exists():
            continue
        water, glint = [], []
        for path in (point_path, glint_path):
            _layer, channels = exr.one_layer(exr.read_channels(path)[0])
            over = (pass_rgb(channels, "Combined.")
                    + (1.0 - channels["Combined.A"][..., None]) * background)
            water.append(tone_map(over, args.exposure, reinhard=True))
            glint.append(tone_map(pass_rgb(channels, "Glint."), args.glint_exposure))
        rows.append(side_by_side(water))
        glint_rows.append(side_by_side(glint))
    if not rows:
        print("glint demo: no frames were baked", file=sys.stderr)
        return cli.EXIT_FAILED
    write_png(out / "compare.png", rows[0])
    write_png(out / "glint.png", glint_rows[0])
    write_png(out / "frames.png", stack(rows))
    write_png(out / "glint_frames.png", stack(glint_rows))
    print(f"glint demo: EXRs in {out / 'glint'} (point sampling in {out / 'point'}); "
          f"previews {out / 'compare.png'}, {out / 'glint.png'}, {out / 'frames.png'} and "
          f"{out / 'glint_frames.png'} (left: point sampling, right: Glint)")
    return cli.EXIT_OK


if __name__ == "__main__":
    cli.run_and_exit(main)  # without the teardown the bpy 4.2 wheel crashes in
