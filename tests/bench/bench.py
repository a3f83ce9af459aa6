"""Benchmark: error against time for Glint, point sampling and supersampling, in one run.

    python -m tests.bench.bench [--quick] [--out DIR]

Every method draws through the same GPU pipeline (the add-on's renderer; Mesa
llvmpipe here).  Supersampling is point samples, the Halton supersampler's
(``core.supersample``) or N x N regular sub-pixel offsets x M frame times,
summed on the GPU and read back once.  Errors are against the core's
brute-force reference (its own noise is reported next to them); times are
medians of runs in this one process, so ratios hold.  A time is the GPU work
of a frame's draws: a supersampling time is its pass count times what one pass
costs among many (``pass_draws``: a run of passes drawn and read back once, its
time shared out), which keeps 8x8x8 at 1280x720 affordable; Glint's is one
draw.  Reading the passes back, which the bake does once a frame whatever the
method, is timed apart (``readback_ms``): added to every method it only
flattens the ratios.

``--retime`` measures the times again for an existing summary.json (all
methods in one process) and rewrites the outputs, keeping the errors.

Writes summary.json, report.md and PNG plots into tests/bench/results/ (or
``--out DIR``: the tests write elsewhere, so that a test run never replaces the
figures of a full run).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import time
from dataclasses import replace as copy
from pathlib import Path

import bpy  # the wheel provides gpu once bpy is imported
import gpu
import numpy as np

from addon.cli import run_and_exit
from addon.core import Settings, supersample
from addon.core.rdf import SHARP_SHARES
from addon.core.reference import relative_l2
from addon.core.scenes import SCENES, sky_map
from addon.preview import side_by_side, tone_map, write_png
from addon.render import renderer
from addon.render.context import ensure_gpu
from tests.bench import ir_profile, references
from tests.bench.methods import (
    GLINT,
    HALTON_BEYOND,
    HALTON_COUNTS,
    OVERHEAD_METHODS,
    PUBLISHED,
    RESULTS,
    code_state,
    frame_of,
    halton,
    method_frames,
    passes_of,
    supersampling,
    write_text,
)

CONFIGS = {
    "quick": dict(error=(96, 54), half=(48, 27), frames=3, ss=(1, 2, 4),
                  halton=(1, 2, 4, 8, 16, 32, 64), halton_beyond=(128, 256),
                  timing=(160, 90),
                  ref=dict.fromkeys(SCENES, (48, 24, 6)),
                  # a sphere light, a sun and the lake: the quick run checks the pipeline.
                  # The skips at the timing size, 3 runs: at 640x360, 11 runs, they were
                  # 270 of the run's 330 s in make test; at 320x180 (and the methods'
                  # timing there) 90 and 80 of 204 s alone, 363 s in make test
                  runs=5, scenes=("calm", "glitter", "calm_lake"), skip_timing=(160, 90),
                  skip_runs=3, overhead_runs=9,
                  bake_frames=2,
                  cost_counts=(8, 32), workers=1),
    # The references' strata a pixel (the pilot saw it lit, near such a pixel, far) per
    # scene, split as tests/bench/references.py explains: measured noise 0.5, 1.8, 1.3
    # and 1.6 % (calm, open sea, moving light, grazing) in 7, 950, 181 and 279 s of one
    # core, 12 minutes on two; the dusk 0.8 % in 9 s and the calm lake 0.08 % in 1 s
    # (frame 0).  The open sea's noise falls at the plain Monte-Carlo
    # rate (its glints are smaller than a stratum): at 220 strata it read 2.6 % on
    # frame 0.  The errors are also given with the noise removed.
    "full": dict(error=(320, 180), half=(160, 90), frames=8, ss=(1, 2, 4, 8),
                 halton=HALTON_COUNTS, halton_beyond=HALTON_BEYOND, timing=(1280, 720),
                 runs=5,
                 scenes=tuple(SCENES), table=(64, 129, 257), overhead_runs=15, bake_frames=6,
                 cost_counts=(8, 16, 32, 64), workers=2,
                 ref={"calm": (64, 32, 6), "glitter": (312, 156, 26),
                      "moving_light": (116, 58, 10), "grazing": (250, 125, 21),
                      "dusk": (96, 48, 8), "calm_lake": (64, 32, 6)}),
}
REF_DEFAULT = (24, None, None)


def halton_run(scene, size, env=None) -> list:
    """The Halton supersampler's draw as it renders: one draw of as many passes as a draw
    takes (``supersample.samples_per_draw``: each pixel loops over them), timed per pass
    (``timed_runs``).  On llvmpipe at 320x180 a pass in a draw of 64 (0.12.8) cost 0.4 to
    0.9 of point sampling's draw, where a shader of one pass (0.12.7's, without the loop)
    cost 0.5 to 1.0 drawn 64 times and read back once, and 0.8 to 1.0 waiting on its own
    readback, 0.12.7's charge (docs/performance.md, "The baseline's pass, as it
    renders"); in a draw of 256 (0.12.9's run) 0.38 to 0.66."""
    return method_frames(scene, f"halton_{supersample.samples_per_draw(len(scene.waves))}",
                         size, env)


def pass_draws(scene, names, size, env=None) -> dict:
    """The draws of each distinct kind the methods take, label -> (frames, switches):
    every Glint variant (one draw), a run of the Halton supersampler's passes
    (``halton_run``: ``halton_pass``), the grid's eight of ``ss_2x2x2`` (``grid_pass``),
    and point sampling, which the others are paired with."""
    draws = {"point": [frame_of(scene, GLINT["point"], size, env)]}
    for name in names:
        if name in GLINT:
            draws[name] = [frame_of(scene, GLINT[name], size, env)]
        elif name.startswith("halton_"):
            draws["halton_pass"] = halton_run(scene, size, env)
        elif name.startswith("ss_"):
            draws["grid_pass"] = method_frames(scene, "ss_2x2x2", size, env)
    return {label: (frames, {}) for label, frames in draws.items()}


def pass_ratio_of(name, medians) -> float:
    """The median ratio of a method's pass to point sampling's draw (``medians``: label
    -> median of ``pass_draws``' per-run ratios): the Halton supersampler's
    ``halton_pass``, the grid's ``grid_pass``."""
    return medians["halton_pass" if name.startswith("halton_") else "grid_pass"
                   if name.startswith("ss_") else name]


def methods_ms(scene, names, size, runs, env=None) -> dict:
    """Each method's frame time, paired with point sampling's: every distinct draw
    (``pass_draws``) timed one after another in each of ``runs`` runs, and a method's
    time is its pass count times the median of its pass's per-run ratio to point
    sampling's draw (``pass_ratio_of``), times point sampling's median.  A ratio of
    neighbours in time is what this shared VM's drift disturbs least; ``pass_ratio``
    keeps the ratios' spread.
    Reading the passes back is the bake's cost, the same for every method, and is timed
    apart (``readback_ms``): the viewport reads nothing back."""
    times = timed_runs(pass_draws(scene, names, size, env), size, runs)
    point = np.asarray(times["point"])
    ratio = {label: np.asarray(t) / point for label, t in times.items()}
    medians = {label: float(np.median(r)) for label, r in ratio.items()}
    return {"point_ms": spread(point), "pass_ratio": {k: spread(v) for k, v in ratio.items()},
            "ms": {name: passes_of(name) * pass_ratio_of(name, medians)
                   * float(np.median(point)) for name in names}}


def equal_error(errors: dict, target: float) -> dict:
    """Where a supersampler's error (sample count -> error) falls to ``target``: the
    first count at or below it and the one before, interpolated in log-log (error falls
    as a power of the count between them); ``samples_at_least`` when none reaches it,
    ``samples_at_most`` when the fewest already do."""
    counts = sorted(errors)
    below = [n for n in counts if errors[n] <= target]
    if not below:
        return {"samples_at_least": counts[-1]}
    hi = below[0]
    if hi == counts[0]:
        return {"samples_at_most": hi}
    lo = counts[counts.index(hi) - 1]
    e_lo, e_hi = errors[lo], errors[hi]  # e_lo > target >= e_hi: lo is above, hi the first below
    frac = np.log(e_lo / target) / np.log(e_lo / e_hi)
    return {"samples": float(np.exp(np.log(lo) + frac * np.log(hi / lo)))}


class HaltonSeries:
    """The Halton supersampler's passes of one frame at growing sample counts (``at``): its
    samples are one sequence, so each count's image is the one before plus the passes
    between, drawn once, and a series goes on from where it stopped."""

    def __init__(self, shot, size, env=None):
        self.frame = frame_of(shot, Settings("OFF"), size, env)
        self.total, self.done = None, 0

    def at(self, count: int) -> dict:
        """The passes (``renderer.render_accumulated``'s dict) at ``count`` samples, at or
        beyond the last count asked for."""
        if count < self.done:
            raise ValueError(f"the series is at {self.done} samples, past {count}")
        if count > self.done:
            chunk = renderer.render_accumulated(renderer.jittered_frames(
                self.frame, count - self.done, self.done))
            part = {k: v * (count - self.done) for k, v in chunk.items()}
            self.total = part if self.total is None else {
                k: self.total[k] + part[k] for k in part}
            self.done = count
        return {k: v / count for k, v in self.total.items()}


def halton_series(shot, size, counts, env=None) -> dict:
    """The Halton supersampler's passes at every sample count of ``counts``."""
    series = HaltonSeries(shot, size, env)
    return {count: series.at(count) for count in sorted(counts)}


