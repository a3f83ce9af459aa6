"""The per-pixel antialiased glint: the paper's method, its variants, and point sampling.

For each pixel (sections 3.1-3.3 of the paper):

1. the pixel's ray meets the plane z = 0 at P, with footprint dP/dx, dP/dy;
2. each wave gets its weight w in the point-sampled band (``rdf.nyquist_weight``);
3. the point-sampled band gives the mean normal, hence the mean reflection
   r(t), at the ends of the shutter interval (or of each of ``segments`` parts);
4. the aliasing band (and, in the elliptical variant, the footprint spread of
   the point-sampled band) gives a slope covariance, mapped into a reflection
   distribution (RDF) around r(t);
5. with no covariance the light's time fraction is the exact arc integral
   (``arc.arc_fraction``); otherwise it is the table's line integral of the
   blurred disk along the same arc (``table.line_integral``), circular as in
   the paper or through ``rdf.elliptical_rescale`` (``shade_cell``: steps 1-5);
6. beyond the paper, in FULL_ELLIPTICAL, a pixel step 5 finds lit is cut into
   a grid of cells along its footprint's long axis and across it, as many as its
   own error estimate asks for (``rdf.cell_counts``), each shaded by steps 1-5 as
   a pixel of its own, and their mean replaces its coverage (``refine_cells``);
   and the shutter is split at its thirds (``segments`` = 3): the reflection's
   path is three arcs, not one.

``coverage`` is the fraction of pixel area x shutter interval whose mirror
reflection hits the light; ``glint`` is coverage x Fresnel x light radiance.
Given a prefiltered World (``core.environment``), the same reflection
distribution and arc also filter the sky (``env``), and the water body shows
through the transmitted part (``water``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from . import arc, environment, rdf
from .geometry import (
    Camera,
    Light,
    in_extent,
    light_cone,
    normalize,
    ocean_coverage,
    pixel_centres,
    pixel_ray,
    pixel_rays,
    pixel_rays_of,
    ray_frame,
    reflect_dir,
    with_start,
)
from .optics import reflection_fresnel
from .table import DEFAULT_SHAPE, SUPPORT_K, line_integral, load_table, normal_cdf
from .waves import Waves, fold_phases, surface_normal

MODES = ("OFF", "SPATIAL", "TEMPORAL", "FULL", "FULL_ELLIPTICAL")
COVARIANCE_EPS = 1e-14  # slope variance below which a pixel has no aliasing band
FAINT = 1e-5  # coverage below which the blurred disk's table lookup is skipped
BLEND_SIGMA = 0.03  # blur (in light radii) below which the exact arc takes over
# what the early-out left out at a pixel: nothing, the table lookup, the whole lobe
SKIPPED_NONE, SKIPPED_LOOKUP, SKIPPED_LOBE = 0, 1, 2
# the most cells a lit pixel is cut into along its footprint in FULL_ELLIPTICAL
# (``refine_cells``), as a bake's default; across it an eighth as many
# (``refine_across``; twice as many where the sweep across stays wide, ``rdf.WIDE_SWEEP``),
# and where the lobe is sharp against the light at least half as many along and a quarter
# across (``rdf.SHARP_LOBE``); a 3D view's default is fewer (each redraw pays for them).
# The waves' phase runs along the footprint: at 320x180, 32 x 4 cells took the calm sea's
# error from 0.036 to 0.016 and the dusk's from 0.098 to 0.070 (16 x 8: 0.036, 0.096, at
# the same cost as 32 x 4; 32 x 8: 0.017, 0.066, at twice it)
REFINE_CELLS = 32
VIEWPORT_REFINE_CELLS = 4
REFINE_ACROSS_RATIO = 8
MOST_CELLS = 32  # the most any setting may ask for along a pixel
# shutter segments in FULL_ELLIPTICAL, the GPU's most: a rim's arc is an arc only while
# the normal turns steadily, and the calm lake's rim needed three (docs/accuracy.md)
SEGMENTS = 3
# the whole pixel's coverage from which its cells' mean starts to replace it, and wholly
# (``refine_weight``: why so low)
REFINE_FROM, REFINE_FULL = 1e-5, 1e-4
# how far a sharp lobe reaches, in its standard deviations (``rim_weight``: why 3)
RIM_REACH = 3.0
# the cells along a lit pixel's footprint that a coarse cell stands for (``refine_cells``)
COARSE = 4
# the half vector's height over the plane from which the lobe is linearised at its centre
# (``lobe_centre``), and wholly from: below, a facet that steep stands for nothing lit
CENTRE_FROM, CENTRE_FULL = 0.05, 0.1
# how far from the mean slope, in the slopes' standard deviations, the lobe may still be
# linearised at the slope that meets the light (``lobe_centre``), and from where not at
# all: float32 holds the Gaussian's density exp(-m^2 / 2) as a normal number up to 13.2
CENTRE_REACH_FULL, CENTRE_REACH_NONE = 13.0, 17.0
REACH_EPS = 1e-12  # the slopes' variance added in every direction there (``within_reach``)
# Gauss-Legendre's nodes and weights on [-1, 1] for ``horizon_share``'s band integrals
HORIZON_NODES, HORIZON_WEIGHTS = np.polynomial.legendre.leggauss(8)
HORIZON_WIDEST = 1.5  # the widest light's radius the gnomonic plane takes (rad; tan 14)


@dataclass(frozen=True)
class Settings:
    """What the method does per pixel.  ``mode`` picks defaults; the flags override them.

    OFF             one ray through the pixel centre at the frame time
    SPATIAL         band split and RDF at the frame time, no temporal integral
    TEMPORAL        every wave point-sampled, analytic arc over the interval
    FULL            the paper: band split, arc integral, circular RDF
    FULL_ELLIPTICAL FULL with the elliptical RDF, the footprint variance, lit
                    pixels cut into up to ``REFINE_CELLS`` cells along and an eighth
                    as many across, a quarter where the lobe is sharp against the
                    light (``refine_cells``, ``rdf.cell_counts``; runs of ``COARSE``
                    along shaded first as one cell, their own cells only where lit),
                    the shutter in three segments and the lobe linearised where it
                    meets the light (``lobe_centre``)
    """

    mode: str = "FULL"
    elliptical: bool | None = None
    footprint: bool | None = None
    refine: int | None = None  # the most cells along a lit pixel's footprint; 1: none
    segments: int | None = None  # arcs the shutter is split into (None: the mode's)
    nyquist_lo: float = rdf.NYQUIST_LO
    nyquist_hi: float = rdf.NYQUIST_HI
    fresnel: bool = True
    table_shape: tuple = DEFAULT_SHAPE
    # skips: each keeps the image (tests/core/test_skips.py) and can be switched off
    early_out: bool = True   # no light arithmetic where the lobe cannot reach the light
    cull: bool = True        # a pixel's fully aliasing waves: one precomputed covariance
    hidden_light: bool = True  # a light below the horizon: no glint at all
    # only the part of a light above the horizon lights the sea (``horizon_share``), where
    # the light crosses it (Light.crosses_horizon): what a reflection can reach
    horizon: bool = True
    # beyond the paper (#25): the view ray's own spread over the pixel in the lobe
    view_spread: bool = True
    # beyond the paper (#25): the lobe linearised where it meets the light, not at its mean
    # (None: in FULL_ELLIPTICAL)
    lobe_centre: bool | None = None
    # beyond the paper (#25): a lit pixel's cells first shaded in runs of ``COARSE`` along
    # it, each run's own cells only where the run sees light (``refine_cells``)
    coarse: bool = True
    # beyond the paper (#25): a sharp lobe's pixel cut into cells wherever its box could
    # reach the light, whatever its coverage (``rim_weight``)
    rim: bool = True
    # beyond the paper (#25): up to twice the cells across where the reflection's sweep
    # across each stays wide (``rdf.WIDE_SWEEP``)
    wide: bool = True

    def validate(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.segments is not None and not 1 <= int(self.segments) <= 64:
            raise ValueError("segments must be between 1 and 64")
        if self.refine is not None and not 1 <= int(self.refine) <= MOST_CELLS:
            raise ValueError(f"refine must be between 1 and {MOST_CELLS} cells")
        if not 0.0 <= self.nyquist_lo < self.nyquist_hi:
            raise ValueError("need 0 <= nyquist_lo < nyquist_hi")

    @property
    def classify(self) -> bool:
        return self.mode in ("SPATIAL", "FULL", "FULL_ELLIPTICAL")

    @property
    def temporal(self) -> bool:
        return self.mode in ("TEMPORAL", "FULL", "FULL_ELLIPTICAL")

    @property
    def use_elliptical(self) -> bool:
        return self.mode == "FULL_ELLIPTICAL" if self.elliptical is None else self.elliptical

    @property
    def refine_cells(self) -> int:
        if not self.classify:
            return 1
        default = REFINE_CELLS if self.mode == "FULL_ELLIPTICAL" else 1
        return default if self.refine is None else int(self.refine)

    @property
    def refine_across(self) -> int:
        """The most cells across a lit pixel's footprint that its waves and view may ask
        for: an eighth of those along it (the waves' phase runs mostly along it), at least
        1.  Where the lobe is sharp against the light, ``rdf.cell_counts`` gives it a
        quarter of those along instead, past this cap (``rdf.SHARP_SHARES``), and where
        the reflection's sweep across stays wide, twice it (``rdf.WIDE_SWEEP``)."""
        return max(1, self.refine_cells // REFINE_ACROSS_RATIO)

    @property
    def segment_count(self) -> int:
        """Arcs the shutter is split into: ``segments``, or ``SEGMENTS`` in FULL_ELLIPTICAL
        and 1 otherwise."""
        if self.segments is not None:
            return int(self.segments)
        return SEGMENTS if self.mode == "FULL_ELLIPTICAL" else 1

    @property
    def use_lobe_centre(self) -> bool:
        on = self.mode == "FULL_ELLIPTICAL" if self.lobe_centre is None else self.lobe_centre
        return on and self.classify

    @property
    def use_footprint(self) -> bool:
        on = self.mode == "FULL_ELLIPTICAL" if self.footprint is None else self.footprint
        return on and self.classify


def sample_times(t0, t1, settings: Settings, frame_time=None):
    """(times, shutter fractions) at which the point-sampled band is evaluated."""
    if settings.temporal and t1 > t0:
        s = np.linspace(0.0, 1.0, settings.segment_count + 1)
        return t0 + (t1 - t0) * s, s
    tf = t1 if frame_time is None else frame_time
    s = 1.0 if t1 <= t0 else (tf - t0) / (t1 - t0)
    return np.array([tf]), np.array([s])


def lobe_trace(jacobian, slope_cov):
    """tr(J Sigma J^T): the RDF's total variance, a bound on its largest eigenvalue."""
    c0, c1 = jacobian[..., 0], jacobian[..., 1]
    return (slope_cov[..., 0, 0] * np.sum(c0 * c0, -1) + 2.0 * slope_cov[..., 0, 1]
            * np.sum(c0 * c1, -1) + slope_cov[..., 1, 1] * np.sum(c1 * c1, -1))


def unreachable(r_a, r_b, theta, light_dir, alpha, trace):
    """Pixels whose whole arc (from r_a through theta to r_b) stays farther from the light
    than the lobe can reach.

    Every point of the arc is within theta / 2 of its midpoint, (r_a + r_b) / |r_a + r_b|
    (an arc within 0.002 rad of a half turn is never judged out of reach).  The table's
    blurred disk vanishes (to exp(-K^2 / 2) = 4e-6) beyond alpha + K sigma, and
    the elliptical squeeze moves that edge to at most alpha + (K + 1) sqrt(lambda_max
    + alpha^2 / 4) (README, skips); lambda_max <= trace.  So the coverage there is 0
    to 4e-6, and the exact arc's is exactly 0.
    """
    mid = r_a + r_b
    norm = np.linalg.norm(mid, axis=-1)
    gap = np.arctan2(np.linalg.norm(np.cross(mid, light_dir), axis=-1),
                     np.sum(mid * light_dir, -1)) - 0.5 * theta
    return (norm > 1e-3) & (gap > alpha + (SUPPORT_K + 1.0) * np.sqrt(trace + 0.25 * alpha
                                                                       * alpha) + 1e-6)


def faint(h, u0, u1, sigma2, alpha):
    """Segments along which the blurred disk stays below ``FAINT``: its value anywhere is
    at most the disk's area times the Gaussian's largest density over the disk,
    (alpha^2 / 2 sigma^2) exp(-(rho - alpha)^2 / 2 sigma^2) at distance rho >= alpha."""
    straddles = u0 * u1 <= 0.0
    rho = np.where(straddles, np.abs(h), np.sqrt(h * h + np.minimum(u0 * u0, u1 * u1)))
    s2 = np.maximum(sigma2, 1e-30)
    gap = np.maximum(rho - alpha, 0.0)
    return 0.5 * alpha * alpha / s2 * np.exp(-0.5 * gap * gap / s2) < FAINT


def within_reach(offset, slope_cov):
    """1 where the slope ``offset`` from the mean lies within ``CENTRE_REACH_FULL``
    standard deviations of the slopes' Gaussian N(0, slope_cov) (its Mahalanobis
    distance), fading to 0 at ``CENTRE_REACH_NONE``: how far ``lobe_centre`` may move the
    lobe's linearisation from the mean.  The Gaussian is widened by a slope of 1e-6 in
    every direction, so that where it has no spread (or none across a swell) the mean
    alone is in reach."""
    xx, yy = slope_cov[..., 0, 0] + REACH_EPS, slope_cov[..., 1, 1] + REACH_EPS
    xy = slope_cov[..., 0, 1]
    ox, oy = offset[..., 0], offset[..., 1]
    # m^2 det(Sigma) = offset^T adj(Sigma) offset: the distance without the inverse
    m2_det = ox * ox * yy - 2.0 * ox * oy * xy + oy * oy * xx
    m2 = m2_det / np.maximum(xx * yy - xy * xy, REACH_EPS * REACH_EPS)
    return 1.0 - rdf.smoothstep(CENTRE_REACH_FULL ** 2, CENTRE_REACH_NONE ** 2, m2)


def lobe_target(reflection, jacobian, slope_cov, view, light_dir, a2):
    """Where ``lobe_centre`` linearises the mirror: the mean of the product of the lobe's
    Gaussian (about the reflection, covariance J Sigma J^T and the view's spread) and the
    light's disk taken as a Gaussian of its variance a2 = alpha^2 / 4 a direction, in the
    plane tangent at the reflection: r + C (C + a2 I)^-1 d for the light's offset d.

    The lobe is often long and thin: a grazing view turns the reflection's azimuth by a
    slope across the view tens of times less than its elevation by one along it.  Its
    trace alone (0.12.5 and before: the target (sigma2 l + a2 r) normalised, this with C
    = sigma2 I) moved the target all the way to a light beside the lobe, across the
    lobe's narrow side, where J was linearised far from the facets that do reach the
    disk.  Measured under the dusk's sphere light lowered to z = 4 m (its far reflection
    near the horizon, 240x135, one instant, one cell a pixel, no view spread), against
    the lobe's own slope Gaussian mirrored exactly (2 x 10^5 draws a pixel): the rows
    83 to 240 m out 1.06 to 1.20 of it with the trace, 0.995 to 1.017 with C; the mean's
    own linearisation 0.995 to 1.011.  The offset is split along d (e1) and across it
    (e2, which takes K's off-diagonal term), so no other axis is needed; where the
    light is the reflection, d is 0 and so is the step.  The part of d along r keeps
    the trace's weight, sigma2 / (sigma2 + a2) with sigma2 half of C's trace, as before:
    for C = sigma2 I this is 0.12.5's target exactly.  (0.12.6 passed sigma2 in, half
    the lobe's trace in 3-D, which C's projection onto the tangent plane keeps to 2e-4.)

    Whole frames against seeded references (64^2 x 8 samples a lit pixel, two seeds
    averaged), light over the reference's: the dusk's light at z = 6, 4, 2 and 0 m
    1.039, 1.051, 1.040, 1.035 -> 1.003, 1.006, 0.998, 1.005 (240x135); the grazing sea
    under a sun 0.3 degrees up 1.012 -> 1.001.  The bench's scenes over their 8 frames
    (320x180): relative L2 the same to 0.3 % but the moving light's 1.3 % lower and the
    dusk's 1.2 % higher (0.0687 -> 0.0695, its light 1.000 -> 0.996), whose far rows the
    trace's target had lit 1 to 10 % above their own Gaussian's light."""
    d = light_dir - reflection
    radial = np.sum(d * reflection, -1)
    d_t = d - radial[..., None] * reflection
    length = np.linalg.norm(d_t, axis=-1)
    e1 = d_t / np.maximum(length, 1e-30)[..., None]
    e2 = np.cross(reflection, e1)
    cov = rdf.rdf_covariance(jacobian, slope_cov, e1, e2)
    if view is not None:
        cov = cov + rdf.view_covariance(*view, e1, e2)
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    # K = C (C + a2 I)^-1 = I - a2 (C + a2 I)^-1, its first column.  Written so, with C's
    # determinant ac - b^2 (>= 0) held apart and kept from going negative, |K| stays
    # within [0, 1] along and 1/2 across in float32 (the GLSL) where C is nearly rank one
    # and far wider than a small light; formed as C (C + a2 I)^-1 the two cancelling
    # products there put K off by up to 1e22 in float32 numpy, and the GLSL's target
    # at NaN (test_a_nearly_rank_one_lobe_keeps_its_target_in_float32)
    det = np.maximum(a2 * (a + c + a2) + np.maximum(a * c - b * b, 0.0), 1e-300)
    along = 1.0 - a2 * (c + a2) / det
    across = b * a2 / det
    half_trace = 0.5 * (a + c)
    w = half_trace / np.maximum(half_trace + a2, 1e-300)
    step = (length * along)[..., None] * e1 + (length * across)[..., None] * e2
    return normalize(reflection + step + (w * radial)[..., None] * reflection)


def lobe_centre(incident, slopes, reflection, jacobian, light_dir, alpha, slope_cov,
                view=None):
    """(centre, Jacobian): where the lobe's Gaussian in reflection space is centred and
    the mirror's Jacobian dr/ds that shapes it, at one shutter end (beyond the paper, #25).

    The slopes are a Gaussian N(s, Sigma) around the point-sampled band's ``slopes``; the
    lobe is its image through r(s), linearised.  The paper linearises at the mean, r(s)
    and J(s); where the lobe is wide against the light (far glitter: tenths of a radian
    against a few thousandths) the light is met by facets far from the mean, and at a
    grazing view J changes threefold between them.  Linearised instead at the slope s*
    that mirrors the view into a target t, r(s') ~ t + J(s*) (s' - s*), the lobe is
    centred on t + J(s*) (s - s*) with covariance J(s*) Sigma J(s*)^T, and its density at
    t is the Gaussian's exact density of mirrored directions there.  The target is the
    mean of the product of the lobe (its covariance, and ``view``'s spread (g_x, g_y) or
    None) and the light's disk taken as a Gaussian of its variance alpha^2 / 4
    (``lobe_target``): the light's centre for a lobe much wider than it in every
    direction, the mean itself for one much narrower (then s* = s and nothing changes),
    and between for a lobe wide one way and narrow the other.  s* is the half vector's
    slope; where the half vector lies within ``CENTRE_FULL`` of the plane (facets steeper
    than 84 degrees, or facing away) the mean's linearisation takes over, wholly below
    ``CENTRE_FROM``.

    So it does where s* lies past ``CENTRE_REACH_FULL`` of the slopes' standard
    deviations from s (``within_reach``, wholly past ``CENTRE_REACH_NONE``).  There the
    exact density at t is below what float32 holds, and J(s*) says nothing of the map
    between s* and s.  Seen at the horizon, a light low enough to be met there asks for
    slopes 3 to 11 (the mean's spread a tenth), where J(s*) has shrunk a thousandfold, so
    the lobe came back within a light radius of the light: a line of glow along the
    horizon, from pixels that the reference leaves dark (the calm sea under a sun 2
    degrees wide, 1 degree up, 160x90: the frame's light 1.207 of the reference's and
    its relative L2 0.206, the horizon's row 1.58 against 0.263; with the reach 0.986,
    0.077 and 0.248).

    The centre is the point at the distance |J(s*) (s - s*)| from t along that step, so
    that where t is the light's centre the table's plane (true angles from the light,
    ``arc.equidistant_ends``) sees that exact offset (``tests/core/test_lobe_centre.py``).

    Measured on each scene's first frame at 320x180 in numpy against the bench's
    references (docs/accuracy.md): the open sea's light 0.963 -> 0.985 of the
    reference's and its relative L2 0.198 -> 0.156, the grazing sun's 0.968 -> 1.000 and
    0.178 -> 0.119, the dusk's 0.996 -> 1.002 and 0.067 -> 0.058; the calm sea, the
    moving light and the calm lake unchanged (to 0.0002).  The product's full covariance
    (0.12.6, ``lobe_target``) in place of its trace: docs/accuracy.md, "A long lobe
    beside a low light"."""
    a2 = 0.25 * alpha * alpha
    target = lobe_target(reflection, jacobian, slope_cov, view, light_dir, a2)
    half = normalize(target - incident)
    up = rdf.smoothstep(CENTRE_FROM, CENTRE_FULL, half[..., 2])[..., None]
    s_star = -half[..., :2] / np.maximum(half[..., 2:], CENTRE_FROM)
    up = up * within_reach(slopes - s_star, slope_cov)[..., None]
    jac = rdf.rdf_jacobian(incident, s_star)
    # t + J(s*) (s - s*) lies in the plane tangent at t: the point at that distance from t
    # along it (the table's plane puts the ends at their true angles, arc.equidistant_ends)
    step = (jac @ (slopes - s_star)[..., None])[..., 0]
    length = np.linalg.norm(step, axis=-1, keepdims=True)
    centre = np.cos(length) * target + np.sinc(length / np.pi) * step
    return (normalize(reflection + up * (centre - reflection)),
            jacobian + up[..., None] * (jac - jacobian))


def _disk_band(lo, hi, x0, y0, sx, sy, radius):
    """The integral over y in [lo, hi] of the lobe's Gaussian N((x0, y0), diag(sx^2, sy^2))
    (unnormalised along y) over the disk's chord at y, by ``HORIZON_NODES``."""
    half, mid = 0.5 * (hi - lo), 0.5 * (hi + lo)
    total = np.zeros(np.shape(half))
    for x, w in zip(HORIZON_NODES, HORIZON_WEIGHTS, strict=True):
        y = mid + half * x
        chord = np.sqrt(np.maximum(radius * radius - y * y, 0.0))
        across = normal_cdf((chord - x0) / sx) - normal_cdf((-chord - x0) / sx)
        total = total + w * across * np.exp(-0.5 * ((y - y0) / sy) ** 2)
    return half * total


def horizon_share(x0, y0, sx, sy, horizon, radius):
    """The share of a lobe's mass on the light's disk that lies above the horizon.

    In the light's gnomonic plane (``_horizon_frame``) the disk is a circle of ``radius``
    about the origin and the horizon the line y = ``horizon``: both exact, since the
    plane maps the light's cone to a circle and great circles to lines.  The lobe there
    is a Gaussian about (x0, y0), its spreads sx and sy across and up (its correlation
    left out).  Each chord of the disk at height y takes the lobe's mass across it in
    closed form (normal CDFs), and the chords above y = horizon and below it are
    integrated by Gauss-Legendre, each over its part of the band where the lobe and the
    disk meet (SUPPORT_K spreads).  A lobe much wider than the light gives the visible
    segment's share of the disk's area; a narrow one its own mass above the line.  Where
    the band is empty (the lobe misses the disk, or has no spread) the share is whether
    its centre is above the horizon.  Measured against Monte Carlo and both limits'
    closed forms in ``tests/core/test_horizon.py``."""
    sx = np.maximum(sx, 1e-30)
    sy = np.maximum(sy, 1e-30)
    reach = np.sqrt(np.maximum(radius * radius
                               - np.maximum(np.abs(x0) - SUPPORT_K * sx, 0.0) ** 2, 0.0))
    lo = np.maximum(-reach, y0 - SUPPORT_K * sy)
    hi = np.minimum(reach, y0 + SUPPORT_K * sy)
    cut = np.clip(horizon, lo, np.maximum(lo, hi))
    above = _disk_band(cut, hi, x0, y0, sx, sy, radius)
    whole = _disk_band(lo, cut, x0, y0, sx, sy, radius) + above
    centre = np.asarray(y0 > horizon, np.float64)
    share = np.clip(above / np.where(whole > 0.0, whole, 1.0), 0.0, 1.0)
    return np.where((hi > lo) & (whole > 0.0), share, centre)


def _horizon_frame(q, light_dir, alpha):
    """The light's gnomonic plane at a lobe centred on q: whether it holds q, (x0, y0) of
    q, the horizon's height there, the disk's radius and the plane's axes (across, up).
    It does not where the light is straight up or q faces away from it: nothing is cut
    there."""
    up = np.array([0.0, 0.0, 1.0]) - light_dir[..., 2:] * light_dir
    height = np.linalg.norm(up, axis=-1, keepdims=True)
    up = up / np.maximum(height, 1e-12)
    across = np.cross(up, light_dir)
    depth = np.sum(q * light_dir, -1)
    inside = (height[..., 0] > 1e-6) & (depth > 1e-6)
    depth = np.where(inside, depth, 1.0)
    x0 = np.sum(q * across, -1) / depth
    y0 = np.sum(q * up, -1) / depth
    horizon = -light_dir[..., 2] / np.maximum(height[..., 0], 1e-12)
    radius = np.tan(np.minimum(alpha, HORIZON_WIDEST))
    return inside, x0, y0, horizon, radius, across, up


def visible_share(q, light_dir, alpha, lobe):
    """``horizon_share`` of a lobe centred on q, its covariance ``lobe`` = (cov, e0, e1) in
    the basis e0, e1."""
    inside, x0, y0, horizon, radius, across, up = _horizon_frame(q, light_dir, alpha)
    cov, e0, e1 = lobe

    def spread(axis):
        v = np.stack([np.sum(axis * e0, -1), np.sum(axis * e1, -1)], -1)
        return np.sqrt(np.maximum(np.einsum("...i,...ij,...j->...", v, cov, v), 0.0))
    sx, sy = spread(across), spread(up)
    return np.where(inside, horizon_share(x0, y0, sx, sy, horizon, radius), 1.0)


def swept_share(q_a, axis_q, theta_q, h, u0, light_dir, alpha, cov):
    """``visible_share`` of the lobe swept along its arc over a segment of the shutter.

    The blurred coverage integrates the lobe along the arc from q_a (``arc_coordinates``'
    h and u0, its covariance ``cov`` in the basis (axis_q x foot, axis_q)), and over a long
    arc the lobe's share at any one point says little: an arc that crosses the disk from
    below the horizon to above it has its midpoint anywhere along it.  Only the part of
    the arc whose lobe reaches the disk (within the light's radius and SUPPORT_K spreads,
    as ``horizon_share``'s band) counts, so the lobe is taken at that part's middle, with
    the part's length added along the arc as a box's variance, length^2 / 12.  On a
    long arc that is the disk's chord swept; on a short one the lobe at the arc's middle
    (the midpoint's share, as 0.12.4 took it).

    Measured in numpy against seeded references of 64^2 x 8 samples a lit pixel (two
    seeds averaged; docs/accuracy.md, "Lights at the horizon"): the calm sea under a
    sun 0.53 degrees wide, 0.2 degrees up (320x180), its frame's light 0.959 -> 0.987 of
    the reference's, relative L2 0.062 -> 0.045; 0.1 degrees up 0.954 -> 0.983, 0.074 ->
    0.058.  Gauss-Legendre over the part (2, 3, 4 nodes, each a share) gave 0.990, 0.986,
    0.988 at 0.2 degrees and 0.995, 0.982, 0.989 at 0.1, at that many times the cost.
    It is an approximation: over ``tests/core/test_horizon.py``'s swept lobes it is off
    the share summed along the whole arc by 0.058 on average and 0.18 at most (the
    midpoint's share by 0.102 and 0.45)."""
    spread = np.sqrt(np.maximum(np.trace(cov, axis1=-2, axis2=-1), 0.0))
    reach = np.sqrt(np.maximum((alpha + SUPPORT_K * spread) ** 2 - h * h, 0.0))
    lo = np.clip(-u0 - reach, 0.0, theta_q)
    hi = np.clip(-u0 + reach, 0.0, theta_q)
    q = arc.rotate_about(q_a, axis_q, 0.5 * (lo + hi))
    swept = np.array(cov, copy=True)
    swept[..., 0, 0] = swept[..., 0, 0] + (hi - lo) ** 2 / 12.0
    return visible_share(q, light_dir, alpha, (swept, np.cross(axis_q, q), axis_q))


def exact_coverage(r0, axis, theta, light, alpha, horizon):
    """The exact arc's time in the light: all of it (``arc.arc_fraction``), or with
    ``horizon`` only its part above the horizon (``arc.visible_arc_fraction``)."""
    return (arc.visible_arc_fraction if horizon else arc.arc_fraction)(r0, axis, theta, light,
                                                                       alpha)


def segment_coverage(r_a, r_b, cone_a, cone_b, moves, slope_cov, jac_a, jac_b, settings, table,
                     view=None, spread=0.0, centres=None, horizon=False):
    """Time fraction in the light over one segment and the RDF variance, per pixel, and
    how much the early-out skipped there (``SKIPPED_*``, what the GLSL leaves out).  The
    exact arc runs from r_a to r_b; the lobe from ``centres`` (q_a, q_b, their Jacobians:
    ``lobe_centre``; None: the reflections and ``jac_a``, ``jac_b``).  ``cone_a``,
    ``cone_b`` are the light's (direction, angular radius) at the two ends
    (``light_cone``; one cone where the light stays put: ``moves`` False, Light.moves),
    ``view`` the view's spread over the pixel (``rdf.view_spread``) and ``spread`` its
    trace, as shade_cell computed them once for every segment (the GLSL's ShutterEnd).
    With ``horizon`` (``Light.crosses_horizon``) only the light above the horizon counts:
    the exact arc's part above it (``arc.visible_arc_fraction``), and the blurred
    coverage times the swept lobe's share (``swept_share``)."""
    (l_a, alpha_a), (l_b, alpha_b) = cone_a, cone_b
    q_a, q_b, k_a, k_b = (r_a, r_b, jac_a, jac_b) if centres is None else centres
    if moves:
        r_b = arc.relative_to_light(r_b, l_a, l_b)
        q_b = arc.relative_to_light(q_b, l_a, l_b)
    alpha = 0.5 * (alpha_a + alpha_b)
    axis, theta = arc.arc_from_endpoints(r_a, r_b)
    far = np.zeros(np.shape(theta), bool)  # the lobe out of reach: skipped, no variance
    if slope_cov is None:
        if settings.early_out:
            far = unreachable(r_a, r_b, theta, l_a, alpha, 0.0)
        exact = exact_coverage(r_a, axis, theta, l_a, alpha, horizon)
        skipped = np.where(far, SKIPPED_LOBE, SKIPPED_NONE).astype(np.int8)
        return np.where(far, 0.0, exact), np.zeros_like(exact), skipped
    axis_q, theta_q = arc.arc_from_endpoints(q_a, q_b)
    if settings.early_out:  # out of the exact arc's reach and of the lobe's
        trace = np.maximum(lobe_trace(k_a, slope_cov), lobe_trace(k_b, slope_cov)) + spread
        far = (unreachable(r_a, r_b, theta, l_a, alpha, 0.0)
               & unreachable(q_a, q_b, theta_q, l_a, alpha, trace))
    exact = exact_coverage(r_a, axis, theta, l_a, alpha, horizon)
    h, u0, u1 = arc.arc_coordinates(q_a, axis_q, theta_q, l_a)
    foot = arc.arc_foot(q_a, axis_q, l_a)
    e_along = np.cross(axis_q, foot)
    cov = 0.5 * (rdf.rdf_covariance(k_a, slope_cov, e_along, axis_q)
                 + rdf.rdf_covariance(k_b, slope_cov, e_along, axis_q))
    if view is not None:  # the reflection's own spread over the pixel
        cov = cov + rdf.view_covariance(*view, e_along, axis_q)
    variance = rdf.circular_variance(cov)
    share = swept_share(q_a, axis_q, theta_q, h, u0, l_a, alpha, cov) if horizon else 1.0
    p0, p1 = arc.equidistant_ends(h, u0, u1)  # the table's plane: true distances at the ends
    if settings.use_elliptical:
        s2, a_used, p0, p1 = rdf.elliptical_rescale(cov, alpha, p0, p1)
    else:
        s2, a_used = variance, alpha
    h, u0, u1 = rdf.segment_coordinates(p0, p1)
    blurred = line_integral(table.values, h, u0, u1, s2, a_used)
    # where faint, the GLSL skips the lookup
    dim = faint(h, u0, u1, s2, a_used) if settings.early_out else np.zeros_like(far)
    blurred = np.where(dim, 0.0, blurred)
    blur = np.sqrt(s2) / np.maximum(a_used, 1e-12)
    # Below two s cells of blur the table's hard-disk level would smear the
    # rim over an h cell; fade into the exact arc integral instead.
    weight = np.clip(blur / BLEND_SIGMA, 0.0, 1.0)
    has_band = (np.trace(slope_cov, axis1=-2, axis2=-1) + spread) > COVARIANCE_EPS
    weight = np.where(has_band, weight, 0.0)
    coverage = exact + weight * (share * blurred - exact)
    variance = np.where(has_band, variance, 0.0)
    # as the GLSL, which skips the lobe where it is out of reach and reports no variance
    coverage = np.where(far, 0.0, coverage)
    variance = np.where(far, 0.0, variance)
    skipped = np.where(far, SKIPPED_LOBE, np.where(dim, SKIPPED_LOOKUP, SKIPPED_NONE))
    return coverage, variance, skipped.astype(np.int8)


@dataclass(frozen=True)
class Shot:
    """What every pixel of a frame shares: the sea (in the loop's order), the light over
    the shutter interval [t0, t1], the method's settings and its table, the time point
    sampling uses (None: t1), the local origin the phases are folded at, and the camera at
    the shutter's start where the view moves in the shutter (a camera's pan, the ocean's
    own motion: the view in its local frame), the frame's camera being the end's."""

    waves: Waves
    light: Light
    t0: float
    t1: float
    settings: Settings
    table: object
    frame_time: float | None = None
    origin: tuple = (0.0, 0.0)
    start: Camera | None = None  # the camera at the shutter's start, when the view moves


class Lobe(NamedTuple):
    """What the rest of a pixel's shading reuses of its lobe (``shade_cell``; the GLSL's
    ``struct Lobe``): per shutter end the mean reflection, the mirror's Jacobian, the
    light's cone (``light_cone``'s direction and radius) and the lobe's total variance
    with the view's (``traces``: ``lobe_trace`` + ``rdf.view_trace``, where the lobe
    centres itself and the cells see a sharp lobe), and per pixel the slope covariance,
    the ends' shutter fractions, the view direction and the view's spread
    (``rdf.view_spread``'s g_x, g_y).  Without a covariance (no band split) the
    Jacobians and traces are empty and ``slope_cov`` is None; without the view's spread
    ``view`` is None."""

    reflections: list
    jacobians: list
    slope_cov: np.ndarray | None
    fractions: np.ndarray
    incident: np.ndarray
    view: tuple | None
    cones: list
    traces: list


def shade_cell(shot: Shot, rays):
    """Coverage and RDF variance for flattened rays (P, 3) that each stand for a pixel or
    a cell of one (their footprints dpdx, dpdy), what the early-out skipped
    (``skipped``: ``SKIPPED_*``) and, under ``"lobe"``, what the rest reuses (``Lobe``).
    With ``settings.cull`` the waves come in increasing wavenumber and each pixel's
    fully aliasing ones (``rdf.cut_wavenumber`` on) count as one precomputed suffix
    covariance (``rdf.aliasing_suffix``), as the GLSL's loop stops there; the wholly
    point-sampled ones (up to ``rdf.sharp_wavenumber``) take weight 1 without their
    screen frequency, as the GLSL's first loop does."""
    waves, light, settings, table = shot.waves, shot.light, shot.settings, shot.table
    origin = shot.origin
    n_pix = rays.hit.shape[0]
    coverage = np.zeros(n_pix)
    variance = np.zeros(n_pix)
    times, fractions = sample_times(shot.t0, shot.t1, settings, shot.frame_time)
    t_ref = float(times[-1])
    k, omega, amp = waves.k, waves.omega, waves.amplitude
    phase0 = fold_phases(waves, origin, t_ref)
    local = rays.hit[:, :2] - np.asarray(origin, np.float64)
    incident = normalize(rays.direction)
    if settings.classify and len(waves):
        freq = rdf.screen_frequency(k, rays.dpdx, rays.dpdy)
        weight = rdf.nyquist_weight(freq, settings.nyquist_lo, settings.nyquist_hi)
        if settings.cull:
            cut = np.searchsorted(waves.wavenumber, rdf.cut_wavenumber(
                rays.dpdx, rays.dpdy, settings.nyquist_hi))          # first culled wave
            live = np.arange(len(waves))[None, :] < cut[:, None]
            weight = np.where(live, weight, 0.0)  # exactly what it is beyond the cut
            sharp = waves.wavenumber[None, :] <= rdf.sharp_wavenumber(
                rays.dpdx, rays.dpdy, settings.nyquist_lo)[:, None]
            weight = np.where(sharp, 1.0, weight)  # and below the sharp edge
            suffix = rdf.aliasing_suffix(k, amp)[cut]
            slope_cov = (rdf.aliasing_covariance(k, amp, np.where(live, weight, 1.0))
                         + rdf.sym2(suffix[:, 0], suffix[:, 1], suffix[:, 2]))
        else:
            slope_cov = rdf.aliasing_covariance(k, amp, weight)
    elif settings.classify:  # no waves: nothing aliases, but the view still spreads
        weight = np.ones((n_pix, 0))
        slope_cov = np.zeros((n_pix, 2, 2))
    else:
        weight = np.ones((n_pix, len(waves)))
        slope_cov = None
    reflections, jacobians, ray_dirs, mean_slopes = [], [], [], []
    spatial = local @ k.T if len(waves) else np.zeros((n_pix, 0))
    moves = rays.start_hit is not None
    if moves:  # the view moves: the pixel's ray at shutter fraction f, between its ends
        local_a = rays.start_hit[:, :2] - np.asarray(origin, np.float64)
        incident_a = normalize(rays.start_direction)
    for t, f in zip(times, fractions, strict=True):
        ray_dir, at = incident, spatial
        if moves and f < 1.0:
            ray_dir = normalize(incident_a + f * (incident - incident_a))
            at = ((local_a + f * (local - local_a)) @ k.T if len(waves)
                  else np.zeros((n_pix, 0)))
        phase = at - omega * (t - t_ref) + phase0
        slopes = (weight * amp * np.cos(phase)) @ k if len(waves) else np.zeros((n_pix, 2))
        normal = surface_normal(slopes)
        reflections.append(reflect_dir(ray_dir, normal))
        ray_dirs.append(ray_dir)
        mean_slopes.append(slopes)
        if slope_cov is not None:
            jacobians.append(rdf.rdf_jacobian(ray_dir, slopes))
    if settings.use_footprint and len(waves):
        slope_cov = slope_cov + rdf.footprint_covariance(
            k, amp, weight, np.sin(phase), rays.dpdx, rays.dpdy)
    if len(times) == 1:
        reflections.append(reflections[0])
        jacobians = jacobians + jacobians
        ray_dirs, mean_slopes = ray_dirs + ray_dirs, mean_slopes + mean_slopes
        fractions = np.array([fractions[0], fractions[0]])
    hidden = settings.hidden_light and light.below_horizon  # coverage and variance stay 0
    horizon = settings.horizon and light.crosses_horizon  # only the light above it counts
    skipped = np.full(n_pix, SKIPPED_LOBE, np.int8)
    view = None
    if settings.view_spread and slope_cov is not None:
        distance = np.linalg.norm(rays.hit - rays.origin, axis=-1, keepdims=True)
        view = rdf.view_spread(incident, normal, rays.dpdx, rays.dpdy,
                               np.where(distance > 0, distance, 1.0))
    spread = 0.0 if view is None else rdf.view_trace(*view)
    traces = [lobe_trace(jac, slope_cov) + spread for jac in jacobians]
    # the light's cone at each end: one where it stays put (Light.moves), as the GLSL
    cones = ([light_cone(light, rays.hit, f) for f in fractions] if light.moves
             else [light_cone(light, rays.hit, fractions[0])] * len(fractions))
    centres = None
    if settings.use_lobe_centre and slope_cov is not None and not hidden:
        centres = [lobe_centre(d, s, r, jac, *cone, slope_cov, view)
                   for d, s, r, jac, cone in zip(ray_dirs, mean_slopes, reflections,
                                                 jacobians, cones, strict=True)]
    reported = np.zeros(n_pix)
    for j in range(0 if hidden else len(reflections) - 1):
        cov_j, var_j, skip_j = segment_coverage(
            reflections[j], reflections[j + 1], cones[j], cones[j + 1], light.moves,
            slope_cov, jacobians[j] if jacobians else None,
            jacobians[j + 1] if jacobians else None, settings, table, view, spread,
            None if centres is None else (centres[j][0], centres[j + 1][0], centres[j][1],
                                          centres[j + 1][1]), horizon)
        coverage += cov_j
        variance += var_j
        reported += var_j > 0.0
        skipped = np.minimum(skipped, skip_j)  # left out only where every segment left it
    segments = len(reflections) - 1
    coverage /= segments
    # the mean over the segments whose lobe was evaluated (the early-out reports none)
    variance /= np.maximum(reported, 1)
    valid = rays.valid
    return {"coverage": np.where(valid, np.clip(coverage, 0.0, 1.0), 0.0),
            "variance": np.where(valid, variance, 0.0),
            "skipped": np.where(valid, skipped, SKIPPED_LOBE),  # off the sea: no shading
            "lobe": Lobe(reflections, jacobians, slope_cov, fractions, incident, view, cones,
                         traces)}


def refine_weight(coverage):
    """How far a pixel's coverage is replaced by its cells' mean: 0 up to ``REFINE_FROM``,
    1 from ``REFINE_FULL`` on, linear between (no hard switch: the image and the twins
    stay continuous).

    Low, because the choice is biased: a pixel is cut where the whole pixel's estimate
    is bright, so pixels that estimate too dark are the ones left uncut.  Those are
    mostly pixels whose centre misses the light while a part of them, a cell, catches it
    (the Gaussian's tail stands for a swing that is no Gaussian).  Measured on each
    scene's first frame at 320x180 against the bench's references, 16 x 4 cells, light
    short of the reference's and rel L2: cut from 1e-4 (wholly from 1e-3), the grazing
    sun 3.2 % and 0.290, the open sea 4.1 % and 0.275, the moving light 0.7 % and 0.052
    (the open sea's pixels under 1e-4 held 2.1 % of its light, Glint gave them 0.4 %);
    cut from 1e-5, 2.7 % and 0.238, 3.7 % and 0.261, 0.6 % and 0.044, at 1.0 to 1.2
    times numpy's time; the calm sea and the dusk unchanged, the calm lake 0.012 to
    0.011.  From 1e-6 a little more (1.5 % and 0.230, 3.3 % and 0.259, 0.5 % and
    0.041), but there the whole pixel's float32 coverage is as uncertain as the
    threshold: the GLSL stress grid's worst pixel went from 0.025 to 0.055 off numpy
    (breaking waves, a sun half the sky wide).  The rest is in pixels the early-out
    leaves at 0: cutting every pixel that the cells could reach took the open sea to
    2.1 % short, at 4 to 8 times the cost (half the frame's sea is within reach of its
    waves' swing)."""
    return np.clip((coverage - REFINE_FROM) / (REFINE_FULL - REFINE_FROM), 0.0, 1.0)


def angle_between(u, v):
    """The angle between directions ``u`` and ``v`` (..., 3), of any length: atan2 of the
    sine and the cosine, exact near 0 where acos is not."""
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, -1))


