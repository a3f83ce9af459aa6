"""A scene's error with every lit pixel cut into one fixed grid of cells, whatever its own
estimate asks for: how far more cells, or a better cell, could take the error
(docs/accuracy.md, "What limits the dusk").

    python -m tests.bench.forced_cells dusk 32x4 128x4 128x16 [--frame F] [--size W H]
    python -m tests.bench.forced_cells dusk 32x4 --points 8x2 [--lit 1e-4]

The numpy core at a bake's defaults (FULL_ELLIPTICAL), with ``rdf.cell_counts`` replaced
by the constant grid ALONG x ACROSS for the run, against the bench's reference of that
frame (the reference cache, ``GLINT_REFERENCE_CACHE``, computed on a miss: minutes to an
hour).  Grids may go past ``method.MOST_CELLS``, which only bounds what a user may ask
for.  Prints each grid's relative L2, light over the reference's and seconds.
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager
from dataclasses import replace

import numpy as np

from addon.core import method, rdf
from addon.core.reference import relative_l2
from addon.core.scenes import SCENES
from tests.bench import references
from tests.bench.bench import CONFIGS, REF_DEFAULT


def grid(text: str) -> tuple[int, int]:
    try:
        along, across = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a grid is ALONGxACROSS, got {text!r}") from None
    if along < 1 or across < 1:
        raise argparse.ArgumentTypeError(f"a grid needs at least 1x1 cells, got {text!r}")
    return along, across


@contextmanager
def forced(along: int, across: int):
    """``rdf.cell_counts`` answering ``along`` x ``across`` for every pixel, meanwhile."""
    original = rdf.cell_counts

    def constant(k, amplitude, jac_r, *args, **kwargs):
        count = len(jac_r)
        return np.full(count, along), np.full(count, across)

    rdf.cell_counts = constant
    try:
        yield
    finally:
        rdf.cell_counts = original


@contextmanager
def pointed(points, lit, counts):
    """``method._cell_coverage`` replacing each lit cell (coverage over ``lit``) by the
    mean of ``points`` (K, L) exact-arc points inside it (None: none), meanwhile;
    ``counts`` gains the cells and the points shaded.  A coarse run (its cells along a
    float: ``along / width``) stays as it is."""
    original = method._cell_coverage
    k, m = points or (0, 0)

    def cell(shot, camera, pixels, dpdx, dpdy, axis, across, which, at_along, cells_along,
             at_across, cells_across):
        coverage = original(shot, camera, pixels, dpdx, dpdy, axis, across, which, at_along,
                            cells_along, at_across, cells_across)
        counts["cells"] += len(which)
        if not k or isinstance(cells_along, float):
            return coverage
        bright = np.nonzero(coverage > lit)[0]
        if not len(bright):
            return coverage
        # the cell's own shading at each point of its K x L grid, its arcs exact
        exact = replace(shot, settings=replace(shot.settings, mode="TEMPORAL",
                                               segments=method.SEGMENTS))
        total = np.zeros(len(bright))
        for i in range(k):
            for j in range(m):
                total += original(exact, camera, pixels, dpdx, dpdy, axis, across,
                                  which[bright], at_along * k + i, cells_along * k,
                                  at_across * m + j, cells_across * m)
        counts["points"] += len(bright) * k * m
        coverage = coverage.copy()
        coverage[bright] = total / (k * m)
        return coverage

    method._cell_coverage = cell
    try:
        yield
    finally:
        method._cell_coverage = original


def render(scene, size, along, across, points=None, lit=1e-4, counts=None):
    """The coverage of ``scene`` (a ``scenes.Scene``) at ``size`` with that grid, its lit
    cells supersampled by ``points`` (K, L) where given (``counts``: a dict that gains
    the cells and points shaded)."""
    camera = scene.camera(*size)
    counts = {} if counts is None else counts
    counts.setdefault("cells", 0)
    counts.setdefault("points", 0)
    with forced(along, across), pointed(points, lit, counts):
        out = method.render(scene.waves, camera, scene.light, scene.t0, scene.t1,
                            method.Settings("FULL_ELLIPTICAL"))
    return out["coverage"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.bench.forced_cells",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("scene", choices=sorted(SCENES))
    parser.add_argument("grids", nargs="+", type=grid, metavar="ALONGxACROSS")
    parser.add_argument("--points", type=grid, metavar="KxL",
                        help="replace each lit cell by K x L exact-arc points inside it")
    parser.add_argument("--lit", type=float, default=1e-4,
                        help="the cell coverage above which a cell is lit (default 1e-4)")
    parser.add_argument("--frame", type=int, default=0)
    parser.add_argument("--size", type=int, nargs=2, default=CONFIGS["full"]["error"],
                        metavar=("W", "H"))
    args = parser.parse_args(argv)
    size = tuple(args.size)
    strata = CONFIGS["full"]["ref"].get(args.scene, REF_DEFAULT)
    job = references.Job(args.scene, args.frame, size, *strata)
    ref, _, noise, _ = references.compute([job], workers=1)[0]
    print(f"{args.scene} frame {args.frame} at {size[0]}x{size[1]}, reference noise "
          f"{noise:.4f}", flush=True)
    scene = SCENES[args.scene]().at_frame(args.frame)
    for along, across in args.grids:
        start = time.perf_counter()
        counts = {"cells": 0, "points": 0}
        coverage = render(scene, size, along, across, args.points, args.lit, counts)
        points = (f" + {args.points[0]} x {args.points[1]} points in lit cells"
                  if args.points else "")
        print(f"{along} x {across}{points}: rel L2 {relative_l2(coverage, ref):.4f}, light "
              f"{coverage.sum() / ref.sum():.4f}, {counts['cells']} cells and "
              f"{counts['points']} points shaded ({time.perf_counter() - start:.0f} s)",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