def halton_beyond(series, refs, error, target, counts) -> dict:
    """Where Glint's error (``target``) is below the supersampler's at the largest regular
    count (``error``), the series (one ``HaltonSeries`` a frame) goes on through
    ``counts`` until its mean relative L2 over the frames against ``refs`` is at or below
    ``target``: the samples Glint equals are then measured, not bounded.  {str(count):
    error} of the counts it took; none where Glint does not beat the largest count."""
    out = {}
    for count in counts:
        if error <= target:
            break
        error = float(np.mean([relative_l2(s.at(count)["coverage"], r)
                               for s, r in zip(series, refs, strict=True)]))
        out[str(count)] = error
    return out


def readback_ms(size, slots, runs) -> float:
    """Median milliseconds of reading ``slots`` float passes back to numpy (the bake's
    per-frame cost on top of any method's draws)."""
    fb, _targets = renderer.pass_framebuffer(*size)
    reads = []
    with fb.bind():
        for _ in range(runs):
            start = time.perf_counter()
            for slot in range(slots):
                renderer.read_rgba(fb, *size, slot)
            reads.append(time.perf_counter() - start)
    return 1000.0 * float(np.median(reads))


def flicker(images):
    """The norm of the frame-to-frame changes over a sequence."""
    return float(np.sqrt(sum(np.sum((b - a) ** 2) for a, b in itertools.pairwise(images))))


def reference_flicker(refs, stderr):
    """The reference's frame-to-frame change with its own noise taken out:
    E|r1 - r0|^2 = |t1 - t0|^2 + |s0|^2 + |s1|^2 for independent noise s."""
    total = sum(np.sum((b - a) ** 2) - np.sum(sa**2) - np.sum(sb**2)
                for a, b, sa, sb in zip(refs, refs[1:], stderr, stderr[1:], strict=False))
    return float(np.sqrt(max(total, 0.0)))


ENV_REFERENCE = 1024  # samples a pixel of the env pass's reference: the Halton supersampler


def environment_entry(base, cfg) -> dict:
    """The environment pass (analytic sky): its error against the Halton supersampler at
    ``ENV_REFERENCE`` samples (mirror samples of the map's level 0, the brute force's
    estimator), the Halton supersampler's error at each count, the samples at which it
    equals Glint's, and the paired frame times with the pass at the error size."""
    env = sky_map(256)
    size = cfg["error"]
    counts = tuple(cfg["halton"])
    series = halton_series(base, size, (*counts, ENV_REFERENCE), env)
    ref = series[ENV_REFERENCE]["env"]
    names = ["point", "glint_full", "glint_full_elliptical", *halton(counts),
             *supersampling(cfg["ss"])]
    out = {"reference": f"halton_{ENV_REFERENCE}", "methods": {}}
    times = methods_ms(base, names, size, cfg["runs"], env)
    without = methods_ms(base, ["glint_full_elliptical"], size, cfg["runs"])
    for name in names:
        img = (series[passes_of(name)] if name.startswith("halton_") else
               renderer.render_accumulated(method_frames(base, name, size, env)))["env"]
        out["methods"][name] = {"rel_l2_env": relative_l2(img, ref),
                                "ms_per_frame": times["ms"][name]}
    glint = out["methods"]["glint_full_elliptical"]
    out["glint_ms_without_env"] = without["ms"]["glint_full_elliptical"]
    out["env_cost_ms"] = glint["ms_per_frame"] - out["glint_ms_without_env"]
    out["equal_error"] = equal_error({n: out["methods"][f"halton_{n}"]["rel_l2_env"]
                                      for n in counts}, glint["rel_l2_env"])
    if "samples" in out["equal_error"]:
        out["equal_error"]["speedup"] = (out["equal_error"]["samples"]
                                         * times["ms"]["halton_1"] / glint["ms_per_frame"])
    out["env_map_bytes"] = env.nbytes
    return out


# Each skip, switched off alone: (method Settings changes, renderer.SWITCHES changes, shot)
SKIPS = {
    "early_out": ({"early_out": False}, {}, "base"),
    "cull": ({"cull": False}, {}, "base"),
    "early_out+cull": ({"early_out": False, "cull": False}, {}, "base"),
    "specialize": ({}, {"specialize": False}, "base"),
    "static": ({}, {"static": False}, "still"),          # shutter 0: one time
    "all": ({"early_out": False, "cull": False},
            {"specialize": False, "static": False}, "base"),
    "hidden_light": ({"hidden_light": False}, {}, "night"),  # the sun 3 degrees down
}
# The early-outs are compiled out where branches are masks (frame.DEVICE: llvmpipe); to
# measure what they cost there, the skips that switch them off compare with them kept.
ON_SWITCHES = {name: {"early_out_on_cpu": True}
               for name, (changes, _, _) in SKIPS.items() if "early_out" in changes}


def skip_shots(base):
    night = copy(base, light=copy(base.light, position=(
        np.cos(np.radians(3.0)), 0.0, -np.sin(np.radians(3.0)))))
    return {"base": base, "still": copy(base, shutter=0.0), "night": night}


def timed_draws(cases, size, runs):
    """(fastest, median) ms of one draw per case, the cases interleaved run by run so that
    drift and other load spread over all of them alike.  This machine is a shared VM
    whose medians wander by tens of percent; the fastest run is the steadier figure."""
    return {name: (float(np.min(t)), float(np.median(t)))
            for name, t in timed_runs(cases, size, runs).items()}


def timed_runs(cases, size, runs):
    """Every run's ms of one pass per case (``runs`` of them, after one untimed warm-up),
    the cases drawn one after another in each run: run i of two cases are neighbours in
    time, so their ratio is the one the machine's drift disturbs least.  A case is a
    frame or a list of them, drawn back to back and read back once: its time is shared
    out over the point samples its draws sum (``frame.samples_of``), so that a list of
    one frame is that draw's time and a supersampler's its time a pass."""
    fb, _targets = renderer.pass_framebuffer(*size)
    times = {name: [] for name in cases}
    with fb.bind():
        gpu.state.depth_test_set("NONE")
        for _ in range(runs + 1):
            for name, (case, switches) in cases.items():
                frames = case if isinstance(case, list) else [case]
                samples = sum(renderer.samples_of(frame) for frame in frames)
                with renderer.switched(**switches):
                    renderer.draw_summed(frames)  # compile, upload: untimed
                    fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
                    start = time.perf_counter()
                    renderer.draw_summed(frames)  # as render_accumulated draws them
                    fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
                    times[name].append((time.perf_counter() - start) / samples)
    return {name: [1000.0 * v for v in t[1:]] for name, t in times.items()}


def spread(values) -> dict:
    """Median, quartiles and range of a list of figures."""
    q1, median, q3 = (float(v) for v in np.percentile(values, (25, 50, 75)))
    return {"median": median, "q1": q1, "q3": q3, "min": float(np.min(values)),
            "max": float(np.max(values)), "runs": len(values)}


def half_size_entry(scene_name, shots, cfg, refs) -> dict:
    """Glint's error and the Halton supersampler's at half the error size, against
    references of their own (the same strata a pixel): whether the samples at which the
    two errors meet depend on the resolution."""
    size = cfg["half"]
    glint = [renderer.render_accumulated(method_frames(shot, "glint_full_elliptical", size))[
        "coverage"] for shot in shots]
    series = [HaltonSeries(shot, size) for shot in shots]
    err = lambda images: float(np.mean([relative_l2(c, r[0]) for c, r in  # noqa: E731
                                        zip(images, refs, strict=True)]))
    halton_err = {n: err([s.at(n)["coverage"] for s in series]) for n in cfg["halton"]}
    glint_err = err(glint)
    beyond = halton_beyond(series, [r[0] for r in refs], halton_err[max(halton_err)],
                           glint_err, cfg["halton_beyond"])
    halton_err.update({int(n): e for n, e in beyond.items()})
    out = {"size": list(size), "glint_rel_l2": glint_err,
           "halton_rel_l2": {str(n): e for n, e in halton_err.items()},
           "reference_noise": float(np.mean([r[2] for r in refs]))}
    out["equal_error"] = equal_error(halton_err, out["glint_rel_l2"])
    return out


def overhead_entry(scene, size, runs) -> dict:
    """Glint's frame time over point sampling's, run by run: point and each Glint variant
    drawn back to back ``runs`` times, the ratio taken within each run (``timed_runs``).
    The median of these paired ratios is the headline's ``overhead_vs_point``; on this
    VM the ratio of two separately taken medians moved by up to 0.4 between runs of
    the whole benchmark, the paired ratios' quartiles show how far it can be trusted.
    ``halton_pass`` is a pass of the Halton supersampler among a draw's run of them
    (``halton_run``), paired the same way: with
    the methods' ratios at the error size (``methods_ms``) it shows whether a ratio
    carries from one resolution to the other."""
    cases = {name: (frame_of(scene, GLINT[name], size), {})
             for name in ("point", *OVERHEAD_METHODS)}
    cases["halton_pass"] = (halton_run(scene, size), {})
    ms = timed_runs(cases, size, runs)
    point = np.asarray(ms["point"])
    return {"point_ms": spread(point), **{
        name: {"ms": spread(ms[name]), "paired_ratio": spread(np.asarray(ms[name]) / point),
               "ratio_of_fastest": float(np.min(ms[name]) / point.min())}
        for name in (*OVERHEAD_METHODS, "halton_pass")}}


