"""The water's Fresnel reflectance, shared by the glint (``method``), the environment pass
(``environment``) and the supersampler (``supersample``); GLSL twin ``optics_lib.glsl``.

Schlick's approximation F = F0 + (1 - F0) (1 - cos theta)^5, with F0 = ((n - 1) /
(n + 1))^2 at normal incidence for water's index n = 1.333: 0.0204.  The glint takes it
at its facet's normal (``facet_fresnel``), the environment at the facet that mirrors the
view into each direction it looks up (``reflection_fresnel``); the two are one number
for one facet (tests/core/test_method.py).
"""

from __future__ import annotations

import numpy as np

WATER_INDEX = 1.333
WATER_F0 = ((WATER_INDEX - 1.0) / (WATER_INDEX + 1.0)) ** 2


def fresnel_schlick(cos_theta, f0=WATER_F0):
    c = np.clip(cos_theta, 0.0, 1.0)
    return f0 + (1.0 - f0) * (1.0 - c) ** 5


def facet_fresnel(incident, normal):
    """Schlick's Fresnel of a facet of unit ``normal`` seen along unit ``incident``.

    The plane model also shades facets that face away from the viewer (hidden in
    reality behind the wave's crest, common at grazing views).  Such a facet's mirror
    reflection is the one of the facet turned over, which faces the viewer at the
    angle |v . n|: its Fresnel factor is used, as the environment pass does
    (``environment.reflection_fresnel``), not the 1 that clamping a negative cosine
    to 0 would give (on the grazing scene a tenth of the glint came from such facets)."""
    return fresnel_schlick(np.abs(np.sum(incident * normal, -1)))


def reflection_fresnel(incident, reflected):
    """Schlick's Fresnel of the facet that mirrors unit ``incident`` into unit
    ``reflected``: r - v = -2 (v . n) n, so the cosine of incidence is |r - v| / 2.
    (The cosine of half the angle between -v and r, sqrt((1 - v . r) / 2), is the same
    number but cancels at grazing incidence, where r nears v: 4e-8 off in the factor at v . n = 0,
    found by hypothesis in tests/core/test_method.py.)"""
    half = 0.5 * np.linalg.norm(np.asarray(reflected) - np.asarray(incident), axis=-1)
    return fresnel_schlick(np.minimum(half, 1.0))
