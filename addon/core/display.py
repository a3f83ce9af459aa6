"""The scene's view transform as a lookup table: from scene-linear radiance to what the
display shows.

A 3D view's draw handler writes into Blender's overlay buffer, which is already in
display space: Blender colour-manages the scene's own pixels, not a handler's.  So
the viewport applies the view transform itself, and takes it from Blender rather
than from a hand-written curve: Blender colour-manages the table's nodes once per
change of the view settings (``addon/view_transform.py``), and this module says where the
nodes lie and how a colour between them is read.

A view transform (Filmic, AgX, Khronos PBR Neutral) mixes the channels, so the
table is 3-D.  Its axes are a log shaper of each channel,

    t(v) = log2(1 + v / SHAPER_TOE) / SPAN,

linear below the toe (where sRGB's own toe is) and logarithmic above it, where
every view transform is smooth in stops: the nodes lie a third of a stop apart.
SPAN puts node ``UNIT_NODE`` exactly at radiance 1, where Standard clips: a
trilinear read across that kink would be off by 7 code values.  Radiance past
``SHAPER_MAX`` (about 10^4) reads the last node, which every view transform has long
since clipped.  How close the reads come to Blender's own colour management is
measured in ``tests/addon/test_view_transform.py``.
"""

from __future__ import annotations

import numpy as np

LUT_SIZE = 65  # nodes an axis
SHAPER_TOE = 2.0 ** -8  # scene-linear radiance where the shaper turns from linear to log
UNIT_NODE = 24  # the node at radiance 1
SPAN = float(np.log2(1.0 + 1.0 / SHAPER_TOE)) * (LUT_SIZE - 1) / UNIT_NODE
SHAPER_MAX = SHAPER_TOE * (2.0 ** SPAN - 1.0)  # the last node's radiance


def lut_coordinate(radiance):
    """t in [0, 1] along an axis of the table, per channel (negatives read as 0)."""
    v = np.clip(np.asarray(radiance, np.float64), 0.0, SHAPER_MAX)
    return np.log2(1.0 + v / SHAPER_TOE) / SPAN


def lut_radiance(t):
    """The inverse of ``lut_coordinate``: the radiance at coordinate t."""
    return SHAPER_TOE * (np.exp2(np.asarray(t, np.float64) * SPAN) - 1.0)


def lut_nodes(size: int = LUT_SIZE) -> np.ndarray:
    """(size, size, size, 3) radiances of the nodes, indexed [b, g, r]: red runs
    fastest, as a 3-D texture's x does."""
    axis = lut_radiance(np.linspace(0.0, 1.0, size))
    b, g, r = np.meshgrid(axis, axis, axis, indexing="ij")
    return np.stack([r, g, b], -1)


def display_transform(lut: np.ndarray, radiance) -> np.ndarray:
    """What the display shows for scene-linear ``radiance`` (..., 3): the table
    ((size, size, size, 3), from ``lut_nodes``' radiances) read trilinearly."""
    size = lut.shape[0]
    x = lut_coordinate(radiance) * (size - 1)
    i0 = np.minimum(np.floor(x).astype(int), size - 2)
    f = x - i0
    out = 0.0
    for corner in range(8):
        bits = [(corner >> k) & 1 for k in range(3)]  # r, g, b
        weight = np.prod([f[..., k] if bit else 1.0 - f[..., k]
                          for k, bit in enumerate(bits)], axis=0)
        r, g, b = (i0[..., k] + bit for k, bit in enumerate(bits))
        out = out + weight[..., None] * lut[b, g, r]
    return out


OVERLAY_GAMMA = 2.2


def display_to_overlay(shown):
    """What to write into a 3D view's overlay buffer for the display to show ``shown``.

    Blender composites that buffer over the colour-managed scene in a "display linear"
    space it takes as a 2.2 power (its OCIO display shader raises the scene's display
    colour to 2.2, adds the overlays, and takes the 2.2 root), and the buffer itself is
    an sRGB-encoded texture that decodes what it holds.  A value written there linear
    is shown as its 2.2 root: measured in the window, the sRGB decoding instead
    showed the water 5/255 too bright in the dark (tests/viewport)."""
    return np.maximum(np.asarray(shown, np.float64), 0.0) ** OVERLAY_GAMMA


def srgb_to_linear(encoded):
    """The sRGB transfer function's inverse: the overlay buffer's texels as read back
    (sRGB-encoded) in the linear values its blending works in."""
    c = np.asarray(encoded, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
