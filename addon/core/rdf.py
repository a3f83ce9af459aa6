"""Per-pixel band split and the aliasing band's reflection distribution (sections 3.1, 3.3).

Classification.  A wave whose phase changes by k . dP per pixel step aliases
once it has more than half a cycle per pixel.  Its screen frequency is taken
along the pixel grid's worst direction, ``c = |(k . dP/dx, k . dP/dy)| / 2 pi``
cycles per pixel.  The non-aliasing weight ``w = 1 - smoothstep(lo, hi, c)``
fades a wave out of the point-sampled band before the Nyquist limit (paper:
"a smooth amplitude transition starting before the Nyquist limit"): from 0.2
cycles per pixel, gone at 0.5.  Measured on the core's scenes, a fade that
ends past Nyquist (0.3 to 0.6) is 2-4 % lower in L2 on two scenes of three but
leaves a visible moire of partly point-sampled waves; one that ends at 0.4
costs the calm scene 8 %.

Conservation.  A wave of amplitude a has slope covariance a^2 k k^T / 2 over
its period.  The point-sampled band keeps amplitude w a; the aliasing band's
covariance gets the rest, (1 - w^2) a^2 k k^T / 2, so the pixel's total slope
variance is the same for every w.

Footprint variance (beyond the paper).  The non-aliasing slopes also change
across the pixel: to first order by H dP, H the Hessian of the point-sampled
height.  Over a box pixel, dP = J u with u uniform in [-1/2, 1/2]^2, which adds
H J J^T H^T / 12 to the slope covariance.

RDF.  Reflection r = v - 2 (v . n) n of the normal n(s) of slopes s.  Its
Jacobian dr/ds maps the slope Gaussian into the tangent plane of the sphere of
directions (the EWA splatting idea): Sigma_r = M Sigma_s M^T.
"""

from __future__ import annotations

import numpy as np

