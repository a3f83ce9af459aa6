"""The water's Fresnel reflectance, shared by the glint (``method``), the environment pass
(``environment``) and the supersampler (``supersample``); GLSL twin ``optics_lib.glsl``.

The exact reflectance of unpolarised light at a dielectric of index n = 1.333 (water)
seen from air, as Cycles' Fresnel node takes it (``fresnel_dielectric``): 0.0204 at
normal incidence, 1 at grazing.  Schlick's polynomial, which Glint took before 0.9, is
0.77 to 1.14 of it over the angles a glint is seen at (0.86 at 40 degrees, 0.77 at 50,
0.85 at 60, 1.14 at 80: docs/accuracy.md, against Cycles).  Every factor is taken at
the facet that makes the reflection: the glint's at the facet that mirrors the view
into the light (``reflection_fresnel`` with the light's direction: the half vector),
the environment's at the facet that mirrors it into each direction it looks up, the
supersampler's at each sample's own facet (``facet_fresnel``); the two are one number
for one facet (tests/core/test_method.py).  The water body's transmitted share is 1
minus the factor at the mean surface's facet.
"""

from __future__ import annotations

import numpy as np

WATER_INDEX = 1.333


def fresnel_dielectric(cos_theta, index=WATER_INDEX):
    """Unpolarised reflectance at incidence cos_theta onto a dielectric of ``index`` > 1:
    with g = sqrt(n^2 - 1 + c^2), F = (g - c)^2 / 2 (g + c)^2 (1 + ((c (g + c) - 1)
    / (c (g - c) + 1))^2), the mean of Fresnel's s and p reflectances (Born & Wolf 1.5;
    tested against them in tests/core/test_optics.py)."""
    c = np.clip(cos_theta, 0.0, 1.0)
    g = np.sqrt(index * index - 1.0 + c * c)
    a = (g - c) / (g + c)
    b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0)
    return 0.5 * a * a * (1.0 + b * b)


def facet_fresnel(incident, normal):
    """The Fresnel factor of a facet of unit ``normal`` seen along unit ``incident``.

    The plane model also shades facets that face away from the viewer (hidden in
    reality behind the wave's crest, common at grazing views).  Such a facet's mirror
    reflection is the one of the facet turned over, which faces the viewer at the
    angle |v . n|: its Fresnel factor is used, as the environment pass does
    (``environment.reflection_fresnel``), not the 1 that clamping a negative cosine
    to 0 would give (on the grazing scene a tenth of the glint came from such facets)."""
    return fresnel_dielectric(np.abs(np.sum(incident * normal, -1)))


def reflection_fresnel(incident, reflected):
    """The Fresnel factor of the facet that mirrors unit ``incident`` into unit
    ``reflected``: r - v = -2 (v . n) n, so the cosine of incidence is |r - v| / 2.
    (The cosine of half the angle between -v and r, sqrt((1 - v . r) / 2), is the same
    number but cancels at grazing incidence, where r nears v: 4e-8 off in the factor at v . n = 0,
    found by hypothesis in tests/core/test_method.py.)"""
    half = 0.5 * np.linalg.norm(np.asarray(reflected) - np.asarray(incident), axis=-1)
    return fresnel_dielectric(np.minimum(half, 1.0))
