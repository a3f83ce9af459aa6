"""Where Glint's extra per-pixel work goes, counted rather than timed: the instructions the
fragment shader executes in one draw, under valgrind's callgrind on llvmpipe.

    python -m tests.bench.ir_profile [--scenes calm,glitter] [--size W H] [--out DIR]

Timing probes on this 2-core VM scatter by 0.1 or more in the ratio to point sampling, from
run to run, which hides any one piece of the method.  An instruction count repeats to a
millionth (calm, point sampling: 354,854,230 to 354,854,801 in three runs).  A count is not
a time (a division or a texel fetch costs more than an add), but a piece's share of the
count says what taking it out could save.

Each stage below is drawn once at ``--size`` (default the benchmark's 1280x720), in a fresh
process under callgrind.  The count is the sum over the JIT-compiled code, nearly all of it
the fragment shader (the vertex shader runs for four vertices); the set-up, the compiler
and Python are left out.  The stages are:

- the methods point sampling, the circular paper method (``glint_full``, no cells),
  ``glint_uncut`` (elliptical lobe and footprint) and Glint (its cells too);
- the circular method with one piece of its per-pixel work replaced by a cheap expression
  of the same inputs (``ABLATIONS``, text substitutions in the GLSL).  The circular method
  has no cells, so no loop's trip count depends on the values the probe changes, and the
  difference is that piece's own cost.

llvmpipe runs both sides of every branch under a mask (a loop's later passes are the only
work it skips), so each piece costs every pixel here; a GPU skips a branch that no thread
of a warp takes (the report's warp figures).  Needs valgrind (``apt install valgrind``).
Writes ``ir_profile.json``, which the benchmark's report shows when present.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

from tests.bench.methods import RESULTS, code_state, write_text
from tests.bench.references import ROOT

SCENE_NAMES = ("calm", "glitter", "moving_light", "grazing")
M = "method_lib.glsl"

METHODS = {"point": "point", "circular": "glint_full", "uncut": "glint_uncut",
           "glint": "glint_full_elliptical"}
# name -> (what it takes out of glint_full, [(shader file, text, replacement)])
ABLATIONS = {
    "second_end": ("the shutter's start: each wave's sine and turn (the loops' second "
                   "slope sum stays)",
                   [(M, "  slopes_a += a * (has_flag(FLAG_STATIC) ? c_a : wave_turn(c_a, s_a, "
                        "turn)) * k;",
                     "  slopes_a += a * c * k.yx;")]),
    "band_weights": ("the soft band's per-wave weight (screen frequency, smoothstep)",
                     [(M, "    float weight = nyquist_weight(screen_frequency(k, ray.dpdx, "
                          "ray.dpdy), u_band.x, u_band.y);",
                       "    float weight = 0.7 + 0.01 * k.x;")]),
    "band_covariance": ("the soft band's per-wave slope covariance (aliasing_covariance)",
                        [(M, "    slope_cov += aliasing_covariance(k, amplitude, weight);",
                          "    slope_cov[0][0] += weight;")]),
    "line_integral": ("the table's line integral (two filtered 3-D fetches)",
                      [(M, "    blurred = line_integral(h, u0, u1, s2, a_used);",
                        "    blurred = 0.5 * exact;")]),
    "covariance": ("the lobe's covariance in reflection space (rdf_covariance at both ends, "
                   "and the view's spread)",
                   [(M, "  mat2 cov = 0.5 * (rdf_covariance(a.k0, a.k1, slope_cov, e_along, "
                        "axis_q)\n"
                        "                    + rdf_covariance(b.k0, b.k1, slope_cov, e_along, "
                        "axis_q))\n"
                        "             + view_covariance(g_x, g_y, e_along, axis_q);",
                     "  mat2 cov = slope_cov * (a.j0.x + b.j1.y + e_along.x + g_x.y);")]),
    "jacobians": ("the reflection's Jacobian at each shutter end (rdf_jacobian, in "
                  "shutter_end)",
                  [(M, "  if (jacobian) {\n    rdf_jacobian(incident, slopes, end.j0, end.j1);",
                    "  if (jacobian) {\n    end.j0 = incident * slopes.x;\n"
                    "    end.j1 = incident.yzx * slopes.y;")]),
    "faint_test": ("the faint test before the lookup (an early-out)",
                   [(M, "  if (!(has_flag(FLAG_EARLY_OUT) && faint(h, u0, u1, s2, a_used))) {",
                     "  {")]),
    "arc_coordinates": ("the light's coordinates along the arc and the arc's foot",
                        [(M, "  arc_coordinates(q_a, axis_q, theta_q, l_a, h, u0, u1);",
                          "  h = theta_q * 0.1; u0 = l_a.y; u1 = l_a.z;"),
                         (M, "  vec3 foot = arc_foot(q_a, axis_q, l_a);", "  vec3 foot = l_a;")]),
}
PIECES = ("cells", "elliptical", *ABLATIONS)
JIT_LINE = re.compile(r"^\s*([\d,]+)\s.*\?\?\?:0x[0-9a-fA-F]+ \[\?\?\?\]\s*$")


def stages() -> dict:
    """Every stage's (method, substitutions)."""
    out = {name: (method, []) for name, method in METHODS.items()}
    out.update({f"circular_without_{name}": ("glint_full", subs)
                for name, (_what, subs) in ABLATIONS.items()})
    return out


