"""``make demo``: bake a demo scene to EXRs, point sampling next to Glint, with PNG previews.

Bakes frames of ``blend_files/sunset_glitter.blend`` twice through the bake's
own command line (Glint, then point sampling for comparison), then writes:

    out/demo/glint/glint_####.exr   the Glint frames (the product)
    out/demo/point/point_####.exr   point sampling, for comparison
    out/demo/compare.png            point sampling | Glint, first frame
    out/demo/frames.png             contact sheet: each row a frame, point | Glint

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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m addon.demo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--blend", default=str(ROOT / "blend_files" / "sunset_glitter.blend"))
    parser.add_argument("--frames", default="1-8")
    parser.add_argument("--out", default="out/demo")
    parser.add_argument("--backend", choices=("gpu", "numpy"), default="gpu")
    parser.add_argument("--exposure", type=float, default=0.05)
    args = parser.parse_args(argv)
    out = Path(args.out).resolve()
    runs = (("glint", "FULL_ELLIPTICAL"), ("point", "OFF"))
    for name, mode in runs:
        status = cli.main(["bake", args.blend, "--frames", args.frames, "--backend",
                           args.backend, "--antialiasing", mode,
                           "--out", str(out / name / f"{name}_####.exr")])
        if status != cli.EXIT_OK:
            return status
    rows = []
    for glint_path in sorted((out / "glint").glob("glint_*.exr")):
        point_path = out / "point" / glint_path.name.replace("glint_", "point_")
        if not point_path.exists():
            continue
        pair = []
        for path in (point_path, glint_path):
            channels, _ = exr.read_channels(path)
            rgb = np.stack([channels["R"], channels["G"], channels["B"]], -1)
            pair.append(tone_map(rgb, args.exposure))
        rows.append(side_by_side(pair))
    if not rows:
        print("glint demo: no frames were baked", file=sys.stderr)
        return cli.EXIT_FAILED
    write_png(out / "compare.png", rows[0])
    write_png(out / "frames.png", stack(rows))
    print(f"glint demo: EXRs in {out / 'glint'} (point sampling in {out / 'point'}); "
          f"previews {out / 'compare.png'} and {out / 'frames.png'} (left: point sampling, "
          "right: Glint)")
    return cli.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