def cost_model_entry(size, runs, counts) -> dict:
    """Frame time against wave count on the open sea (``glitter(count)``): a straight line
    a + b n per method, fitted to the fastest of ``runs`` interleaved draws.  b (ms per
    wave) is the wave loop's cost, a what a pixel costs besides it.  The overhead at any
    wave count, (a + b n) / (a_point + b_point n), lies between the ratio of the a's (few
    waves) and that of the b's (many)."""
    from addon.core.scenes import glitter
    names = ("point", "glint_uncut", "glint_full_elliptical")
    cases = {(name, n): (frame_of(glitter(n), GLINT[name], size), {})
             for n in counts for name in names}
    ms = timed_draws(cases, size, runs)
    out = {"counts": list(counts), "size": list(size), "methods": {}}
    for name in names:
        fastest = [ms[(name, n)][0] for n in counts]
        slope, intercept = np.polyfit(np.asarray(counts, float), fastest, 1)
        out["methods"][name] = {"ms": fastest, "fixed_ms": float(intercept),
                                "ms_per_wave": float(slope)}
    return out


def skips_entry(base, ref, cfg) -> dict:
    """Every skip on one scene: frame time with and without it (one process, interleaved)
    and what switching it off changes in the image and in the error."""
    glint = GLINT["glint_full_elliptical"]
    shots = skip_shots(base)
    size = cfg.get("skip_timing", cfg["timing"])
    cases = {"baseline": (frame_of(shots["base"], glint, size), {})}
    for name, (changes, switches, shot) in SKIPS.items():
        cases[f"{name}:on"] = (frame_of(shots[shot], glint, size), ON_SWITCHES.get(name, {}))
        cases[f"{name}:off"] = (frame_of(shots[shot], copy(glint, **changes), size),
                                switches)
    ms = timed_draws(cases, size, cfg.get("skip_runs", max(cfg["runs"], 11)))
    out = {}
    for name, (changes, switches, shot) in SKIPS.items():
        on_frame, off_frame = (frame_of(shots[shot], st, cfg["error"])
                               for st in (glint, copy(glint, **changes)))
        with renderer.switched(**ON_SWITCHES.get(name, {})):
            on = renderer.render_offscreen(on_frame)["coverage"]
        with renderer.switched(**switches):
            off = renderer.render_offscreen(off_frame)["coverage"]
        entry = {"ms_with": ms[f"{name}:on"][0], "ms_without": ms[f"{name}:off"][0],
                 "ms_with_median": ms[f"{name}:on"][1],
                 "ms_without_median": ms[f"{name}:off"][1],
                 "saving": 1.0 - ms[f"{name}:on"][0] / ms[f"{name}:off"][0],
                 "max_abs_coverage_change": float(np.abs(on - off).max()),
                 "shot": shot}
        if shot == "base":
            entry["rel_l2_with"] = relative_l2(on, ref)
            entry["rel_l2_without"] = relative_l2(off, ref)
        out[name] = entry
    out["size"] = list(size)
    out["warp_skips"] = warp_entry(base, size)
    out["unseen_ocean"] = unseen_entry(base, size)
    out["uniform_reuse"] = uniform_reuse_entry(cases["baseline"][0])
    out["table_cache"] = table_cache_entry(cfg.get("table", (16, 33, 65)))
    return out


def error_sources_entry(shot, ref, methods) -> dict:
    """Where Glint's remaining error comes from, each approximation switched off where it
    can be: the circular lobe (the paper's FULL against FULL_ELLIPTICAL uncut, from this
    run's methods), the whole pixel's Gaussian of few waves (uncut against cut into
    cells, ``method.refine_cells``), linear motion within a frame (the numpy core's
    shutter split into 8 arcs against 1, first frame) and, what none of them removes,
    the Gaussian model of few aliasing waves within the cells."""
    from addon.core import render
    cam = shot.camera(*ref.shape[::-1])
    one, eight = (render(shot.waves, cam, shot.light, shot.t0, shot.t1,
                         copy(GLINT["glint_full_elliptical"], segments=n))["coverage"]
                  for n in (1, 8))
    return {"circular_lobe": methods["glint_full"]["rel_l2_coverage"],
            "elliptical_lobe": methods["glint_uncut"]["rel_l2_coverage"],
            "cells": methods["glint_full_elliptical"]["rel_l2_coverage"],
            "one_arc": relative_l2(one, ref), "eight_arcs": relative_l2(eight, ref),
            "motion_image_change": relative_l2(one, eight)}


