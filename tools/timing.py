"""GPU frame times of the antialiasing modes, median of runs, readback included.

    .venv/bin/python tools/timing.py [WIDTHxHEIGHT] [RUNS]

A first measurement for the benchmark issue: every mode of every core scene
rendered offscreen in one process, so the ratios between modes hold.  Two
figures per mode: the draw alone (synchronised by a one-pixel readback) and
the whole offscreen render with the full float readback of both passes.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # noqa: F401  (the wheel provides gpu once bpy is imported)
import gpu
import numpy as np

from addon.core import Settings
from addon.core.scenes import SCENES
from addon.render import renderer
from addon.render.context import ensure_gpu


def main():
    size = sys.argv[1] if len(sys.argv) > 1 else "1280x720"
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    width, height = (int(v) for v in size.split("x"))
    device = ensure_gpu()
    modes = ("OFF", "TEMPORAL", "SPATIAL", "FULL", "FULL_ELLIPTICAL")
    print(f"{device}, {width}x{height}, median of {runs} runs, ms per frame")
    print(f"{'scene':14s} {'waves':>5s} " + " ".join(f"{m:>15s}" for m in modes)
          + "  full_ell/off")
    for name, make in SCENES.items():
        scene = make()
        cam = scene.camera(width, height)
        row = {}
        for mode in modes:
            frame = renderer.Frame(scene.waves, scene.light, scene.t0, scene.t1, Settings(mode),
                                   cam.view, cam.projection, width, height)
            renderer.render_offscreen(frame)  # compile and upload outside the timing
            row[mode] = 1000.0 * draw_time(frame, runs)
            full = []
            for _ in range(runs):
                start = time.perf_counter()
                renderer.render_offscreen(frame)
                full.append(time.perf_counter() - start)
            row[mode + "_full"] = 1000.0 * float(np.median(full))
        print(f"{name:14s} {len(scene.waves):5d} " + " ".join(f"{row[m]:15.1f}" for m in modes)
              + f"  {row['FULL_ELLIPTICAL'] / row['OFF']:.2f}   (with readback: "
              + ", ".join(f"{row[m + '_full']:.0f}" for m in modes) + ")")


def draw_time(frame, runs):
    """Median seconds of the draw alone into a float target, synchronised by reading 1 px."""
    tex = gpu.types.GPUTexture((frame.width, frame.height), format="RGBA32F")
    tex2 = gpu.types.GPUTexture((frame.width, frame.height), format="RGBA32F")
    fb = gpu.types.GPUFrameBuffer(color_slots=(tex, tex2))
    times = []
    with fb.bind():
        for _ in range(runs):
            start = time.perf_counter()
            renderer.draw(frame, "data")
            fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
            times.append(time.perf_counter() - start)
    return float(np.median(times))


if __name__ == "__main__":
    main()