def rim_weight(shot: Shot, lobe: Lobe):
    """How far a pixel whose lobe is sharp against the light, and could reach the light's
    disk over the shutter, is cut into cells whatever its coverage says (the most of it
    and ``refine_weight``).

    A sharp lobe is mostly the view's own spread over the pixel: the image of the pixel's
    square under the mirror map's linear part M, a parallelogram, not the Gaussian of its
    variance.  Its variance is tr(M M^T) / 12 = ``trace``, and its farthest corner
    |M (+-1/2, +-1/2)| is up to sqrt(6 trace) from its centre (when M's columns are
    parallel), where the Gaussian's tail says dark: the calm lake's frame 0 held a third
    of its squared error in one rim pixel, coverage 7e-6 against the reference's 0.0135.
    The waves' own swing over the pixel reaches a little farther: that pixel's ends were
    2.8 and 4.0 standard deviations (sqrt trace) beyond the disk.  So the reach is
    ``RIM_REACH`` = 3 of them: at 320x180 against the bench's references, the lake's
    frames 0 to 3 at sqrt 6 were 0.0024, 0.0016, 0.0032, 0.0030 (as without the test), at
    3 0.0020, 0.0016, 0.0017, 0.0019, at 4 the same; the moving light's frame 0 0.0375 ->
    0.0189 at either (its light 0.996 -> 0.999: its sharp lobes' pixels the light's disk
    sweeps over while their mean reflection passes beside it).  Cells on 66, 314 and 12
    more pixels (the lake, the moving light, the calm sea; 17, 266, 8 at sqrt 6 and 208,
    410, 29 at 4), none on the others.

    The test: along the reflection's path relative to the light, of length at most
    theta = the reflection's turn plus the light's (the ends taken as joined by arcs), a
    point is no nearer the light than (d_a + d_b - theta) / 2 (the triangle inequality;
    d the ends' distances less ``alpha`` and the reach), so a pixel with d_a + d_b >=
    theta never reaches it.  The weight is 1 for a lobe as narrow as half of
    ``rdf.SHARP_LOBE`` light radii and falls to 0 at it, so that a lobe widening over the
    frames fades out of the test."""
    if (lobe.slope_cov is None or not shot.settings.rim
            or (shot.settings.hidden_light and shot.light.below_horizon)):
        return np.zeros(len(lobe.incident))
    r_a, r_b, t_a, t_b = lobe.reflections[0], lobe.reflections[-1], lobe.traces[0], lobe.traces[-1]
    (l_a, alpha_a), (l_b, alpha_b) = lobe.cones[0], lobe.cones[-1]
    gaps = (angle_between(r_a, l_a) - alpha_a - RIM_REACH * np.sqrt(t_a)
            + angle_between(r_b, l_b) - alpha_b - RIM_REACH * np.sqrt(t_b))
    reached = gaps < angle_between(r_a, r_b) + angle_between(l_a, l_b)
    edge = rdf.SHARP_LOBE * alpha_b  # 0: no lobe is sharp
    narrow = np.clip(2.0 * (edge - np.sqrt(t_b)) / np.maximum(edge, 1e-12), 0.0, 1.0)
    return np.where(reached, narrow, 0.0)