NYQUIST_LO = 0.2   # cycles per pixel where a wave starts leaving the point-sampled band
NYQUIST_HI = 0.5   # cycles per pixel where it has left it
ROUND = 1e-3  # relative spread of J^T J's eigenvalues below which a footprint is round
# the reflection's sweep across one cell, in light radii, that ``cell_counts`` cuts down to.
# Measured at 320x180 with up to 32 x 4 cells, frame 0: from 1/8 to 1/16 the calm lake's
# error went from 0.0114 to 0.0052 (its big moon's rim: within a cell the Gaussians
# stand for a box's sweep, and the rim shows the difference) at 3.0 times its cells; the
# calm sea's 0.0164 at 1.4 times its cells, the dusk's, the moving light's and the
# grazing sun's unchanged (their lit pixels ask for the most cells either way)
REFINE_SWEEP = 0.0625
# a lit pixel whose whole lobe (the waves' Gaussian and the view's spread, its standard
# deviation sqrt(trace)) is narrower than SHARP_LOBE light radii sees the light's rim as
# an edge: within a cell the Gaussian stands for the cell's box, and rounds off the
# share of it beyond the edge by up to 0.04 of the cell (at the box's end, Phi(-sqrt(3))),
# which no sweep against the radius measures.  There ``cell_counts`` asks for at least
# the most cells along over SHARP_SHARES[0] and over SHARP_SHARES[1] across.  Measured on
# the calm lake at 320x180 (its lobe 0.14 to 0.56 radii, its moon's rim the error), 8
# frames against the bench's references: relative L2 0.0056 -> 0.0027 (frame 0: 0.0049
# -> 0.0024) at 2.8 times its cells; a floor of 16 x 16 gave 0.0023, of 8 across alone
# 0.0029, of 6 across alone 0.0036.
# The other scenes' lobes are wider (tenth percentile 1.2 radii): the calm sea's cells
# 1 % more, the moving light's 3 %, errors the same to 4 digits.
SHARP_LOBE = 1.0
SHARP_SHARES = (2.0, 4.0)
# a lit pixel whose reflection would still sweep more than WIDE_SWEEP light radii across
# each of the most cells across it may have as many more as bring it to WIDE_SWEEP, up
# to twice as many (``cell_counts``; a cap that grows a cell at a time, so that float32
# and float64 part by a cell at most): a busy sea's pixels, whose short waves' phase
# turns across the footprint as well as along it.
# Measured in the numpy core at 320x180 against the bench's references (the open sea's
# frames 0 to 3, the others' 0 to 2): the open sea's relative L2 0.1575 -> 0.1153 and its
# flicker ratio 0.799 -> 0.902 (over-smoothed in time: the sub-pixel glints' motion is
# what the cells across resolve), the grazing sun's 0.1186 -> 0.1066 (every lit pixel of
# both given more), the dusk's 0.0605 -> 0.0603 (15 % of its lit pixels, 9 % more cells);
# the calm sea, the moving light and the lake keep the very same cells (none past it, or
# the sharp floor's 8 across already).  The draw at 320x180 on llvmpipe took 1.9 and 1.6
# times as long (open sea, grazing).  At the same count the cells along stay the better
# buy (16 x 8: the open sea's 0.1844 against 32 x 4's 0.1575): only where the sweep stays
# wide are they added.
# 0.12.1: 4 radii, not 2.  Swept in the GLSL at 320x180 over the bench's 8 frames (error,
# flicker; the lit pixels' cells on frame 0): the open sea is the same at 2, 3 and 4
# (0.1162, 0.897; 640,576 cells at 4 against 644,864) and worse at 8 (0.128, 0.859);
# the grazing sun 0.107, 0.110, 0.112, 0.117 (cells 394,368, 352,736, 310,784, and
# 200,320 with none added, error 0.119); the dusk's error and cells at 4 are those of
# none added (0.0674, 210,176; at 2: 0.0672, 229,344).  The two radii bought the dusk
# 0.0002 at 9 % more cells, and the grazing sun its last 0.005 at a quarter more.
WIDE_SWEEP = 4.0
# Mesa's llvmpipe, the rasteriser of a farm node without a GPU, stops a fragment's loops
# after LOOP_BUDGET iterations in all (LP_MAX_TGSI_LOOP_ITERATIONS, nested loops counted
# together): a lit pixel's passes (the GLSL's shade_refined) each run the waves up to the
# pixel's cut, so ``passes_within_budget`` bounds its cells by the wave count, in both
# twins and on every device, so that every node renders the same frame.  A pass spends
# at most its waves and PASS_STEPS more steps (the wave loops' exits, the arcs' loops,
# the pass itself); a pixel at most its waves and FIXED_STEPS more besides its passes
# (the whole pixel's counts, the environment's taps, a margin).  Measured on the open sea
# at 96x54, GL light over numpy's with the bake's 32 cells before the bound: 256 waves
# 0.988, 1,024 waves 0.34 (tests/addon/test_llvmpipe_limits.py)
LOOP_BUDGET = 65535
PASS_STEPS, FIXED_STEPS = 16, 64