def warp_entry(base, size, tile=(8, 4)) -> dict:
    """Where a SIMT GPU would skip the early-out's work: the share of the sea's 8x4 tiles
    (one 32-wide warp) in which every sea pixel's early-out fires, per stage, from the
    numpy twin.  llvmpipe runs both sides of every branch under a mask (a branch whose
    condition is false for all pixels still costs its body), so on this machine no
    per-pixel early-out saves time; a GPU skips a branch no thread of a warp takes."""
    from addon.core import render
    from addon.core.method import SKIPPED_LOBE, SKIPPED_LOOKUP
    out = render(base.waves, base.camera(*size), base.light, base.t0, base.t1,
                 GLINT["glint_full_elliptical"])
    tw, th = tile
    h, w = (out["skipped"].shape[0] // th) * th, (out["skipped"].shape[1] // tw) * tw
    sea = (out["alpha"] > 0)[:h, :w]
    skipped = out["skipped"][:h, :w]
    tiles = sea.reshape(h // th, th, w // tw, tw).any(axis=(1, 3))
    entry = {"tile": list(tile)}
    for name, stage in (("lookup", SKIPPED_LOOKUP), ("lobe", SKIPPED_LOBE)):
        fired = (skipped >= stage) | ~sea
        whole = fired.reshape(h // th, th, w // tw, tw).all(axis=(1, 3)) & tiles
        entry[f"{name}_pixels"] = float(((skipped >= stage) & sea).sum() / sea.sum())
        entry[f"{name}_tiles"] = float(whole.sum() / tiles.sum())
    return entry


def unseen_entry(base, size, runs=11) -> dict:
    """An ocean (a 100 m square ahead) while the camera looks the other way: the whole
    draw, set-up included, with and without the out-of-view test."""
    eye = np.asarray(base.eye, np.float64)
    away = copy(base, target=tuple(eye - (np.asarray(base.target) - eye)))
    frame = copy(frame_of(away, GLINT["glint_full_elliptical"], size),
                 extent=(eye[0] + 1.0, eye[1] - 50.0, eye[0] + 101.0, eye[1] + 50.0))
    # with the set-up's reuse off: the set-up is what the test skips
    ms = timed_draws({skip: (frame, {"skip_unseen": skip, "reuse_uniforms": False})
                      for skip in (True, False)}, size, runs)
    return {"ms_with": ms[True][0], "ms_without": ms[False][0]}


def uniform_reuse_entry(frame, calls=50) -> dict:
    """CPU time of issuing an unchanged frame's draw (a still viewport's redraw), with and
    without reuse of its set-up; a tiny target keeps the GPU's share out of it."""
    frame = copy(frame, width=16, height=9)
    fb, _targets = renderer.pass_framebuffer(16, 9)
    result = {}
    with fb.bind():
        for reuse in (True, False):
            with renderer.switched(reuse_uniforms=reuse):
                renderer.draw(frame, "data")
                fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
                start = time.perf_counter()
                for _ in range(calls):
                    renderer.draw(frame, "data")
                fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
                result["ms_with" if reuse else "ms_without"] = (
                    1000.0 * (time.perf_counter() - start) / calls)
    return result


def table_cache_entry(shape) -> dict:
    """Loading the cached line-integral table against computing it (``shape``: the
    default in the full run, a small one in the quick ones)."""
    from addon.core import table
    start = time.perf_counter()
    table.load_table()
    loaded = time.perf_counter() - start
    start = time.perf_counter()
    table.compute_table(shape)
    return {"ms_load_cached_default": 1000.0 * loaded, "computed_shape": list(shape),
            "ms_compute": 1000.0 * (time.perf_counter() - start)}


def bake_throughput_entry(size=(1280, 720), waves=32, frames=4,
                          codecs=("ZIP", "ZIPS", "PIZ", "RLE", "NONE", "PXR24", "DWAA")) -> dict:
    """Bake frames a second, as ``bake.bake`` runs: a scene of ``waves`` waves under a Sky
    Texture World, every pass, float, the GPU backend; each file written on a thread while
    the next frame renders.  The rate counts the frames after the first, whose time holds
    the start-up (the table, the World's capture, the shaders), to the last file written;
    with ZIP (Blender's default) and RLE (the fastest lossless codec).  The profile of a
    frame: the scene's inputs, the GPU's draw alone (a one-pixel read waits for it), the
    rest of the render (read-back, depth, compositing the passes) and the write; and each
    codec's write time and file size on one frame's channels."""
    import tempfile

    import addon
    from addon import bake, exr
    from addon.props import GlintOcean
    from addon.render import renderer
    from tests.support.blender import make_ocean_scene
    if not GlintOcean.is_registered:
        addon.register()
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    ocean, _sun, _cam = make_ocean_scene(scene, resolution=size, render_cells=None)
    ocean.glint.spectrum.count = waves
    bpy.ops.glint.generate_waves()
    world = bpy.data.worlds.new("Sky")
    if world.node_tree is None:
        world.use_nodes = True
    sky = world.node_tree.nodes.new("ShaderNodeTexSky")
    world.node_tree.links.new(sky.outputs["Color"],
                              world.node_tree.nodes["Background"].inputs["Color"])
    scene.world = world
    numbers = list(range(1, frames + 2))
    result = {"size": list(size), "waves": waves, "frames": frames, "rates": {}}
    with tempfile.TemporaryDirectory() as tmp:
        for codec in ("ZIP", "RLE"):
            done = bake.BakeResult()
            steps = bake.bake_steps(scene, numbers, str(Path(tmp) / codec / "t_####.exr"),
                                    report=lambda _line: None, result=done, codec=codec)
            next(steps)
            first = time.perf_counter()
            for _ in steps:
                pass
            result["rates"][codec] = frames / (time.perf_counter() - first)
            if codec == "ZIP":
                per_frame = {k: float(np.median([s[k] for s in done.seconds[1:]]))
                             for k in done.seconds[0]}
                mb = sum(p.stat().st_size for p in done.written[1:]) / frames / 1e6
        inputs = bake.frame_inputs(scene, 1)
        w, h = int(inputs[0].width), int(inputs[0].height)
        fb, _targets = renderer.pass_framebuffer(w, h)
        draws = []
        with fb.bind():
            for _ in range(3):
                start = time.perf_counter()
                fb.clear(color=(0.0, 0.0, 0.0, 0.0))
                renderer.draw(inputs[0], "data")
                fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")
                draws.append(time.perf_counter() - start)
        per_frame["draw"] = float(np.median(draws))
        channels = bake.exr_channels(bake.render_frame(inputs, "gpu"))
        result["codecs"] = {}
        for codec in codecs:
            path = Path(tmp) / f"codec_{codec}.exr"
            spent = []
            for _ in range(3):
                start = time.perf_counter()
                exr.write(path, channels, {exr.MARK: "bench"}, codec=codec)
                spent.append(time.perf_counter() - start)
            result["codecs"][codec] = {"seconds": float(np.median(spent)),
                                       "megabytes": path.stat().st_size / 1e6,
                                       "lossless": codec in ("ZIP", "ZIPS", "PIZ", "RLE",
                                                             "NONE")}
    result.update({"seconds": per_frame, "frames_per_second": result["rates"]["ZIP"],
                   "megabytes_per_frame": mb, "cores": os.cpu_count()})
    return result


def run(config_name: str, out_dir=RESULTS) -> dict:
    cfg = CONFIGS[config_name]
    device = ensure_gpu()
    methods = list(GLINT) + halton(cfg["halton"]) + supersampling(cfg["ss"])
    summary = {"config": config_name, "device": device, "code": code_state(),
               "error_size": cfg["error"], "halton_beyond_counts": list(cfg["halton_beyond"]),
               "timing_size": cfg["timing"], "frames": cfg["frames"], "scenes": {},
               "instruction_profile": instruction_profile(out_dir),
               "viewport_timing": viewport_timing(out_dir),
               "gpu_device_timing": gpu_timing_text(out_dir) or (
                   "no GPU was lent to this task: no GPU timing was possible (the prepared "
                   "script: python -m tests.bench.gl_timing)")}
    started = time.perf_counter()
    strips = []
    # every reference first, on every core, so that nothing else runs while a time is taken
    # (the half size's too: the equal-error point measured at two resolutions)
    jobs = [references.Job(name, f, size, *cfg["ref"].get(name, REF_DEFAULT))
            for size in (cfg["error"], cfg["half"])
            for name in cfg["scenes"] for f in range(cfg["frames"])]
    digest = references.reference_digest()
    summary["references_cached"] = sum(references.cache_path(j, digest).is_file() for j in jobs)
    summary["references"] = len(jobs)
    stage = time.perf_counter()
    computed = dict(zip([(j.scene, j.frame, j.size) for j in jobs],
                        references.compute(jobs, cfg["workers"]), strict=True))
    half = {name: [computed[name, f, cfg["half"]] for f in range(cfg["frames"])]
            for name in cfg["scenes"]}
    summary["reference_wall_seconds"] = time.perf_counter() - stage
    print(f"references: {summary['reference_wall_seconds']:.0f} s on {cfg['workers']} "
          "processes", flush=True)
    for scene_name in cfg["scenes"]:
        base = SCENES[scene_name]()
        shots = [base.at_frame(f) for f in range(cfg["frames"])]
        frames = [computed[scene_name, f, cfg["error"]] for f in range(cfg["frames"])]
        refs, stderr, noise = ([r[i] for r in frames] for i in range(3))
        radiance = float(base.light.radiance[0])
        # Glint's Fresnel factor per pixel, the same for every method at a pixel
        fres = [renderer.render_offscreen(frame_of(shot, Settings("OFF"), cfg["error"]))[
            "fresnel"] for shot in shots]
        ref_beauty = [r * radiance * f for r, f in zip(refs, fres, strict=True)]
        strata = cfg["ref"].get(scene_name, REF_DEFAULT)
        entry = {"reference_noise": float(np.mean(noise)), "methods": {},
                 "reference_seconds": float(sum(r[3] for r in frames)),
                 "reference_strata": dict(zip(("lit", "near", "far"), strata, strict=True))}
        print(f"{scene_name}: reference {entry['reference_seconds']:.0f} s, noise "
              f"{entry['reference_noise']:.3f}", flush=True)
        stage = time.perf_counter()
        outs = {name: [renderer.render_accumulated(method_frames(shot, name, cfg["error"]))
                       for shot in shots] for name in methods if not name.startswith("halton_")}
        series = [HaltonSeries(shot, cfg["error"]) for shot in shots]
        for n in cfg["halton"]:
            outs[f"halton_{n}"] = [s.at(n) for s in series]
        images = {}
        for name in methods:
            cov = [o["coverage"] for o in outs[name]]
            beauty = [o["glint"][..., 0] for o in outs[name]]
            err = float(np.mean([relative_l2(c, r) for c, r in zip(cov, refs, strict=True)]))
            # the reference's noise adds in quadrature: E|x - r|^2 = |x - truth|^2 + |noise|^2
            corrected = float(np.mean([np.sqrt(max(relative_l2(c, r) ** 2 - n ** 2, 0.0))
                                       for c, r, n in zip(cov, refs, noise, strict=True)]))
            err_b = float(np.mean([relative_l2(b, r) for b, r in zip(beauty, ref_beauty,
                                                                     strict=True)]))
            flip_err = hdr_flip(beauty[0], ref_beauty[0])
            flick = flicker(cov) / max(reference_flicker(refs, stderr), 1e-12)
            # the frame's total light over the reference's, over the frames
            light = float(sum(np.sum(c) for c in cov) / max(sum(np.sum(r) for r in refs),
                                                            1e-300))
            entry["methods"][name] = {"rel_l2_coverage": err, "light_ratio": light,
                                      "rel_l2_coverage_noise_corrected": corrected,
                                      "rel_l2_beauty": err_b,
                                      "flip_hdr": flip_err, "flicker_ratio": flick,
                                      "passes": passes_of(name)}
            images[name] = beauty[0]
        beyond_stage = time.perf_counter()
        largest = f"halton_{max(cfg['halton'])}"
        entry["halton_beyond"] = halton_beyond(
            series, refs, entry["methods"][largest]["rel_l2_coverage"],
            entry["methods"]["glint_full_elliptical"]["rel_l2_coverage"],
            cfg["halton_beyond"])
        entry["halton_beyond_seconds"] = time.perf_counter() - beyond_stage
        del series
        # times at the error size: the equal-error speedup is measured where its errors are
        entry["timing"] = methods_ms(shots[0], methods, cfg["error"], cfg["runs"])
        for name, ms in entry["timing"]["ms"].items():
            entry["methods"][name]["ms_per_frame"] = ms
        entry["half_size"] = half_size_entry(scene_name, shots, cfg, half[scene_name])
        entry["overhead"] = overhead_entry(shots[0], cfg["timing"], cfg["overhead_runs"])
        entry["error_sources"] = error_sources_entry(shots[0], refs[0], entry["methods"])
        entry["readback_ms"] = {"glint_passes": readback_ms(cfg["timing"], 2, cfg["runs"]),
                                "with_env": readback_ms(cfg["timing"], 4, cfg["runs"])}
        entry["methods_seconds"] = time.perf_counter() - stage
        print(f"{scene_name}: methods {entry['methods_seconds']:.0f} s", flush=True)
        stage = time.perf_counter()
        entry["environment"] = environment_entry(base, cfg)
        print(f"{scene_name}: environment {time.perf_counter() - stage:.0f} s", flush=True)
        if scene_name == "glitter":  # the open sea: where the skips are judged
            stage = time.perf_counter()
            summary["skips"] = skips_entry(base, refs[0], cfg)
            summary["skips"]["scene"] = scene_name
            print(f"{scene_name}: skips {time.perf_counter() - stage:.0f} s", flush=True)
        summary["scenes"][scene_name] = entry
        strips.append((scene_name, [ref_beauty[0], images["point"],
                                    images[f"halton_{cfg['halton'][-1]}"],
                                    images["glint_full_elliptical"]]))
    stage = time.perf_counter()
    summary["cost_model"] = cost_model_entry(cfg["timing"], cfg["runs"], cfg["cost_counts"])
    print(f"cost model {time.perf_counter() - stage:.0f} s", flush=True)
    summary["bake_throughput"] = bake_throughput_entry(cfg["timing"], frames=cfg["bake_frames"])
    print(f"bake: {summary['bake_throughput']['frames_per_second']:.2f} frames/s", flush=True)
    summary["memory"] = {"table_bytes": renderer.RESOURCES.table_bytes,
                         "env_map_bytes": renderer.RESOURCES.env_bytes,
                         "framebuffer_bytes_at_timing_size": 2 * 16 * cfg["timing"][0]
                         * cfg["timing"][1],
                         "framebuffer_bytes_with_env": 4 * 16 * cfg["timing"][0]
                         * cfg["timing"][1]}
    summary["headline"] = headline(summary)
    summary["seconds"] = time.perf_counter() - started
    write_outputs(summary, strips, out_dir)
    return summary


def gpu_timing_text(out_dir=RESULTS) -> str | None:
    """The report's line for a GPU timing on disk, or None (none, or one of llvmpipe)."""
    path = out_dir / "gpu_timing.json"
    if not path.is_file():
        return None
    t = json.loads(path.read_text())
    if "llvmpipe" in t["device"].lower():
        return None
    ms = t["ms_per_frame"]
    return (f"GPU timing on {t['device']} ({t['size'][0]}x{t['size'][1]}, {t['waves']} "
            f"waves, open sea): Glint {ms['glint_full_elliptical']:.2f} ms, point "
            f"{ms['point']:.2f} ms (overhead {t['overhead_vs_point']:.2f}), Halton "
            f"supersampling at 64 and 512 samples {ms.get('halton_64', float('nan')):.1f} and "
            f"{ms.get('halton_512', float('nan')):.1f} ms")


def side_result(name, out_dir=RESULTS) -> dict | None:
    """A measurement another command writes (``make test-viewport``, ``make
    bench-profile``), from ``out_dir`` or the quick runs' folder, when it measured the code
    that is here now (its ``code`` digest); None otherwise: a report never shows a
    figure of other code."""
    for folder in (Path(out_dir), RESULTS):
        path = folder / name
        if path.is_file():
            data = json.loads(path.read_text())
            if data.get("code", {}).get("digest") == code_state()["digest"]:
                return data
    return None


def viewport_timing(out_dir=RESULTS) -> dict | None:
    """``viewport_timing.json`` (``make test-viewport``) of this code, or None."""
    return side_result("viewport_timing.json", out_dir)


def viewport_timing_lines(timing) -> list[str]:
    """The report's paragraph on redraws in a real Blender window while the view orbits."""
    rows = ["| waves | Glint on: median | 95th percentile | Glint off: median | "
            "95th percentile |", "|---|---|---|---|---|"]
    for waves in sorted({int(k.split("_")[0]) for k in timing["redraw_ms"]}):
        on, off = (timing["redraw_ms"][f"{waves}_waves.{s}"] for s in ("glint", "off"))
        rows.append(f"| {waves} | {on['median_ms']:.0f} ms | {on['p95_ms']:.0f} ms | "
                    f"{off['median_ms']:.0f} ms | {off['p95_ms']:.0f} ms |")
    w, h = timing["size"]
    return ["", f"Redraws of a real 3D view while it orbits (`make test-viewport`: "
            f"Blender {timing['blender']} on {timing['gpu']}, a {w}x{h} region, 24 views, "
            "`wm.redraw_timer`, Blender's own drawing included):", "", *rows]


def instruction_profile(out_dir=RESULTS) -> dict | None:
    """``ir_profile.json`` (``make bench-profile``) of this code, or None."""
    return side_result("ir_profile.json", out_dir)


def hdr_flip(test, ref):
    try:
        import flip_evaluator as flip
    except ImportError:
        return None
    rgb = lambda img: np.repeat(np.maximum(img, 0)[..., None], 3, -1).astype(np.float32)  # noqa: E731
    return float(flip.evaluate(rgb(ref), rgb(test), "HDR")[1])


def halton_counts(methods) -> list[int]:
    """The regular sample counts a scene's methods hold (``halton_N``), in order."""
    return sorted(int(k.split("_")[1]) for k in methods if k.startswith("halton_"))


def halton_errors(entry) -> dict:
    """A scene's Halton errors by sample count: the regular counts' and those the series
    went on to (``halton_beyond``)."""
    m = entry["methods"]
    errors = {n: m[f"halton_{n}"]["rel_l2_coverage"] for n in halton_counts(m)}
    errors.update({int(n): e for n, e in entry.get("halton_beyond", {}).items()})
    return errors


def figure(eq, stem, default=None):
    """An equal-error entry's ``stem`` ("samples" or "speedup"), whichever bound it holds:
    the figure, or the count it is at least or at most (``default`` where it holds none)."""
    return eq.get(stem, eq.get(f"{stem}_at_least", eq.get(f"{stem}_at_most", default)))


def headline(summary) -> dict:
    """The headline figures.  ``overhead_vs_point`` is the median of the paired per-run
    ratios at the timing size (``overhead_entry``).  ``equal_error_speedup`` is against
    the Halton supersampler: the samples at which its error equals Glint's
    (``equal_error`` over ``halton_errors``, at the error size and at half of it: past
    the regular counts where Glint beats them) times its pass's paired time
    over Glint's, both at the error size; ``grid`` names the cheapest regular grid at or
    below Glint's error, the weaker second row.  ``flicker_ratio`` is Glint's
    frame-to-frame change over the reference's, ``flicker_ratio_halton`` the largest
    Halton supersampler's, the control.  ``uncut`` and ``fine`` are the same method
    without its cells and with a 3D view's default (``refine_cells`` 1 and
    ``VIEWPORT_REFINE_CELLS``)."""
    out = {"overhead_vs_point": {}, "equal_error_speedup": {}, "rel_l2": {}, "flicker_ratio": {},
           "flicker_ratio_halton": {},
           "uncut": {"overhead_vs_point": {}, "rel_l2": {}},
           "viewport": {"overhead_vs_point": {}, "rel_l2": {}}}

    def overhead(entry, name):
        return entry["overhead"][name]["paired_ratio"]["median"]

    for scene, entry in summary["scenes"].items():
        m = entry["methods"]
        glint = m["glint_full_elliptical"]
        out["overhead_vs_point"][scene] = overhead(entry, "glint_full_elliptical")
        for key, name in (("uncut", "glint_uncut"), ("viewport", "glint_viewport")):
            if name in m:
                out[key]["overhead_vs_point"][scene] = overhead(entry, name)
                out[key]["rel_l2"][scene] = m[name]["rel_l2_coverage"]
        out["rel_l2"][scene] = glint["rel_l2_coverage"]
        out["flicker_ratio"][scene] = glint["flicker_ratio"]
        out["flicker_ratio_halton"][scene] = m[f"halton_{halton_counts(m)[-1]}"][
            "flicker_ratio"]
        eq = equal_error(halton_errors(entry), glint["rel_l2_coverage"])
        medians = {k: v["median"] for k, v in entry["timing"]["pass_ratio"].items()}
        per_sample = pass_ratio_of("halton_1", medians) / medians["glint_full_elliptical"]
        samples = figure(eq, "samples")
        key = {"samples": "speedup", "samples_at_least": "speedup_at_least",
               "samples_at_most": "speedup_at_most"}[next(iter(eq))]
        speed = {**eq, key: samples * per_sample, "halton_pass_over_glint": per_sample}
        if "half_size" in entry:
            speed["half_size"] = entry["half_size"]["equal_error"]
        grid = sorted((v["ms_per_frame"], k) for k, v in m.items() if k.startswith("ss_")
                      and v["rel_l2_coverage"] <= glint["rel_l2_coverage"])
        speed["grid"] = grid[0][1] if grid else "none"
        out["equal_error_speedup"][scene] = speed
    return out


def write_outputs(summary, strips, out_dir=RESULTS):
    out_dir.mkdir(parents=True, exist_ok=True)
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    plot(summary, out_dir)
    for scene, imgs in strips:
        peak = max(float(np.percentile(imgs[0], 99.5)), 1e-9)
        write_png(out_dir / f"strip_{scene}.png", side_by_side(
            [tone_map(np.repeat(i[..., None], 3, -1), 1.0 / peak) for i in imgs]))
    write_text(out_dir / "report.md", report(summary))


def plot(summary, out_dir=RESULTS):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scenes = list(summary["scenes"])
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 4.2), squeeze=False)
    for ax, scene in zip(axes[0], scenes, strict=True):
        m = summary["scenes"][scene]["methods"]
        for prefix, label in (("halton_", "Halton supersampling (the baseline)"),
                              ("ss_", "grid supersampling N x N x N")):
            keys = sorted((k for k in m if k.startswith(prefix)), key=lambda k: m[k]["passes"])
            times = [m[k]["ms_per_frame"] for k in keys]
            errors = [m[k]["rel_l2_coverage"] for k in keys]
            if prefix == "halton_" and keys:  # the counts the series went on to
                per_pass = times[-1] / m[keys[-1]]["passes"]
                for n, e in summary["scenes"][scene].get("halton_beyond", {}).items():
                    times.append(int(n) * per_pass)
                    errors.append(e)
            ax.loglog(times, errors, "o-", ms=3, label=label)
        for k, style in (("point", "kx"), ("glint_full", "bs"), ("glint_uncut", "ro"),
                         ("glint_full_elliptical", "r*"), ("glint_viewport", "kP"),
                         ("spatial_only", "g^"), ("temporal_only", "mv")):
            if k not in m:
                continue
            ax.loglog(m[k]["ms_per_frame"], m[k]["rel_l2_coverage"], style, ms=8, label=k)
        ax.set_title(f"{scene} (reference noise {summary['scenes'][scene]['reference_noise']:.3f})",
                     fontsize=9)
        ax.set_xlabel(f"ms per frame at {summary['error_size'][0]}x{summary['error_size'][1]}")
        ax.set_ylabel("relative L2 of coverage")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=5, fontsize=7)
    fig.tight_layout(rect=(0, 0.14, 1, 1))  # the legend below, clear of every point
    fig.savefig(out_dir / "error_vs_time.png", dpi=90)
    plt.close(fig)