def coarse_runs(along, run):
    """(first cell, cells) of each run of ``run`` cells along a pixel cut into ``along``,
    the last one shorter where ``run`` does not divide it; one run of all of them where
    ``run`` is 0 or ``along`` is at most ``run`` (a run would be the whole pixel)."""
    if run <= 0 or along <= run:
        return [(0, along)]
    return [(first, min(run, along - first)) for first in range(0, along, run)]


def _cell_coverage(shot, camera, pixels, dpdx, dpdy, axis, across, which, at_along,
                   cells_along, at_across, cells_across):
    """The coverage of the pixels ``which``'s cell of ``cells_along`` x ``cells_across``
    (in pixels along ``axis`` and ``across``) at those indices (``rdf.cell_offset``):
    shaded as a pixel of its own through its centre, the pixels' footprints squeezed
    (``rdf.cell_footprint``)."""
    e, p = axis[which], across[which]
    shift = (rdf.cell_offset(at_along, cells_along) * e
             + rdf.cell_offset(at_across, cells_across) * p)
    x, y = pixels[which, 0] + shift[:, 0], pixels[which, 1] + shift[:, 1]
    footprint = rdf.cell_footprint(*rdf.cell_footprint(dpdx[which], dpdy[which], e,
                                                       cells_along), p, cells_across)
    rays = with_start(pixel_ray(camera, x, y, *footprint), shot.start, x, y)
    return shade_cell(shot, rays)["coverage"]