def smoothstep(lo, hi, x):
    t = np.clip((np.asarray(x) - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def screen_frequency(k, dpdx, dpdy):
    """Cycles per pixel of each wave (..., N) for footprints (..., 3)."""
    fx = dpdx[..., None, 0] * k[:, 0] + dpdx[..., None, 1] * k[:, 1]
    fy = dpdy[..., None, 0] * k[:, 0] + dpdy[..., None, 1] * k[:, 1]
    return np.sqrt(fx * fx + fy * fy) / (2.0 * np.pi)


def nyquist_weight(freq, lo=NYQUIST_LO, hi=NYQUIST_HI):
    """Weight of each wave in the point-sampled (non-aliasing) band."""
    return 1.0 - smoothstep(lo, hi, freq)


def sym2(xx, xy, yy):
    """Stack a symmetric 2x2 as (..., 2, 2)."""
    return np.stack([np.stack([xx, xy], -1), np.stack([xy, yy], -1)], -2)


def aliasing_covariance(k, amplitude, weight):
    """Slope covariance (..., 2, 2) of the aliasing band: sum (1 - w^2) a^2 k k^T / 2."""
    e = 0.5 * (1.0 - weight * weight) * amplitude * amplitude
    return sym2(e @ (k[:, 0] * k[:, 0]), e @ (k[:, 0] * k[:, 1]), e @ (k[:, 1] * k[:, 1]))


def footprint_covariance(k, amplitude, weight, sin_phase, dpdx, dpdy):
    """Slope covariance (..., 2, 2) that the point-sampled band spans across a box pixel."""
    c = -weight * amplitude * sin_phase  # Hessian = sum c k k^T
    hxx, hxy, hyy = c @ (k[:, 0] * k[:, 0]), c @ (k[:, 0] * k[:, 1]), c @ (k[:, 1] * k[:, 1])
    hess = sym2(hxx, hxy, hyy)
    jac = np.stack([dpdx[..., :2], dpdy[..., :2]], axis=-1)  # columns dP/dx, dP/dy
    d = hess @ jac
    return d @ np.swapaxes(d, -1, -2) / 12.0


def rdf_jacobian(incident, slopes):
    """dr/ds, shape (..., 3, 2), of r = reflect(v, n(s)) at slopes s."""
    m = np.concatenate([-slopes, np.ones_like(slopes[..., :1])], axis=-1)
    inv_len = 1.0 / np.linalg.norm(m, axis=-1, keepdims=True)
    n = m * inv_len
    vn = np.sum(incident * n, axis=-1, keepdims=True)
    cols = []
    for j in range(2):
        dm = np.zeros_like(m)
        dm[..., j] = -1.0
        dn = (dm - n * np.sum(n * dm, axis=-1, keepdims=True)) * inv_len
        vdn = np.sum(incident * dn, axis=-1, keepdims=True)
        cols.append(-2.0 * (vdn * n + vn * dn))
    return np.stack(cols, axis=-1)


def rdf_covariance(jacobian, slope_cov, e_along, e_across):
    """Sigma_r (..., 2, 2) in the tangent frame (e_along, e_across) at the light's foot point."""
    basis = np.stack([e_along, e_across], axis=-2)  # (..., 2, 3)
    m = basis @ jacobian                              # (..., 2, 2)
    return m @ slope_cov @ np.swapaxes(m, -1, -2)


def view_spread(incident, normal, dpdx, dpdy, distance):
    """(g_x, g_y): the mirror reflection's change per pixel step in x and y from the view
    ray's own turn across the pixel (beyond the paper, #25: without it a flat mirror's
    pixel reflects one direction, and a light's rim aliases).  The unit incident turns by
    the footprint's part across it over the distance to the hit; the normal is held."""
    out = []
    for dp in (dpdx, dpdy):
        turn = (dp - np.sum(incident * dp, -1, keepdims=True) * incident) / distance
        out.append(turn - 2.0 * np.sum(turn * normal, -1, keepdims=True) * normal)
    return tuple(out)


def view_covariance(g_x, g_y, e_along, e_across):
    """The reflection's spread over a pixel (a box: variance 1/12 a unit step, along each
    step's change ``view_spread``) in the tangent frame (e_along, e_across), as
    ``rdf_covariance`` gives the waves'."""
    basis = np.stack([e_along, e_across], axis=-2)
    cov = 0.0
    for g in (g_x, g_y):
        q = (basis @ g[..., None])[..., 0]
        cov = cov + q[..., :, None] * q[..., None, :] / 12.0
    return cov


def view_trace(g_x, g_y):
    """tr of ``view_covariance``: the spread's total variance, in any frame."""
    return (np.sum(g_x * g_x, -1) + np.sum(g_y * g_y, -1)) / 12.0


def circular_variance(cov):
    """The paper's circular Gaussian: the mean of the two principal variances."""
    return 0.5 * (cov[..., 0, 0] + cov[..., 1, 1])


def principal_axes(cov):
    """(lambda_max, lambda_min, unit major axis (..., 2)) of symmetric 2x2 matrices."""
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    mean = 0.5 * (a + c)
    r = np.sqrt(0.25 * (a - c) ** 2 + b * b)
    lmax, lmin = mean + r, np.maximum(mean - r, 0.0)
    # (lmax - c, b) and (b, lmax - a) both solve (M - lmax) e = 0; take the one whose
    # components cannot both cancel (round matrices: r = 0, any axis, (1, 0))
    wide = a >= c
    e = np.stack([np.where(wide, lmax - c, b), np.where(wide, b, lmax - a)], axis=-1)
    norm = np.linalg.norm(e, axis=-1, keepdims=True)
    round_ = norm[..., 0] <= 0.0
    e = np.where(round_[..., None], np.array([1.0, 0.0]), e / np.where(norm > 0.0, norm, 1.0))
    return lmax, lmin, e


def elliptical_rescale(cov, alpha, p0, p1):
    """Moment-matched reduction of an elliptical lobe to the circular table.

    Compress the plane along the lobe's major axis e by kappa, chosen so that
    the blurred disk's total covariance Sigma + alpha^2 / 4 I becomes isotropic
    (a uniform disk of radius alpha has covariance alpha^2 / 4 I).  Coverage is
    invariant under the change of variables; the disk becomes an ellipse, which
    is replaced by the circle of equal area (radius alpha sqrt(kappa)), and the
    Gaussian by the circular one that keeps the total covariance:
    sigma'^2 = lambda_min + alpha^2 (1 - kappa) / 4.  Exact when the blur is far
    smaller or far larger than the disk; moment-matched in between.

    Returns (sigma2', alpha', q0, q1) with the segment ends q0, q1 mapped.
    """
    lmax, lmin, e = principal_axes(cov)
    disk = 0.25 * alpha * alpha
    kappa = np.sqrt((lmin + disk) / np.maximum(lmax + disk, 1e-300))

    def squeeze(p):
        along = np.sum(p * e, axis=-1, keepdims=True)
        return p - (1.0 - kappa[..., None]) * along * e

    return lmin + disk * (1.0 - kappa), alpha * np.sqrt(kappa), squeeze(p0), squeeze(p1)


def segment_coordinates(q0, q1):
    """(h, u0, u1) of the straight segment q0 -> q1 about the origin, in the table's terms."""
    delta = q1 - q0
    length = np.linalg.norm(delta, axis=-1)
    moving = length > 1e-12
    safe = np.where(moving[..., None], delta / np.where(moving, length, 1.0)[..., None], 0.0)
    direction = np.where(moving[..., None], safe, np.stack(
        [np.ones_like(length), np.zeros_like(length)], -1))
    h = np.abs(direction[..., 0] * q0[..., 1] - direction[..., 1] * q0[..., 0])
    return h, np.sum(q0 * direction, -1), np.sum(q1 * direction, -1)


def aliasing_suffix(k, amplitude):
    """(N + 1, 3): row i is sum_{j >= i} a_j^2 k_j k_j^T / 2 as (xx, xy, yy), row N zero.

    With the waves in increasing wavenumber, a pixel whose cut (``cut_wavenumber``)
    falls at wave i sees waves i.. entirely in the aliasing band (weight 0), so their
    whole covariance is this row: the per-pixel loop stops there (wave culling)."""
    e = 0.5 * amplitude[:, None] ** 2 * np.stack([k[:, 0] ** 2, k[:, 0] * k[:, 1],
                                                  k[:, 1] ** 2], -1)
    return np.concatenate([np.cumsum(e[::-1], axis=0)[::-1], np.zeros((1, 3))], axis=0)


def footprint_stretch(dpdx, dpdy):
    """(s_min, s_max): the singular values of the footprint J = [dP/dx dP/dy] on the plane,
    the least and the most a unit wavevector's screen frequency |J^T k| can be."""
    a, b = dpdx[..., 0], dpdy[..., 0]
    c, d = dpdx[..., 1], dpdy[..., 1]
    s1 = a * a + b * b + c * c + d * d  # sum of squared singular values
    det = np.abs(a * d - b * c)
    root = np.sqrt(np.maximum(s1 * s1 - 4.0 * det * det, 0.0))
    return (np.sqrt(np.maximum(0.5 * (s1 - root), 0.0)), np.sqrt(0.5 * (s1 + root)))


def refine_axis(dpdx, dpdy):
    """The screen direction (unit (..., 2)) the pixel's footprint stretches most along: the
    right singular vector of J = [dP/dx dP/dy] for s_max (J^T J's major axis), along which
    a wave's screen frequency |J^T k| is largest for most wavevectors.  A footprint within
    ``ROUND`` of round (a camera looking straight down) has no such axis, and rounding
    would pick one at random: it takes the screen's y axis.  The axis does not depend on
    the footprint's scale, so the footprint is first scaled to its largest entry: J^T J's
    squares then neither under- nor overflow (a footprint of 1e-81 gave an axis of length
    0.989, one of 1e170 none)."""
    a, b = dpdx[..., 0], dpdy[..., 0]
    c, d = dpdx[..., 1], dpdy[..., 1]
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), np.maximum(np.abs(c), np.abs(d)))
    scale = np.where(scale > 0.0, scale, 1.0)
    a, b, c, d = a / scale, b / scale, c / scale, d / scale
    lmax, lmin, e = principal_axes(sym2(a * a + c * c, a * b + c * d, b * b + d * d))
    round_ = (lmax - lmin <= ROUND * (lmax + lmin))[..., None]
    return np.where(round_, np.array([0.0, 1.0]), e)