@contextmanager
def patched_sources(subs):
    """``addon.render.source.source`` returning the shaders with ``subs`` applied, for the
    duration; a substitution whose text is gone from its shader is an error, not a silent
    no-op."""
    from addon.render import source
    original = source.source

    def patched(name):
        text = original(name)
        for file, old, new in subs:
            if file == name:
                if old not in text:
                    raise ValueError(f"{name} no longer holds the text this probe replaces: "
                                     f"{old.splitlines()[0]!r}")
                text = text.replace(old, new)
        return text
    source.source = patched
    try:
        yield
    finally:
        source.source = original


def draw_once(scene: str, stage: str, size) -> None:
    """The child: one draw of ``stage`` on ``scene`` (what callgrind counts)."""
    from addon.core.scenes import SCENES
    from tests.bench.gl_timing import GLRenderer
    from tests.bench.methods import method_frames
    method, subs = stages()[stage]
    with patched_sources(subs):
        gl = GLRenderer(*size)
        gl.prepare(method_frames(SCENES[scene](), method, size)[0])()
        gl.ctx.finish()


def jit_instructions(annotated: str) -> int:
    """The instructions of code with no object file (llvmpipe's JIT) in callgrind_annotate's
    per-function listing."""
    return sum(int(m.group(1).replace(",", "")) for m in map(JIT_LINE.match,
                                                            annotated.splitlines()) if m)


def count(scene: str, stage: str, size) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        env = dict(os.environ, LP_NUM_THREADS="0", PYTHONPATH=str(ROOT))
        run = subprocess.run(
            ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable,
             "-m", "tests.bench.ir_profile", "--child", scene, stage, str(size[0]),
             str(size[1])], cwd=ROOT, env=env, capture_output=True, text=True)
        if run.returncode != 0 or not out.is_file():
            raise RuntimeError(f"callgrind failed on {scene} {stage}: {run.stderr[-2000:]}")
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100",
                                    str(out)], capture_output=True, text=True, check=True)
        return jit_instructions(annotated.stdout)


def shares(counts: dict) -> dict:
    """Glint's extra instructions over point sampling's, split into its pieces: the cells
    (Glint - uncut), the elliptical lobe and footprint (uncut - circular), each ablation
    (circular - circular without it), and the rest."""
    extra = counts["glint"] - counts["point"]
    pieces = {"cells": counts["glint"] - counts["uncut"],
              "elliptical": counts["uncut"] - counts["circular"]}
    pieces.update({name: counts["circular"] - counts[f"circular_without_{name}"]
                   for name in ABLATIONS})
    pieces["rest"] = extra - sum(pieces.values())
    return {"extra": extra, "ratio": counts["glint"] / counts["point"],
            "pieces": {k: v / extra for k, v in pieces.items()}}


def profile(scenes=SCENE_NAMES, size=(1280, 720), out_dir=RESULTS, workers=None) -> dict:
    for tool in ("valgrind", "callgrind_annotate"):
        if shutil.which(tool) is None:
            raise RuntimeError(f"{tool} is missing (apt install valgrind)")
    jobs = [(scene, stage) for scene in scenes for stage in stages()]
    with ThreadPoolExecutor(workers or os.cpu_count() or 1) as pool:
        counted = list(pool.map(lambda job: count(*job, size), jobs))
    result = {"size": list(size), "what": {name: what for name, (what, _) in ABLATIONS.items()},
              "scenes": {}, "code": code_state()}
    for scene in scenes:
        counts = {stage: n for (s, stage), n in zip(jobs, counted, strict=True) if s == scene}
        result["scenes"][scene] = {"counts": counts, **shares(counts)}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_text(out_dir / "ir_profile.json", json.dumps(result, indent=2))
    return result


LABELS = {"cells": "cells", "elliptical": "elliptical lobe + footprint",
          "second_end": "shutter's start", "band_weights": "band weights",
          "band_covariance": "band covariance",
          "line_integral": "line integral", "covariance": "RDF covariance",
          "jacobians": "Jacobians", "faint_test": "faint test",
          "arc_coordinates": "arc coordinates", "rest": "rest"}


def table(result: dict) -> list[str]:
    """The report's lines: per scene, instructions of point and Glint, and the shares of
    Glint's extra."""
    keys = (*PIECES, "rest")
    lines = ["| scene | point (M) | Glint (M) | ratio | " + " | ".join(LABELS[k] for k in keys)
             + " |", "|---|---|---|---|" + "---|" * len(keys)]
    for scene, e in result["scenes"].items():
        c = e["counts"]
        lines.append(f"| {scene} | {c['point'] / 1e6:.0f} | {c['glint'] / 1e6:.0f} | "
                     f"{e['ratio']:.2f} | " + " | ".join(f"{round(100 * e['pieces'][k])} %"
                                                         for k in keys) + " |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench.ir_profile",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", default=",".join(SCENE_NAMES))
    parser.add_argument("--size", type=int, nargs=2, default=(1280, 720))
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        scene, stage, w, h = args.child
        draw_once(scene, stage, (int(w), int(h)))
        return 0
    scenes = [s for s in args.scenes.split(",") if s]
    unknown = sorted(set(scenes) - set(SCENE_NAMES))
    if unknown or min(args.size) < 1:
        parser.error(f"unknown scenes {unknown}" if unknown else "--size must be positive")
    try:
        result = profile(scenes, tuple(args.size), args.out)
    except RuntimeError as error:
        print(f"ir_profile: {error}", file=sys.stderr)
        return 2
    print("\n".join(table(result)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