def refine_cells(shot: Shot, rays, pixels, camera, coverage, lobe):
    """The pixels' coverage with the lit ones cut into a grid of cells: n along the
    footprint's long axis (``rdf.refine_axis``) and m across it, as many as the pixel's
    error estimate asks for (``rdf.cell_counts``, from the whole pixel's ``lobe``: the
    mirror's Jacobian at the shutter's end, the view's spread and the lobe's variance),
    at most ``settings.refine_cells`` and ``settings.refine_across`` (where the lobe is
    sharp against the light, a quarter of the former across).  Each cell is shaded as a
    pixel of its own through its centre, with the pixel's footprint squeezed n times
    along and m times across (``rdf.cell_footprint``).  A cell's own footprint differs
    from it only by the perspective across a pixel, so the pixel's is taken: the GLSL
    twin then unprojects 2 points a cell, not 6.

    Beyond the paper.  The aliasing band's Gaussian is exact only for many waves; a few
    waves near the Nyquist limit (a pixel holding part of one period) are where it fails.
    A cell is n times narrower along the axis, so those waves move back into its
    point-sampled band, and what the cell still spans of them is a smaller Gaussian.
    Only pixels the whole pixel's lobe lights (``refine_weight`` > 0), or whose sharp
    lobe's box reaches the light (``rim_weight``), are cut.  What the
    cells take off the error, per scene: docs/benchmark/report.md (the ablation)."""
    # a pixel off the sea has coverage 0 and no lobe to reach with
    weight = np.maximum(refine_weight(coverage), np.where(rays.valid, rim_weight(shot, lobe),
                                                          0.0))
    lit = np.nonzero(weight > 0.0)[0]
    if not len(lit):
        return coverage
    view, jacobian = lobe.view, lobe.jacobians[-1][lit]
    dpdx, dpdy = rays.dpdx[lit], rays.dpdy[lit]
    axis = rdf.refine_axis(dpdx, dpdy)
    across = np.stack([-axis[:, 1], axis[:, 0]], -1)
    zero = np.zeros((len(lit), 3))
    g_x, g_y = (zero, zero) if view is None else (view[0][lit], view[1][lit])
    alpha = lobe.cones[-1][1][lit]
    n, m = rdf.cell_counts(shot.waves.k, shot.waves.amplitude, jacobian, dpdx, dpdy, g_x, g_y,
                           axis, alpha, shot.settings.refine_cells,
                           shot.settings.refine_across, lobe.traces[-1][lit],
                           wide=shot.settings.wide)
    cell_shot = replace(shot, settings=replace(shot.settings, refine=1))
    run = COARSE if shot.settings.coarse else 0
    mean = np.zeros(len(lit))
    for along, over in sorted(set(zip(n.tolist(), m.tolist(), strict=True))):
        group = np.nonzero((n == along) & (m == over))[0]
        e, p = axis[group], across[group]
        cell = (cell_shot, camera, pixels[lit[group]], dpdx[group], dpdy[group], e, p)
        everyone = np.arange(len(group))
        total = np.zeros(len(group))
        for first, width in coarse_runs(along, run):
            fine = np.zeros(len(group))
            if width < along:  # the run as one cell, all across: its cells only where lit
                rough = width * over * _cell_coverage(*cell, everyone, first / width,
                                                      along / width, 0, 1)
                blend = refine_weight(rough / (width * over))  # as the pixel's own
            else:
                rough, blend = np.zeros(len(group)), np.ones(len(group))
            seen = np.nonzero(blend > 0.0)[0]
            if len(seen):
                for j in range(over):
                    for i in range(first, first + width):
                        fine[seen] += _cell_coverage(*cell, seen, i, along, j, over)
            total += rough + blend * (fine - rough)
        mean[group] = total / (along * over)
    out = coverage.copy()
    out[lit] += weight[lit] * (mean - coverage[lit])
    return out


