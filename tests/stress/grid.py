"""The numeric stress grid, shared by the numpy and the GLSL runs.

Each case is a tiny frame (8x8 pixels) of an extreme configuration: grazing
and vertical views and lights, huge times and positions, wavelengths from
1 mm to 10 km, breaking steepness, 0, 1 and 1000 waves, lights from a point to
half the sky, zero and huge shutters, orthographic cameras and cameras under
the water.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from addon.core import Camera, Light, Settings, Waves
from addon.core.geometry import look_at, orthographic, perspective

SIZE = 8
STRESS_CELLS = 16  # the most cells along a lit pixel in the default run (16 x 2 with across)


def stress_settings(mode, cells=STRESS_CELLS):
    """``mode``'s settings, FULL_ELLIPTICAL's cells capped at ``cells`` (None: the bake's)."""
    return Settings(mode, refine=cells) if mode == "FULL_ELLIPTICAL" else Settings(mode)


def wave_sets():
    rng = np.random.default_rng(0)
    yield "none", Waves.empty()
    yield "one", Waves.from_lists([0.2], [10.0], [0.3], [1.0])
    n = 1000
    yield "thousand", Waves.from_lists(rng.uniform(0, 0.02, n), np.geomspace(0.05, 200, n),
                                       rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n))
    lam = np.geomspace(1e-3, 1e4, 24)
    yield "mm_to_10km", Waves.from_lists(lam * 0.02, lam, rng.uniform(0, 6.28, 24),
                                         rng.uniform(0, 6.28, 24))
    lam = np.array([0.5, 2.0, 7.0])
    yield "breaking", Waves.from_lists(1.5 * lam / (2 * np.pi), lam, [0.0, 1.0, 2.0], [0, 1, 2])
    yield "zero_amplitude", Waves.from_lists([0.0, 0.0], [3.0, 30.0], [0.0, 1.0], [0, 0])


@dataclass(frozen=True)
class Case:
    name: str
    waves: Waves
    camera: Camera
    light: Light
    t0: float
    t1: float


def camera(view_elev_deg, offset, ortho=False, height=5.0, below=False):
    e = np.radians(view_elev_deg)
    eye = np.array([offset, -offset, -height if below else height])
    direction = np.array([np.cos(e), 0.0, -np.sin(e)])
    if below:
        direction[2] = np.sin(e)  # looking up at the surface from under it
    up = (0.0, 1.0, 0.0) if abs(direction[2]) > 0.999 else (0.0, 0.0, 1.0)
    view = look_at(eye, eye + direction, up)
    proj = orthographic(10.0, 1.0) if ortho else perspective(np.radians(40), 1.0)
    return Camera(view, proj, SIZE, SIZE)


def light(kind, elev_deg, radius, offset, moving):
    e = np.radians(elev_deg)
    d = np.array([np.cos(e), 0.0, np.sin(e)])
    if kind == "SUN":
        end = tuple(np.array([np.cos(e), 0.3, np.sin(e)])) if moving else None
        return Light("SUN", tuple(d), 2 * radius, (1.0, 1.0, 1.0), end)
    centre = np.array([offset, -offset, 0.0]) + 100.0 * d
    end = tuple(centre + np.array([0.0, 30.0, 0.0])) if moving else None
    return Light("POINT", tuple(centre), 100.0 * np.sin(min(radius, 1.5)), (1.0, 1.0, 1.0), end)


def cases():
    """The deterministic sweep: every combination of the axes below."""
    views = [("grazing", 0.01), ("low", 1.0), ("mid", 20.0), ("down", 90.0)]
    lights = [("grazing", 0.01), ("low", 2.0), ("zenith", 90.0), ("below", -5.0)]
    radii = [("tiny", 1e-7), ("sun", 0.0047), ("wide", 0.3), ("half_sky", np.pi / 2 - 1e-3)]
    shutters = [("zero", 0.0), ("frame", 1 / 24), ("long", 5.0)]
    places = [("origin", 0.0, 10.0), ("far_late", 1e5, 1e6)]
    kinds = ["SUN", "POINT"]
    for (wname, waves), (vname, ve), (lname, le), (rname, r), (sname, sh), (pname, off, t), \
            kind in itertools.product(list(wave_sets()), views, lights, radii, shutters, places,
                                      kinds):
        yield Case(f"{wname}/{vname}/{kind}:{lname}/{rname}/{sname}/{pname}", waves,
                   camera(ve, off), light(kind, le, r, off, moving=sname != "zero"),
                   t - sh, t)
    # cameras the main sweep does not reach
    waves = dict(wave_sets())["one"]
    sun = light("SUN", 30.0, 0.0047, 0.0, False)
    for name, cam in (("ortho_down", camera(90.0, 0.0, ortho=True)),
                      ("ortho_low", camera(10.0, 0.0, ortho=True)),
                      ("below_water", camera(30.0, 0.0, below=True)),
                      ("straight_up", camera(-90.0, 0.0))):
        yield Case(f"camera/{name}", waves, cam, sun, 0.0, 1 / 24)