def cell_footprint(dpdx, dpdy, axis, cells):
    """The footprint (dP/dx', dP/dy') of one of ``cells`` cells that cut the pixel along
    the screen direction ``axis``: J' = J (I - (1 - 1/cells) axis axis^T), the pixel's box
    squeezed along ``axis``.  The cells, centred at ``cell_offset`` along it, keep the
    pixel's second moments exactly: I/12 - (1 - 1/n^2)/12 e e^T + (n^2 - 1)/(12 n^2) e e^T."""
    squeeze = (1.0 - 1.0 / cells) * (axis[..., 0:1] * dpdx + axis[..., 1:2] * dpdy)
    return dpdx - axis[..., 0:1] * squeeze, dpdy - axis[..., 1:2] * squeeze


def cell_offset(cell, cells):
    """Centre of cell ``cell`` of ``cells`` along the cut axis, in pixels from the pixel's
    centre: the n equal slabs of [-1/2, 1/2]."""
    return (cell + 0.5) / cells - 0.5


def cell_counts(k, amplitude, jac_r, dpdx, dpdy, g_x, g_y, axis, alpha, most_along,
                most_across, trace, sweep=REFINE_SWEEP, wide=True):
    """(n, m): the cells along ``axis`` and across it that a lit pixel is cut into, each
    count the least that brings the reflection's sweep across one cell within ``sweep``
    light radii (``alpha``), and at most ``most_along``, ``most_across``.

    The per-pixel error estimate.  Within a cell the method takes each wave's slope as
    its value at the centre plus a Gaussian (the footprint variance, or the aliasing
    band's): right while the reflection moves by little against the light's radius
    across the cell, and wrong by the shape of a sine's swing or of a box where it moves
    by much.  A wave of amplitude a turns the reflection by up to ``a |J_r k|`` (J_r =
    dr/ds, ``rdf_jacobian``) and, across a step u of the screen, its phase by k . J u (J
    the footprint): the sweep is their product, until the whole swing (twice the turn)
    is reached.  A wave whose whole swing stays within ``sweep`` radii asks for no cut;
    any other asks for ``|k . J e| a |J_r k| / (sweep alpha)`` cells along e.  The view
    ray's own turn across the pixel (``view_spread``'s g) asks for ``|g e| / (sweep
    alpha)``.  The count is the largest any of them asks for: it follows the pixel's
    scale, so the same scene at 4x the resolution is cut about 4x less along each axis.
    Where even ``most_across`` cells would each leave a sweep past ``WIDE_SWEEP`` light
    radii, the cap across is the count that brings it to ``WIDE_SWEEP``, up to twice
    ``most_across`` (unless ``wide`` is off: the ablation's row).
    Where the whole pixel's lobe is sharp (``trace``, its variance with the view's, under
    ``SHARP_LOBE`` radii squared) the light's rim is an edge whose share of a cell the
    Gaussian rounds off: at least ``most_along / SHARP_SHARES`` cells each way, across
    beyond ``most_across`` if need be.
    ``k`` (W, 2) and ``amplitude`` (W,); the rest per pixel, ``jac_r`` (..., 3, 2)."""
    across = np.stack([-axis[..., 1], axis[..., 0]], -1)
    alpha = np.maximum(np.asarray(alpha, np.float64), 1e-12)
    sharp = np.asarray(trace) < (SHARP_LOBE * alpha) ** 2
    counts = []
    for e, most, share in ((axis, most_along, SHARP_SHARES[0]),
                           (across, most_across, SHARP_SHARES[1])):
        step = e[..., 0:1] * dpdx[..., :2] + e[..., 1:2] * dpdy[..., :2]  # J e
        view = np.linalg.norm(e[..., 0:1] * g_x + e[..., 1:2] * g_y, axis=-1)
        need = view / (sweep * alpha)
        if len(k):
            turn = amplitude * np.linalg.norm(jac_r @ k.T, axis=-2)  # (..., W) a |J_r k|
            phase = np.abs(step @ k.T)                                  # |k . J e|
            ask = np.where(2.0 * turn > sweep * alpha[..., None], phase * turn, 0.0)
            need = np.maximum(need, ask.max(-1) / (sweep * alpha))
        if e is across and wide:  # as many as bring the sweep to WIDE_SWEEP, up to twice
            most = np.clip(np.ceil(need * sweep / WIDE_SWEEP), most, 2 * most)
        count = np.clip(np.ceil(need), 1, most)
        least = max(1.0, float(np.floor(most_along / share)))
        counts.append(np.where(sharp, np.maximum(count, least), count).astype(np.int64))
    return passes_within_budget(*counts, len(k))