def shade_points(shot: Shot, rays, env=None, water_color=(0.0, 0.0, 0.0), camera=None,
                 pixels=None):
    """Coverage, RDF variance and Fresnel factor for flattened pixel rays (P, 3) through
    ``pixels`` (P, 2) of ``camera`` (``shade_cell``, then ``refine_cells`` where
    ``settings.refine_cells`` > 1), what the early-out skipped (``skipped``), and with a
    prefiltered World ``env`` the environment's and the water body's radiance (P, 3),
    both from the whole pixel's lobe."""
    settings, light = shot.settings, shot.light
    out = shade_cell(shot, rays)
    lobe = out.pop("lobe")
    reflections, jacobians, slope_cov, incident = (lobe.reflections, lobe.jacobians,
                                                   lobe.slope_cov, lobe.incident)
    valid = rays.valid
    l_dir, l_alpha = lobe.cones[-1]
    # the glint's Fresnel factor, once a pixel (its cells share it): the facet's that
    # mirrors the view into the light's centre at the shutter's end (optics), not the
    # mean surface's, which mirrors it elsewhere wherever the lobe is wide
    fres = reflection_fresnel(incident, l_dir) if settings.fresnel else np.ones(len(l_alpha))
    out["fresnel"] = np.where(valid, fres, 0.0)
    if settings.refine_cells > 1:
        if camera is None or pixels is None:
            raise ValueError("refinement needs the camera and the pixels' positions")
        # only lit pixels change, and a lit pixel is a valid one
        out["coverage"] = refine_cells(shot, rays, pixels, camera, out["coverage"], lobe)
    if env is not None:
        # the World along the whole shutter's one arc, from its first reflection to its
        # last: the prefiltered sky changes too slowly for the split's bend to show
        # (the split is for the light's sharp rim)
        ends = [None, None] if slope_cov is None else [
            (lambda e1, e2, jac=jac: rdf.rdf_covariance(jac, slope_cov, e1, e2))
            for jac in (jacobians[0], jacobians[-1])]
        sky = environment.environment_segment(env, reflections[0], reflections[-1], *ends,
                                              not settings.use_elliptical,
                                              incident if settings.fresnel else None)
        # the body shows through the mean surface's facet: 1 minus its Fresnel factor
        surface = (reflection_fresnel(incident, reflections[-1]) if settings.fresnel
                   else np.ones(len(l_alpha)))
        water = environment.water_radiance(env, water_color, surface, l_dir, l_alpha,
                                           light.radiance)
        out["env"] = np.where(valid[:, None], sky, 0.0)
        out["water"] = np.where(valid[:, None], water, 0.0)
    return out


