"""The non-aliasing band's analytic temporal integral (paper section 3.2).

Between the two ends of a shutter interval the mirror reflection vector of the
point-sampled (non-aliasing) surface is taken to rotate at a constant rate
along a great circle: r(s) = rotate(r0, axis, s * theta), s in [0, 1].  The
light is a cone (a disk facing the point) of angular radius alpha around the
unit direction L.  The plane of the arc cuts the cone in an interval of the
circle's angle, and the contribution is the fraction of s spent inside it.

In the arc's own frame e1 = r0, e2 = axis x r0, the light lies at arc angle
phi_L = atan2(e2 . L, e1 . L), at signed distance d = axis . L = sin(h) from
the plane.  r(phi) . L = sqrt(1 - d^2) cos(phi - phi_L) >= cos(alpha) gives the
half-width beta = atan2(sqrt(sin^2 alpha - d^2), cos alpha): written this way it
stays accurate in float32 for tiny lights and is exact for lights wider than a
hemisphere (beta = pi, the whole circle).

Degenerate cases, each exact rather than lucky:
- theta = 0 (equal vectors, zero shutter): the limit, a point test r0 . L >= cos alpha;
- r1 = -r0: the arc is ambiguous; a fixed perpendicular axis is used.  Callers
  that can sweep 180 degrees or more split the interval into segments;
- a cone tangent to the plane: beta = 0, fraction 0, continuous from both sides;
- theta >= 2 pi: whole turns contribute 2 beta each.
"""

from __future__ import annotations

import numpy as np

from .waves import TWO_PI

ZERO_ARC = 1e-9  # below this many radians an arc is its start point


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def perpendicular(v):
    """A unit vector perpendicular to unit v, continuous away from v = -z (Duff et al. 2017)."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    sign = np.where(z >= 0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    return np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=-1)


def arc_from_endpoints(r0, r1):
    """(axis, theta) of the shortest great-circle arc from unit r0 to unit r1."""
    c = np.cross(r0, r1)
    s = np.linalg.norm(c, axis=-1)
    theta = np.arctan2(s, _dot(r0, r1))
    tiny = s <= 1e-12 * np.maximum(1.0, np.abs(theta))
    axis = np.where(tiny[..., None], perpendicular(r0), c / np.where(s > 0, s, 1.0)[..., None])
    return axis, theta


def rotate_about(v, axis, angle):
    """Rodrigues rotation of v about the unit axis by angle (broadcast)."""
    angle = np.asarray(angle)[..., None]
    return (v * np.cos(angle) + np.cross(axis, v) * np.sin(angle)
            + axis * _dot(axis, v)[..., None] * (1.0 - np.cos(angle)))


def relative_to_light(r1, light0, light1):
    """r1 seen in a frame where the light stays at light0: rotate light1 onto light0."""
    axis, angle = arc_from_endpoints(light1, light0)
    return rotate_about(r1, axis, angle)


def arc_light_frame(r0, axis, light):
    """(phi_L, d): the light's angle along the arc from r0 and its signed distance sin(h)."""
    e2 = np.cross(axis, r0)
    return np.arctan2(_dot(e2, light), _dot(r0, light)), _dot(axis, light)


def cone_half_width(d, alpha):
    """Half-width beta of the cone's cut through the arc's circle (0 if it misses)."""
    sin_a = np.sin(alpha)
    return np.arctan2(np.sqrt(np.maximum(sin_a * sin_a - d * d, 0.0)), np.cos(alpha))


def interval_overlap(length, centre, half_width):
    """Length of [0, length] inside the 2 pi-periodic interval centre +- half_width.

    ``length`` <= 2 pi, centre in [-pi, pi], half_width in [0, pi].
    """
    total = 0.0
    for m in (-1.0, 0.0, 1.0):
        lo = np.maximum(0.0, centre - half_width + TWO_PI * m)
        hi = np.minimum(length, centre + half_width + TWO_PI * m)
        total = total + np.maximum(hi - lo, 0.0)
    return total


def arc_fraction(r0, axis, theta, light, alpha):
    """Fraction of s in [0, 1] with angle(rotate(r0, axis, s theta), light) <= alpha.

    Shapes broadcast over pixels: vectors (..., 3), scalars (...).
    """
    theta = np.asarray(theta, dtype=np.result_type(r0, np.float32))
    phi_l, d = arc_light_frame(r0, axis, light)
    beta = cone_half_width(d, alpha)
    turns = np.floor(theta / TWO_PI)
    rest = theta - turns * TWO_PI
    covered = turns * np.minimum(2.0 * beta, TWO_PI) + interval_overlap(rest, phi_l, beta)
    moving = theta > ZERO_ARC
    point_hit = (_dot(r0, light) >= np.cos(alpha)).astype(theta.dtype)
    # float32 rounding of a light that covers the whole arc can give 1 + 1 ulp
    fraction = np.minimum(covered / np.where(moving, theta, 1.0), 1.0)
    return np.where(moving, fraction, point_hit)