def most_passes(wave_count):
    """The most passes a pixel of a sea of ``wave_count`` waves may run within llvmpipe's
    ``LOOP_BUDGET`` (the whole pixel's, its coarse runs' and its cells')."""
    return (LOOP_BUDGET - wave_count - FIXED_STEPS) // (wave_count + PASS_STEPS)


def passes_within_budget(n, m, wave_count):
    """(n, m) cut down so that a pixel's passes stay within ``most_passes``: the whole
    pixel, at most n coarse runs (fewer: one per ``method.COARSE`` cells) and n x m
    cells.  Fewer across first, then along: with one across at most (P - 1) / 2 along.
    A sea of up to 209 waves keeps every count the method asks for (32 x 8 at most), of
    up to 388 the bake's 32 x 4; 256 waves keep 32 x 6, 512 waves 32 x 2, 1,024 waves
    30 x 1.  Integer arithmetic, in ints in the GLSL twin too."""
    budget = most_passes(wave_count) - 1  # passes besides the whole pixel's
    m = np.minimum(m, np.maximum(budget // np.maximum(n, 1) - 1, 1))
    n = np.where(n * (m + 1) > budget, np.maximum(budget // 2, 1), n)
    return n, m


def cut_wavenumber(dpdx, dpdy, hi=NYQUIST_HI):
    """The wavenumber from which every wave aliases fully at a pixel: screen frequency
    |J^T k| / 2 pi >= |k| s_min / 2 pi >= hi."""
    return 2.0 * np.pi * hi / np.maximum(footprint_stretch(dpdx, dpdy)[0], 1e-30)


def sharp_wavenumber(dpdx, dpdy, lo=NYQUIST_LO):
    """The wavenumber up to which every wave is wholly point-sampled at a pixel (weight 1,
    no aliasing term): |J^T k| / 2 pi <= |k| s_max / 2 pi <= lo."""
    return 2.0 * np.pi * lo / np.maximum(footprint_stretch(dpdx, dpdy)[1], 1e-30)
