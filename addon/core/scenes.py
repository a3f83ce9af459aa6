"""Named test scenes of the method, shared by the tests, the benchmark and the demo.

Each scene is a sea, a camera, a light and a shutter interval, chosen to load
one part of the method: the point-sampled band and its arc (``calm``), the
aliasing band (``glitter``), a light that moves during the shutter
(``moving_light``), the grazing limit (``grazing``), short waves passing through the
Nyquist band in the middle distance under a low light (``dusk``) and a light's disk
reflected whole in nearly flat water (``calm_lake``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .environment import latlong_directions, prefilter
from .geometry import Camera, Light
from .spectrum import SpectrumSettings, generate_waves
from .waves import Waves

FPS = 24.0


@dataclass(frozen=True)
class Scene:
    name: str
    waves: Waves
    light: Light
    eye: tuple
    target: tuple
    fov: float
    t1: float
    shutter: float = 1.0 / FPS

    @property
    def t0(self) -> float:
        return self.t1 - self.shutter

    def camera(self, width, height) -> Camera:
        return Camera.looking_at(self.eye, self.target, self.fov, width, height)

    def at_frame(self, frame: int) -> Scene:
        """The same scene ``frame`` frames later."""
        from dataclasses import replace
        return replace(self, t1=self.t1 + frame / FPS)


def sun(elevation_deg, azimuth_deg=0.0, diameter_deg=0.53, radiance=1.0):
    e, a = np.radians(elevation_deg), np.radians(azimuth_deg)
    return Light("SUN", (np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)),
                 np.radians(diameter_deg), (radiance,) * 3)


def calm() -> Scene:
    """Long gentle swell close to the camera, a sphere light low over the sea."""
    waves = generate_waves(SpectrumSettings(count=8, wind_velocity=4.0, wave_scale_min=1.5,
                                            wave_scale_max=25.0, spread=0.6, random_seed=11))
    light = Light("POINT", (60.0, 8.0, 6.0), 0.8, (1.0, 1.0, 1.0))
    return Scene("calm", waves, light, (0.0, 0.0, 2.0), (12.0, 1.5, 0.0), np.radians(50), 10.0)


def glitter(count: int = 32) -> Scene:
    """A broad wind sea down to 6 cm under a low sun: the glitter path (``count`` waves)."""
    waves = generate_waves(SpectrumSettings(count=count, wind_velocity=9.0, wave_scale_min=0.06,
                                            wave_scale_max=60.0, spread=0.7, random_seed=3))
    return Scene("glitter", waves, sun(5.0, diameter_deg=1.2), (0.0, 0.0, 8.0),
                 (80.0, 0.0, 0.0), np.radians(40), 20.0)


def moving_light() -> Scene:
    """A sphere light sweeping sideways fast enough to streak within one frame."""
    waves = generate_waves(SpectrumSettings(count=12, wind_velocity=6.0, wave_scale_min=0.3,
                                            wave_scale_max=30.0, spread=0.8, random_seed=5))
    light = Light("POINT", (50.0, -6.0, 8.0), 1.0, (1.0, 1.0, 1.0), position_end=(50.0, 6.0, 8.0))
    return Scene("moving_light", waves, light, (0.0, 0.0, 3.0), (25.0, 0.0, 0.0),
                 np.radians(45), 5.0)


def grazing() -> Scene:
    """The sun 1.5 degrees above the horizon, seen almost along the sea."""
    waves = generate_waves(SpectrumSettings(count=24, wind_velocity=8.0, wave_scale_min=0.08,
                                            wave_scale_max=40.0, spread=0.6, random_seed=8))
    return Scene("grazing", waves, sun(1.5, diameter_deg=0.8), (0.0, 0.0, 3.0),
                 (100.0, 0.0, 1.0), np.radians(35), 30.0)


def dusk() -> Scene:
    """A big sphere light 3 degrees above the horizon, 8 short waves (34 cm to 3 m) and a
    camera 3 m up: the waves cross the Nyquist band in the middle distance, where rows
    are partly resolved, and alias towards the horizon."""
    waves = generate_waves(SpectrumSettings(count=8, wind_velocity=5.0, wave_scale_min=0.25,
                                            wave_scale_max=4.0, spread=0.5, random_seed=21))
    light = Light("POINT", (300.0, -20.0, 18.0), 4.0, (1.0, 1.0, 1.0))
    return Scene("dusk", waves, light, (0.0, 0.0, 3.0), (60.0, -3.0, 0.0), np.radians(35), 12.0)


def calm_lake() -> Scene:
    """A big moon (2.2 degrees) 9 degrees up over nearly flat water: four ripples of 0.5
    to 2 mm, so the moon's reflection is one disk, 13 pixels across at 320 x 180, whose
    edge is the view ray's spread over the pixel."""
    waves = Waves.from_lists([2.0e-3, 1.3e-3, 0.8e-3, 0.5e-3], [2.6, 1.5, 0.85, 0.5],
                             np.radians([10.0, -25.0, 40.0, -60.0]), [0.0, 1.9, 4.1, 0.7])
    return Scene("calm_lake", waves, sun(9.0, azimuth_deg=3.0, diameter_deg=2.2),
                 (0.0, 0.0, 2.0), (40.0, 0.0, 0.0), np.radians(30), 40.0)


SCENES = {"calm": calm, "glitter": glitter, "moving_light": moving_light, "grazing": grazing,
          "dusk": dusk, "calm_lake": calm_lake}

SKY_LOBE = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


def sky(d):
    """A smooth analytic sky for the environment pass: a broad glow, a bright band along
    the horizon and a gradient (radiance RGB of unit directions (..., 3))."""
    return np.stack([0.2 + np.exp(8.0 * (d @ SKY_LOBE - 1.0)),
                     0.4 + 0.6 * np.exp(-(d[..., 2] / 0.3) ** 2),
                     0.5 + 0.5 * d[..., 2]], -1)


def sky_map(height=128):
    """``sky`` as a prefiltered map."""
    return prefilter(sky(latlong_directions(height)))