def above_horizon(r0, axis, theta):
    """(a, b): the angles along the arc between which it lies above the horizon (z > 0);
    a = b where it lies wholly below.  On the arc's great circle z = R cos(phi - psi), with
    psi = atan2(e2.z, r0.z): the half circle about psi.  An arc of theta <= pi meets it
    in one piece."""
    e2 = np.cross(axis, r0)
    psi = np.arctan2(e2[..., 2], r0[..., 2])
    a = b = np.zeros(np.shape(theta))
    for m in (-1.0, 0.0, 1.0):
        lo = np.maximum(0.0, psi - 0.5 * np.pi + TWO_PI * m)
        hi = np.minimum(theta, psi + 0.5 * np.pi + TWO_PI * m)
        seen = hi > lo
        a, b = np.where(seen, lo, a), np.where(seen, hi, b)
    return a, b


def visible_arc_fraction(r0, axis, theta, light, alpha):
    """``arc_fraction`` of only the part of the arc above the horizon (``above_horizon``):
    a reflection below it meets the sea again, not the light."""
    a, b = above_horizon(r0, axis, theta)
    # a point (theta <= ZERO_ARC) has a, b within ZERO_ARC of 0: the part is the point
    # itself, which counts where it lies above the horizon
    share = np.where(theta > ZERO_ARC, (b - a) / np.maximum(theta, ZERO_ARC),
                     r0[..., 2] > 0.0)
    return arc_fraction(rotate_about(r0, axis, a), axis, b - a, light, alpha) * share


def arc_foot(r0, axis, light):
    """The point of the arc's great circle nearest the light, from which
    ``arc_coordinates`` measures u: the light projected on the circle's plane (r0 when
    the light sits on the axis)."""
    p = light - np.sum(light * axis, -1, keepdims=True) * axis
    norm = np.linalg.norm(p, axis=-1, keepdims=True)
    return np.where(norm > 1e-12, p / np.maximum(norm, 1e-300), r0)


def arc_coordinates(r0, axis, theta, light):
    """The arc in the light's frame, for the blurred (table) path.

    Returns (h, u0, u1): the angular distance of the light from the arc's great
    circle and the arc angles of the segment's ends measured from the foot of
    that perpendicular, using the copy of phi_L nearest the segment.
    """
    phi_l, d = arc_light_frame(r0, axis, light)
    centre = 0.5 * theta
    phi_l = phi_l + TWO_PI * np.round((centre - phi_l) / TWO_PI)
    h = np.arcsin(np.clip(d, -1.0, 1.0))
    return h, -phi_l, theta - phi_l


def equidistant_ends(h, u0, u1):
    """The ends of the arc ``arc_coordinates`` gives, (u0, -h) and (u1, -h), on the
    light's azimuthal equidistant map: each end keeps its direction from the light's
    centre in the tangent plane and moves to its true angular distance c from it.

    The table's line integral sees a disk in a plane.  The arc's ends there at (u, -h)
    lie sqrt(h^2 + u^2) from the centre, but on the sphere the right triangle with legs
    h and u has hypotenuse c, cos c = cos h cos u: for a light a degree wide the two
    agree to 3e-6 of its radius on its rim, for one 80 degrees wide the plane puts a reflection on
    its rim 91 degrees from its centre, and the blurred disk misses a rim the exact arc
    lights.  Here the segment between the moved ends meets the light's rim where the
    arc's ends do, and for small lights it is the plane's.  c from
    sin^2(c / 2) = sin^2(h / 2) + sin^2(u / 2) - 2 sin^2(h / 2) sin^2(u / 2), which
    float32 keeps to its precision for arcs a sun's width from the light (1 - cos h cos u
    would keep a quarter of a percent).  Returns the two ends, (..., 2) each."""
    def moved(u):
        a, b = np.sin(0.5 * h) ** 2, np.sin(0.5 * u) ** 2
        q = np.clip(a + b - 2.0 * a * b, 0.0, 1.0)
        c = 2.0 * np.arctan2(np.sqrt(q), np.sqrt(1.0 - q))
        planar = np.hypot(u, h)
        scale = np.where(planar > 1e-12, c / np.where(planar > 1e-12, planar, 1.0), 1.0)
        return np.stack([u * scale, -h * scale], -1)
    return moved(u0), moved(u1)