def render(waves: Waves, camera: Camera, light: Light, t0: float, t1: float,
           settings: Settings = Settings(), frame_time=None, extent=None, chunk=8192,
           env=None, water_color=(0.0, 0.0, 0.0), camera_start: Camera | None = None):
    """Render the passes of a frame: a dict of (height, width[, 3]) float arrays.

    ``t0``, ``t1`` is the shutter interval in seconds; ``frame_time`` is the
    time point sampling uses (default ``t1``: Blender's shutter position END).
    ``extent`` (x0, y0, x1, y1) limits the sea to a rectangle of the plane.
    With ``env`` (a ``core.environment.EnvMap``) the passes include ``env``,
    ``water`` (the body of albedo ``water_color``) and ``combined``.  ``skipped``
    (int8, ``SKIPPED_*``) tells what the early-out left out at each pixel.
    ``camera_start`` is the camera at the shutter's start where the view moves within it
    (``camera`` is the end's): each pixel's reflection arc runs between its two rays.
    """
    settings.validate()
    waves.validate()
    light.validate()
    if not t1 >= t0:
        raise ValueError(f"shutter interval is reversed: t0={t0!r} > t1={t1!r}")
    table = load_table(settings.table_shape)
    px, py = pixel_centres(camera)
    frame = ray_frame(camera, px, py)
    rays = pixel_rays_of(frame)
    # the ocean's share of each pixel: its edges, the horizon and the extent's sides
    ocean, shift = ocean_coverage(*frame, extent)
    inside = rays.valid & in_extent(rays.hit, extent)
    edge = (ocean > 0.0) & ~inside  # covered in part, its centre outside: shaded nearer in
    if edge.any():
        moved = pixel_rays(camera, px[edge] + shift[edge][:, 0], py[edge] + shift[edge][:, 1])
        for name in ("origin", "direction", "hit", "dpdx", "dpdy"):
            getattr(rays, name)[edge] = getattr(moved, name)
        inside[edge] = moved.valid & in_extent(moved.hit, extent)
        px, py = px.copy(), py.copy()
        px[edge] += shift[edge][:, 0]
        py[edge] += shift[edge][:, 1]
    valid = inside & (ocean > 0.0)
    ocean = np.where(valid, ocean, 0.0)
    rays = with_start(rays, camera_start, px, py)
    shape = rays.hit.shape[:2]
    flat = {name: getattr(rays, name).reshape(-1, 3)
            for name in ("origin", "direction", "hit", "dpdx", "dpdy")
            + (("start_hit", "start_direction") if camera_start is not None else ())}
    pixels = np.stack([px.reshape(-1), py.reshape(-1)], -1)
    rays.valid = valid
    valid = valid.reshape(-1)
    origin = tuple(camera.position[:2])
    if settings.cull:  # the loop's order: increasing wavenumber (ties keep their order)
        waves = waves.subset(np.argsort(waves.wavenumber, kind="stable"))
    names = ("coverage", "variance", "fresnel", "skipped") + (
        ("env", "water") if env is not None else ())
    out = {name: np.zeros((valid.shape[0], 3) if name in ("env", "water") else valid.shape[0],
                          np.int8 if name == "skipped" else np.float64) for name in names}
    shot = Shot(waves, light, t0, t1, settings, table, frame_time, origin, camera_start)
    for lo in range(0, valid.shape[0], chunk):
        part = slice(lo, lo + chunk)
        sub = type(rays)(**{n: v[part] for n, v in flat.items()}, valid=valid[part])
        shaded = shade_points(shot, sub, env, water_color, camera, pixels[part])
        for name in names:
            out[name][part] = shaded[name]
    result = {name: value.reshape(shape + value.shape[1:]) for name, value in out.items()}
    # premultiplied by the ocean's share of the pixel, which is the alpha
    result["coverage"] = result["coverage"] * ocean
    for name in ("env", "water"):
        if name in result:
            result[name] = result[name] * ocean[..., None]
    result["alpha"] = ocean
    result["glint"] = (result["coverage"] * result["fresnel"])[..., None] * np.asarray(
        light.radiance, np.float64)
    if env is not None:
        result["combined"] = result["glint"] + result["env"] + result["water"]
    return result