def readback_text(summary) -> str:
    values = [e["readback_ms"]["glint_passes"] for e in summary["scenes"].values()
              if "readback_ms" in e]
    if not values:
        return "?"
    lo, hi = f"{min(values):.0f}", f"{max(values):.0f}"
    return lo if lo == hi else f"{lo}-{hi}"


def samples_text(eq) -> str:
    if "samples" in eq:
        return f"{eq['samples']:.0f}"
    if "samples_at_least" in eq:
        return f"> {eq['samples_at_least']}"
    return f"<= {eq['samples_at_most']}"


def speedup_text(eq) -> str:
    if "speedup" in eq:
        return f"{eq['speedup']:.0f}x"
    if "speedup_at_least" in eq:
        return f"> {eq['speedup_at_least']:.0f}x"
    return f"<= {eq['speedup_at_most']:.1f}x"


SCENE_TITLES = {"calm": "calm sea, sphere light", "glitter": "open sea, low sun",
                "moving_light": "moving sphere light", "grazing": "grazing sun",
                "dusk": "dusk, low sphere light", "calm_lake": "calm lake, big moon"}


def headline_table(summary) -> str:
    """The README's one table, from a full run's summary (tests/bench/test_published.py
    requires the README to hold it as written here)."""
    h = summary["headline"]
    tw, th = summary["timing_size"]
    lines = [f"| scene | Glint's error | point sampling's | supersampling samples at "
             f"Glint's error | speedup at equal error | Glint's total light over the "
             f"reference's | Glint's time over point sampling's ({tw}x{th}) |",
             "|---|---|---|---|---|---|---|"]
    for scene, entry in summary["scenes"].items():
        m = entry["methods"]
        eq = h["equal_error_speedup"][scene]
        lines.append(f"| {SCENE_TITLES.get(scene, scene)} | "
                     f"{m['glint_full_elliptical']['rel_l2_coverage']:.3f} | "
                     f"{m['point']['rel_l2_coverage']:.2f} | {samples_text(eq)} | "
                     f"{speedup_text(eq)} | "
                     f"{m['glint_full_elliptical'].get('light_ratio', float('nan')):.3f} | "
                     f"{h['overhead_vs_point'][scene]:.2f} |")
    return "\n".join(lines) + "\n"


