"""``make demo``: render the glitter-path scene, point sampling next to Glint.

``--backend gpu`` (the default) draws with the GLSL offscreen through the bpy
wheel (a real GPU where there is one, Mesa's llvmpipe otherwise);
``--backend numpy`` uses the numpy core.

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
from .core.scenes import SCENES, Scene
from .preview import side_by_side, stack, tone_map, write_png


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m addon.demo", description=__doc__)
    parser.add_argument("--scene", choices=sorted(SCENES), default="glitter")
    parser.add_argument("--size", default="320x180", help="WIDTHxHEIGHT (default 320x180)")
    parser.add_argument("--frames", type=int, default=6)
    parser.add_argument("--out", default="out/demo")
    parser.add_argument("--exposure", type=float, default=12.0)
    parser.add_argument("--backend", choices=("gpu", "numpy"), default="gpu")
    args = parser.parse_args(argv)
    try:
        width, height = (int(v) for v in args.size.lower().split("x"))
        if not (8 <= width <= 8192 and 8 <= height <= 8192) or not 1 <= args.frames <= 240:
            raise ValueError
    except ValueError:
        print(f"error: --size must be WIDTHxHEIGHT between 8 and 8192 and --frames 1-240, "
              f"got {args.size!r} and {args.frames}", file=sys.stderr)
        return 2
    try:
        renderer = make_renderer(args.backend)
    except ImportError as err:
        print(f"error: the gpu backend needs the bpy wheel ({err}); run 'make setup' or "
              "pass --backend numpy", file=sys.stderr)
        return 2
    out = Path(args.out)
    scene = SCENES[args.scene]()
    rows = []
    for frame in range(args.frames):
        shot = scene.at_frame(frame)
        start = time.perf_counter()
        pair = [tone_map(renderer(shot, Settings(mode), width, height)["glint"], args.exposure)
                for mode in ("OFF", "FULL_ELLIPTICAL")]
        rows.append(side_by_side(pair))
        print(f"frame {frame + 1}/{args.frames}: {time.perf_counter() - start:.2f} s")
    write_png(out / "compare.png", rows[0])
    write_png(out / "frames.png", stack(rows))
    print(f"wrote {out / 'compare.png'} and {out / 'frames.png'} "
          f"(left: point sampling, right: Glint; backend {args.backend})")
    return 0


def make_renderer(backend):
    """A function (scene, settings, width, height) -> passes, for a backend."""
    if backend == "numpy":
        def numpy_render(scene: Scene, settings, width, height):
            return render(scene.waves, scene.camera(width, height), scene.light, scene.t0,
                          scene.t1, settings)
        return numpy_render
    from .render import renderer
    from .render.context import ensure_gpu
    ensure_gpu()

    def gpu_render(scene: Scene, settings, width, height):
        cam = scene.camera(width, height)
        return renderer.render_offscreen(renderer.Frame(
            scene.waves, scene.light, scene.t0, scene.t1, settings, cam.view, cam.projection,
            width, height))
    return gpu_render


if __name__ == "__main__":
    sys.exit(main())
