"""``make demo``: render the glitter-path scene with the numpy core, point sampling next to Glint.

Writes ``out/demo/compare.png`` (point sampling | Glint, one frame) and
``out/demo/frames.png`` (a contact sheet of consecutive frames, point sampling
on the left, Glint on the right: the left column flickers, the right does not).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .core import Settings, render
from .core.scenes import SCENES
from .preview import side_by_side, stack, tone_map, write_png


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m addon.demo", description=__doc__)
    parser.add_argument("--scene", choices=sorted(SCENES), default="glitter")
    parser.add_argument("--size", default="320x180", help="WIDTHxHEIGHT (default 320x180)")
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--out", default="out/demo")
    parser.add_argument("--exposure", type=float, default=12.0)
    args = parser.parse_args(argv)
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
        if not (8 <= width <= 8192 and 8 <= height <= 8192) or not 1 <= args.frames <= 240:
            raise ValueError
    except ValueError:
        print(f"error: --size must be WIDTHxHEIGHT between 8 and 8192 and --frames 1-240, "
              f"got {args.size!r} and {args.frames}", file=sys.stderr)
        return 2
    out = Path(args.out)
    scene = SCENES[args.scene]()
    camera = scene.camera(width, height)
    rows = []
    for frame in range(args.frames):
        shot = scene.at_frame(frame)
        start = time.perf_counter()
        pair = [tone_map(render(shot.waves, camera, shot.light, shot.t0, shot.t1,
                                Settings(mode))["glint"], args.exposure)
                for mode in ("OFF", "FULL_ELLIPTICAL")]
        rows.append(side_by_side(pair))
        print(f"frame {frame + 1}/{args.frames}: {time.perf_counter() - start:.2f} s")
    write_png(out / "compare.png", rows[0])
    write_png(out / "frames.png", stack(rows))
    print(f"wrote {out / 'compare.png'} and {out / 'frames.png'} "
          "(left: point sampling, right: Glint)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