SCENE_NAMES = {"calm": "the calm sea", "glitter": "the open sea",
               "moving_light": "the moving light", "grazing": "the grazing sun",
               "dusk": "the dusk", "calm_lake": "the calm lake"}
TARGET_SPEEDUP = 100  # #25's equal-error speedup on every scene


def _joined(items) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def headline_claims(summary) -> str:
    """The README's claims under its table, from the same summary: the samples Glint
    equals, whether it beats the largest regular count on every scene, its worst light
    and flicker, the lower bounds and the scenes short of ``TARGET_SPEEDUP``
    (tests/bench/test_published.py requires the README to hold it, its line breaks
    aside)."""
    h, scenes = summary["headline"], summary["scenes"]
    eqs = h["equal_error_speedup"]
    cap = f"{summary['halton_beyond_counts'][-1]:,}"
    capped = [s for s, eq in eqs.items() if "samples_at_least" in eq]
    samples = [figure(eq, "samples", 0) for eq in eqs.values()]
    most = f"more than {cap}" if capped else f"{max(samples):,.0f}"
    glint = {s: e["methods"]["glint_full_elliptical"] for s, e in scenes.items()}
    regular = {s: halton_counts(e["methods"])[-1] for s, e in scenes.items()}
    largest = max(regular.values())
    beaten = [s for s, e in scenes.items() if glint[s]["rel_l2_coverage"]
              < e["methods"][f"halton_{regular[s]}"]["rel_l2_coverage"]]
    where = ("on every scene" if len(beaten) == len(scenes)
             else f"on {len(beaten)} of its {len(scenes)} scenes")
    light = max(abs(m["light_ratio"] - 1.0) for m in glint.values()) * 100.0
    flicker = max(abs(r - 1.0) for r in h["flicker_ratio"].values()) * 100.0
    text = (f"equals the strongest supersampler at {min(samples):,.0f} to {most} samples a pixel: "
            f"{where} its error is below that of {largest} samples, its frame's light is "
            f"within {light:.1f} % of the reference's, and its flicker from frame to frame "
            f"within {math.ceil(flicker):.0f} % of the truth's.")
    text += (f" Past {largest} the supersampler is run on, doubling, until it meets "
             f"Glint's error or reaches {cap} samples, so each figure is measured")
    if capped:
        names = _joined([f"{SCENE_NAMES.get(s, s)}'s" for s in capped])
        bound = ("error is below that of {}, so its speedup is a lower bound" if len(capped) == 1
                 else "errors are below that of {}, so their speedups are lower bounds")
        text += f"; {names} " + bound.format(cap)
    text += "."
    short = [(SCENE_NAMES.get(s, s), speedup_text(eq)) for s, eq in eqs.items()
             if "speedup_at_least" not in eq and figure(eq, "speedup", 0.0) < TARGET_SPEEDUP]
    if not short:
        text += f" Every scene is at {TARGET_SPEEDUP}x or more."
    elif len(short) == 1:
        name, speed = short[0]
        text += (f" {name[0].upper()}{name[1:]}, {speed}, is the one scene short of "
                 f"{TARGET_SPEEDUP}x")
    else:
        named = _joined([f"{name} ({speed})" for name, speed in short])
        text += f" {named[0].upper()}{named[1:]} are the scenes short of {TARGET_SPEEDUP}x"
    return text


def _main_table(summary) -> list[str]:
    """The first table: each scene's errors, equal-error samples and speedup."""
    h = summary["headline"]
    lines = [f"# Glint benchmark ({summary['config']})", "",
             f"Device: {summary['device']}. Errors at {summary['error_size'][0]}x"
             f"{summary['error_size'][1]} over {summary['frames']} consecutive frames, times at "
             f"{summary['timing_size'][0]}x{summary['timing_size'][1]}: the draws' GPU "
             "work, synchronised (reading the passes back for a bake adds "
             f"{readback_text(summary)} ms a frame to every method alike). "
             f"{summary['gpu_device_timing']}.", "",
             "| scene | reference noise | Glint rel L2 (noise removed) | point rel L2 | "
             "Halton samples at Glint's error | equal-error speedup | cheapest grid at "
             "Glint's error | overhead vs point | flicker ratio, Glint / Halton |",
             "|---|---|---|---|---|---|---|---|---|"]
    for scene, entry in summary["scenes"].items():
        m = entry["methods"]
        paired = entry["overhead"]["glint_full_elliptical"]["paired_ratio"]
        quartiles = f" ({paired['q1']:.2f}-{paired['q3']:.2f})"
        eq = h["equal_error_speedup"][scene]
        half = eq.get("half_size")
        lines.append(f"| {scene} | {entry['reference_noise']:.3f} | "
                     f"{m['glint_full_elliptical']['rel_l2_coverage']:.3f} "
                     f"({m['glint_full_elliptical']['rel_l2_coverage_noise_corrected']:.3f}) | "
                     f"{m['point']['rel_l2_coverage']:.2f} | {samples_text(eq)}"
                     + (f" ({samples_text(half)} at half size)" if half else "")
                     + f" | {speedup_text(eq)} | {eq['grid']} | "
                     f"{h['overhead_vs_point'][scene]:.2f}{quartiles} | "
                     f"{h['flicker_ratio'][scene]:.2f} / "
                     f"{h['flicker_ratio_halton'][scene]:.2f} |")
    return lines


def beyond_text(summary) -> str:
    """The Halton errors past the regular counts, scene by scene, for the report."""
    parts = [f"{scene} " + ", ".join(f"{n}: {e:.4f}" for n, e in entry["halton_beyond"].items())
             for scene, entry in summary["scenes"].items() if entry.get("halton_beyond")]
    return (": " + "; ".join(parts)) if parts else ""


def _baseline_text(summary) -> list[str]:
    """How the baseline and the speedup are measured."""
    lines = []
    largest = halton_counts(next(iter(summary["scenes"].values()))["methods"])[-1]
    lines += ["", "The baseline is the strongest plain supersampler (`addon/core/supersample.py`):"
              " every sample of a pixel has its own position and its own time, the 3-D Halton "
              "points in bases 2, 3 and 5 under a per-pixel toroidal shift, one sample a pass "
              f"and up to {supersample.DRAW_SAMPLES} passes a draw on the GPU (each pixel "
              "loops over them). Its samples at Glint's error are interpolated in log-log "
              "between "
              f"the powers of two that bracket it (where Glint beats {largest} samples, the "
              "sequence goes on, doubling, until it reaches Glint's error or "
              f"{(summary.get('halton_beyond_counts') or [largest])[-1]} samples"
              f"{beyond_text(summary)}); the "
              "speedup is those samples times a pass's time within such a draw over "
              "Glint's draw, both paired with point sampling run by run at the "
              f"error size ({summary['error_size'][0]}x{summary['error_size'][1]}), where "
              "the errors are measured. The half size's samples come from references of "
              "their own. The regular grid (N x N offsets x N times, one offset for every "
              "pixel of a pass) is the weaker second row. Overhead: at the timing size "
              f"({summary['timing_size'][0]}x{summary['timing_size'][1]}). Flicker ratio: "
              "the frame-to-frame change of the coverage over the reference's, its noise "
              "taken out; 1 is right, below 1 smoother than the truth, above 1 more "
              f"flicker. Halton at {largest} samples is the control: a ratio below 1 there "
              "too would be the reference's, not the method's."]
    return lines


def _reference_text(summary) -> list[str]:
    """The references: their strata and time."""
    lines = []
    strata = {scene: e["reference_strata"] for scene, e in summary["scenes"].items()
              if "reference_strata" in e}
    if strata:
        lines += ["", "Reference: the core's stratified brute force, unbiased in every pixel "
                  "(a pilot only allocates the samples); strata a pixel the pilot saw lit / "
                  "near one / far, x 4 replicas: " + ", ".join(
                      f"{scene} {st['lit']} / {st.get('near') or 'default'} / "
                      f"{st.get('far') or 'default'} "
                      f"({summary['scenes'][scene]['reference_seconds']:.0f} s)"
                      for scene, st in strata.items())
                  + f"; {summary.get('reference_wall_seconds', 0):.0f} s wall in this run"
                  + (f", {summary['references_cached']} of the {summary['references']} "
                     "frames' references (the half size's included) from the cache, "
                     "computed by the same code" if summary.get("references_cached") else "")
                  + " (seconds per scene: of one core, when computed)."]
    return lines


def _overhead_text(summary) -> list[str]:
    """How the overhead is paired."""
    lines = []
    runs = sorted({e["overhead"]["point_ms"]["runs"] for e in summary["scenes"].values()
                   if "overhead" in e})
    if runs:
        lines += ["", "Overhead: the median of the per-run ratios of Glint's draw to point "
                  "sampling's, point and the Glint variants drawn one after another in each "
                  f"of {'/'.join(map(str, runs))} runs (quartiles in brackets)."]
    return lines


def _cells_text(summary) -> list[str]:
    """The method without its cells and with a 3D view's, and the ablation's table."""
    h = summary["headline"]
    lines = []
    uncut = h.get("uncut", {}).get("overhead_vs_point", {})
    view = h.get("viewport", {}).get("overhead_vs_point", {})
    bake = GLINT["glint_full_elliptical"]
    if uncut:
        sharp = " x ".join(str(int(bake.refine_cells // share)) for share in SHARP_SHARES)
        lines += ["", f"Glint is FULL_ELLIPTICAL at a bake's defaults: lit pixels cut into up "
                  f"to {bake.refine_cells} x {bake.refine_across} cells, as many as each "
                  f"pixel's estimate asks for (at least {sharp} where the lobe is narrower "
                  f"than the light, up to {2 * bake.refine_across} across where the "
                  "reflection still sweeps wide across each), and the shutter split in "
                  f"{bake.segment_count}. Uncut, it would cost "
                  + ", ".join(f"{uncut[s]:.2f}" for s in uncut) + " times point sampling ("
                  + ", ".join(uncut) + ") for an error of "
                  + ", ".join(f"{h['uncut']['rel_l2'][s]:.3f}" for s in uncut) + "."]
    if view:
        biggest = [summary["scenes"][s]["methods"].get("halton_512") for s in view]
        versus = ("" if None in biggest else " (Halton supersampling at 512: " + ", ".join(
            f"{b['rel_l2_coverage']:.3f}" for b in biggest) + ")")
        cells = GLINT["glint_viewport"]
        lines += [f"A 3D view's default, up to {cells.refine_cells} x {cells.refine_across} "
                  "cells, costs " + ", ".join(f"{view[s]:.2f}" for s in view)
                  + " times point sampling for an error of "
                  + ", ".join(f"{h['viewport']['rel_l2'][s]:.3f}" for s in view) + versus
                  + "."]
    return lines + _ablation_table(summary)


# what each part beyond the paper is, as the ablation's rows name it
ABLATION = (("glint_full", "the paper (circular lobe, one cell, one arc)"),
            ("glint_uncut", "no cells"),
            ("glint_viewport", "a 3D view's cells"),
            ("glint_unsplit", "one arc over the shutter"),
            ("glint_no_view_spread", "no view spread"),
            ("glint_mean_centre", "the lobe linearised at its mean (the paper's)"),
            ("glint_no_coarse", "every cell shaded (no coarse pass)"),
            ("glint_no_rim", "no rim test (a sharp lobe cut only where its Gaussian is lit)"),
            ("glint_narrow", "no wide sweep's cells across (at most 32 x 4)"),
            ("glint_full_elliptical", "Glint at a bake's defaults"))


def _ablation_table(summary) -> list[str]:
    """Each part beyond the paper, taken out of the bake's method one at a time: its
    error, its frame's total light over the reference's and its time at the error size."""
    scenes = list(summary["scenes"])
    rows = [(name, what) for name, what in ABLATION
            if all(name in summary["scenes"][s]["methods"] for s in scenes)]
    if not rows:
        return []
    lines = ["", "## Ablation", "",
             "Each row takes one part out of the bake's method (the paper's row takes "
             "them all): the coverage's relative L2, the frame's total light over the "
             "reference's, and ms per frame at the error size "
             f"({summary['error_size'][0]}x{summary['error_size'][1]}).", "",
             "| variant | " + " | ".join(scenes) + " |",
             "|---|" + "---|" * len(scenes)]
    for name, what in rows:
        cells = []
        for s in scenes:
            m = summary["scenes"][s]["methods"][name]
            cells.append(f"{m['rel_l2_coverage']:.3f}, {m.get('light_ratio', float('nan')):.3f}, "
                         f"{m.get('ms_per_frame', float('nan')):.1f} ms")
        lines.append(f"| {what} | " + " | ".join(cells) + " |")
    halton = [summary["scenes"][s]["methods"].get("halton_512") for s in scenes]
    if None not in halton:
        lines.append("| Halton supersampling, 512 samples | " + " | ".join(
            f"{m['rel_l2_coverage']:.3f}, {m.get('light_ratio', float('nan')):.3f}, "
            f"{m.get('ms_per_frame', float('nan')):.1f} ms" for m in halton) + " |")
    return lines


def _cost_table(summary) -> list[str]:
    """The cost model's table."""
    lines = []
    cost = summary.get("cost_model")
    if cost:
        counts = cost["counts"]
        lines += ["", f"Cost model (open sea, {cost['size'][0]}x{cost['size'][1]}, fastest of "
                  "interleaved draws, a straight line fitted to the frame time against the "
                  "wave count): what a pixel costs besides its waves, and what each wave adds.",
                  "", "| method | " + " | ".join(f"{n} waves (ms)" for n in counts)
                  + " | fixed (ms) | per wave (ms) |", "|---|" + "---|" * (len(counts) + 2)]
        for name, e in cost["methods"].items():
            lines.append(f"| {name} | " + " | ".join(f"{v:.1f}" for v in e["ms"])
                         + f" | {e['fixed_ms']:.1f} | {e['ms_per_wave']:.2f} |")
        pm = cost["methods"]["point"]
        ratios = {name: (e["fixed_ms"] / max(pm["fixed_ms"], 1e-9),
                         e["ms_per_wave"] / max(pm["ms_per_wave"], 1e-9))
                  for name, e in cost["methods"].items() if name != "point"}
        lines += ["", "Against point sampling, fixed cost and cost per wave: " + "; ".join(
            f"{name} {f:.1f}x and {w:.1f}x" for name, (f, w) in ratios.items())
            + ". With many waves the overhead tends to the second ratio, with few to the "
            "first."]
    return lines


def _bake_text(summary) -> list[str]:
    """Bake throughput."""
    lines = []
    bt = summary.get("bake_throughput")
    if not bt:
        return lines
    s = bt["seconds"]
    rates = bt.get("rates", {"ZIP": bt["frames_per_second"]})
    lines += ["", f"Bake throughput ({bt['size'][0]}x{bt['size'][1]}, {bt['waves']} waves, "
              "a Sky Texture World, every pass, float, the gpu backend, "
              f"{bt['frames']} frames after a first that holds the start-up, each file "
              "written while the next frame renders): "
              + ", ".join(f"{rate:.2f} frames a second with {codec}"
                          for codec, rate in rates.items()) + "."]
    if "draw" in s:
        lines += ["", "Where a frame's time goes (medians, seconds; the write runs beside the "
                  "next frame's render, on the same cores):", "",
                  "| inputs | render (the draw, read-back, depth, passes) | the draw alone, "
                  f"timed apart | write (ZIP, {bt['megabytes_per_frame']:.1f} MB) |",
                  "|---|---|---|---|",
                  # the draw is timed after the bake, without a write beside it: the two
                  # medians' difference is no read-back time (it came out below 0)
                  f"| {s['inputs']:.3f} | {s['render']:.3f} | {s['draw']:.3f} | "
                  f"{s['write']:.3f} |"]
    if bt.get("codecs"):
        lines += ["", "| codec | write s | MB | lossless |", "|---|---|---|---|"]
        lines += [f"| {codec} | {c['seconds']:.3f} | {c['megabytes']:.1f} | "
                  f"{'yes' if c['lossless'] else 'no'} |" for codec, c in bt["codecs"].items()]
    return lines


def _viewport_text(summary) -> list[str]:
    """Redraws in a real window."""
    lines = []
    if summary.get("viewport_timing"):
        lines += viewport_timing_lines(summary["viewport_timing"])
    return lines


def _profile_table(summary) -> list[str]:
    """The instruction profile."""
    lines = []
    profile = summary.get("instruction_profile")
    if profile:
        lines += ["", "Where Glint's extra work goes, counted (`make bench-profile`, "
                  "tests/bench/ir_profile.py): the fragment shader's executed instructions "
                  f"in one {profile['size'][0]}x{profile['size'][1]} draw under callgrind "
                  "on llvmpipe, repeating to a millionth; each piece's share of Glint's "
                  "instructions over point sampling's, from the method without it:", "",
                  *ir_profile.table(profile)]
    return lines


def _error_sources_table(summary) -> list[str]:
    """Where the error comes from."""
    lines = []
    sources = {s: e["error_sources"] for s, e in summary["scenes"].items()
               if "error_sources" in e}
    if sources:
        lines += ["", "Where Glint's error comes from (relative L2 of coverage; the lobe over "
                  "all frames on the GPU, the motion on the first frame in the numpy core):",
                  "", "| scene | circular lobe | elliptical lobe | + lit pixels cut in "
                  f"{GLINT['glint_full_elliptical'].refine_cells} cells | 1 arc a frame | "
                  "8 arcs | image change from 1 to 8 arcs |", "|---|---|---|---|---|---|---|"]
        for scene, e in sources.items():
            lines.append(f"| {scene} | {e['circular_lobe']:.3f} | {e['elliptical_lobe']:.3f} "
                         f"| {e.get('cells', float('nan')):.3f} | {e['one_arc']:.3f} | "
                         f"{e['eight_arcs']:.3f} | {100 * e['motion_image_change']:.1f} % |")
        lines += ["", "The circular lobe of the paper costs the difference of the first two "
                  "columns; the Gaussian of a few waves near the Nyquist limit over a whole "
                  "pixel (the aliasing band's model, exact only for many waves) the "
                  "difference of the next two, as far as cells remove it; linear motion "
                  "within a frame (one great-circle arc per shutter) the difference of the "
                  "last two errors; what is left is the Gaussian within the cells, against "
                  "the reference's own noise (first table)."]
    return lines


def _environment_table(summary) -> list[str]:
    """The environment pass."""
    lines = ["", f"Environment pass (an analytic sky; reference: the Halton supersampler at "
              f"{ENV_REFERENCE} samples; times paired at the error size):", "",
              "| scene | point | paper (circular lobe) | Glint (full elliptical) | Halton "
              "samples at Glint's error | equal-error speedup | env cost (ms) | Glint ms "
              "with / without env |", "|---|---|---|---|---|---|---|---|"]
    for scene, entry in summary["scenes"].items():
        e = entry.get("environment")
        if e is None:
            continue
        g, eq = e["methods"]["glint_full_elliptical"], e["equal_error"]
        lines.append(f"| {scene} | {e['methods']['point']['rel_l2_env']:.3f} | "
                     f"{e['methods']['glint_full']['rel_l2_env']:.3f} | "
                     f"**{g['rel_l2_env']:.3f}** | {samples_text(eq)} | "
                     f"{speedup_text(eq) if 'speedup' in eq else '-'} | "
                     f"{e['env_cost_ms']:.1f} | {g['ms_per_frame']:.1f} / "
                     f"{e['glint_ms_without_env']:.1f} |")
    return lines


def _skips_table(summary) -> list[str]:
    """The skips."""
    lines = []
    skips = summary.get("skips")
    if skips:
        lines += ["", f"Skips on the {skips['scene']} scene (each switched off alone, `all`: "
                  "every per-pixel one at once; fastest of interleaved draws at "
                  f"{skips.get('size', ['?', '?'])[0]}x{skips.get('size', ['?', '?'])[1]}; "
                  "coverage change at the error size):", "",
                  "| skip | ms with | ms without | saving | max coverage change | "
                  "rel L2 with / without |", "|---|---|---|---|---|---|"]
        for name in SKIPS:
            e = skips[name]
            err = (f"{e['rel_l2_with']:.4f} / {e['rel_l2_without']:.4f}"
                   if "rel_l2_with" in e else f"({e['shot']} shot)")
            lines.append(f"| {name} | {e['ms_with']:.1f} | {e['ms_without']:.1f} | "
                         f"{100 * e['saving']:.0f} % | {e['max_abs_coverage_change']:.1e} | "
                         f"{err} |")
        u, t = skips["uniform_reuse"], skips["table_cache"]
        if "warp_skips" in skips:
            ws = skips["warp_skips"]
            software = "llvmpipe" in summary["device"].lower()
            lines += ["", ("llvmpipe runs both sides of every branch under a mask, so no "
                           "per-pixel early-out can save time here (the loop's early ends "
                           "can), and the renderer compiles them out on a CPU rasteriser "
                           "(`frame.DEVICE`; the early-out rows above time them kept, "
                           "against none). Where a GPU would skip: " if software else
                           "A GPU skips a branch no thread of a warp takes: ")
                      + "the early-out's table-lookup stage fires on "
                      f"{100 * ws['lookup_pixels']:.0f} % of the sea's pixels and on every "
                      f"pixel of {100 * ws['lookup_tiles']:.0f} % of its "
                      f"{ws['tile'][0]}x{ws['tile'][1]} tiles (32-thread warps); the "
                      f"whole-lobe stage on {100 * ws['lobe_pixels']:.0f} % of pixels and "
                      f"{100 * ws['lobe_tiles']:.0f} % of tiles"
                      + (" (not timed: no GPU)." if software else ".")]
        if "unseen_ocean" in skips:
            o = skips["unseen_ocean"]
            lines += ["", f"An ocean out of view: {o['ms_with']:.2f} ms a draw with the test, "
                      f"{o['ms_without']:.2f} ms without."]
        shape = "x".join(map(str, t["computed_shape"]))
        lines += ["", f"Reuse of an unchanged frame's set-up: {u['ms_with']:.2f} ms of CPU per "
                  f"draw against {u['ms_without']:.2f} ms without. Table: the cached default "
                  f"loads in {t['ms_load_cached_default']:.1f} ms; computing a {shape} one "
                  f"takes {t['ms_compute']:.0f} ms."]
    return lines


def _figures(summary) -> list[str]:
    """The plot and the strips."""
    lines = ["", "![error against time](error_vs_time.png)", "",
              "Per method and scene: see summary.json (relative L2 of coverage and beauty, "
              "HDR-FLIP of the first frame, flicker ratio, ms per frame, passes).", ""]
    for scene in summary["scenes"]:
        lines.append(f"![{scene}: reference, point, largest supersampling, Glint]"
                     f"(strip_{scene}.png)")
    return lines


def report(summary) -> str:
    """The benchmark's report (report.md), one section a function."""
    lines = []
    for section in (_main_table, _baseline_text, _reference_text, _overhead_text, _cells_text,
                    _cost_table, _bake_text, _viewport_text, _profile_table,
                    _error_sources_table, _environment_table, _skips_table, _figures):
        lines += section(summary)
    return "\n".join(lines) + "\n"


def retime(out_dir=RESULTS) -> dict:
    """Re-measure every method's frame time for the summary on disk, in one process."""
    summary = json.loads((out_dir / "summary.json").read_text())
    cfg = CONFIGS[summary["config"]]
    ensure_gpu()
    for scene_name, entry in summary["scenes"].items():
        entry["timing"] = methods_ms(SCENES[scene_name](), list(entry["methods"]),
                                     tuple(summary["error_size"]), cfg["runs"])
        for name, values in entry["methods"].items():
            values["ms_per_frame"] = entry["timing"]["ms"][name]
        entry["overhead"] = overhead_entry(SCENES[scene_name](), cfg["timing"],
                                           cfg["overhead_runs"])
    summary["cost_model"] = cost_model_entry(cfg["timing"], cfg["runs"], cfg["cost_counts"])
    summary["viewport_timing"] = viewport_timing(out_dir)
    summary["headline"] = headline(summary)
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    plot(summary, out_dir)
    write_text(out_dir / "report.md", report(summary))
    return summary


def skips_only(size=(1280, 720), out_dir=RESULTS) -> dict:
    """Re-measure the skips table alone at ``size`` into the summary on disk."""
    summary = json.loads((out_dir / "summary.json").read_text())
    cfg = dict(CONFIGS[summary["config"]], skip_timing=tuple(size), table=(64, 129, 257))
    ensure_gpu()
    base = SCENES["glitter"]()
    job = references.Job("glitter", 0, cfg["error"], *cfg["ref"].get("glitter", REF_DEFAULT))
    ref = references.frame_reference(job)[0]
    summary["skips"] = skips_entry(base, ref, cfg)
    summary["skips"]["scene"] = "glitter"
    write_text(out_dir / "summary.json", json.dumps(summary, indent=2))
    write_text(out_dir / "report.md", report(summary))
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench.bench")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_true", help="a subset, about a minute")
    group.add_argument("--retime", action="store_true")
    group.add_argument("--skips", action="store_true",
                       help="re-measure only the skips table, at 1280x720")
    parser.add_argument("--out", type=Path, default=None,
                        help=f"folder of the results (default: {PUBLISHED} for the full "
                        f"run, whose figures the README and docs cite; {RESULTS} for "
                        "--quick)")
    args = parser.parse_args(argv)
    out = args.out or (RESULTS if args.quick else PUBLISHED)
    if (args.skips or args.retime) and not (out / "summary.json").is_file():
        parser.error(f"no summary.json in {out}: run the benchmark first")
    if args.skips or args.retime:
        recorded = json.loads((out / "summary.json").read_text()).get("code", {})
        if recorded.get("digest") != code_state()["digest"]:
            parser.error(f"the errors in {out / 'summary.json'} were measured on other code "
                         "than addon/ and shaders/ hold now: run the whole benchmark")
    if args.skips:
        print(report(skips_only(out_dir=out)))
        return 0
    if args.retime:
        summary = retime(out)
        print(report(summary))
        return 0
    name = "quick" if args.quick else "full"
    summary = run(name, out)
    print(report(summary))
    print(f"bench ({name}) took {summary['seconds']:.0f} s; results in {out}")
    return 0


if __name__ == "__main__":
    run_and_exit(main)  # without the teardown the bpy 4.2 wheel crashes in
