"""Cameras, pixel rays onto the ocean plane, their footprints, reflection and lights.

Everything is in the ocean object's local frame: the sea is the plane z = 0 and
+Z is up.  Cameras are given by an OpenGL view matrix and projection matrix,
exactly what the viewport's ``region_data`` or a scene camera provides, so the
numpy core, the GLSL and Blender all agree on what a pixel sees.  Images are
(height, width) arrays whose row 0 is the *bottom* row, as OpenGL reads pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def normalize(v, axis=-1):
    v = np.asarray(v)
    n = np.linalg.norm(v, axis=axis, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def look_at(eye, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """World-to-camera (view) matrix; the camera looks down its -Z axis."""
    eye, target, up = (np.asarray(v, np.float64) for v in (eye, target, up))
    f = normalize(target - eye)
    if abs(np.dot(f, normalize(up))) > 0.999999:
        up = np.array([0.0, 1.0, 0.0]) if abs(f[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    s = normalize(np.cross(f, up))
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y, aspect, near=0.1, far=10000.0) -> np.ndarray:
    """OpenGL perspective projection; ``fov_y`` is the vertical field of view in radians."""
    f = 1.0 / np.tan(0.5 * fov_y)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = f / aspect, f
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj


def orthographic(height, aspect, near=0.1, far=10000.0) -> np.ndarray:
    """OpenGL orthographic projection showing ``height`` metres vertically."""
    proj = np.eye(4)
    proj[0, 0], proj[1, 1] = 2.0 / (height * aspect), 2.0 / height
    proj[2, 2] = -2.0 / (far - near)
    proj[2, 3] = -(far + near) / (far - near)
    return proj


@dataclass(frozen=True)
class Camera:
    view: np.ndarray
    projection: np.ndarray
    width: int
    height: int

    @staticmethod
    def looking_at(eye, target, fov_y, width, height, up=(0.0, 0.0, 1.0), ortho_height=None):
        aspect = width / height
        proj = (orthographic(ortho_height, aspect) if ortho_height
                else perspective(fov_y, aspect))
        return Camera(look_at(eye, target, up), proj, int(width), int(height))

    @property
    def inverse_view_projection(self) -> np.ndarray:
        return np.linalg.inv(self.projection @ self.view)

    @property
    def position(self) -> np.ndarray:
        return np.linalg.inv(self.view)[:3, 3]


def unproject(inv_vp, ndc_x, ndc_y, ndc_z):
    """World points of NDC coordinates (broadcast), shape (..., 3)."""
    ndc_x, ndc_y = np.broadcast_arrays(np.asarray(ndc_x, np.float64), np.asarray(ndc_y, np.float64))
    clip = np.stack([ndc_x, ndc_y, np.full_like(ndc_x, ndc_z), np.ones_like(ndc_x)], axis=-1)
    world = clip @ inv_vp.T
    return world[..., :3] / world[..., 3:4]


@dataclass
class PixelRays:
    """Per-pixel ray, its hit on z = 0 and the footprint of the pixel there."""

    origin: np.ndarray      # (..., 3) ray origin on the near plane
    direction: np.ndarray   # (..., 3) unnormalised direction, near -> far
    hit: np.ndarray         # (..., 3) point on z = 0
    dpdx: np.ndarray        # (..., 3) d hit / d pixel x
    dpdy: np.ndarray        # (..., 3) d hit / d pixel y
    valid: np.ndarray       # (...,) the ray meets the sea from above, in front
    # the same pixel's ray at the shutter's start when the view moves (``with_start``)
    start_hit: np.ndarray | None = None
    start_direction: np.ndarray | None = None


def plane_hit(origin, direction):
    """Hit of rays on z = 0 from above: (tau, valid).  Invalid rays get tau = 0."""
    dz = direction[..., 2]
    oz = origin[..., 2]
    safe_dz = np.where(dz < 0, dz, -1.0)
    tau = -oz / safe_dz
    valid = (dz < 0) & (oz > 0)
    return np.where(valid, tau, 0.0), valid


def hit_footprint(origin, direction, d_origin, d_direction, tau):
    """d hit / d pixel for P = O + tau D on z = 0, with O, D affine in the pixel coordinate."""
    q = d_origin + tau[..., None] * d_direction
    dz = direction[..., 2:3]
    return q - (q[..., 2:3] / np.where(dz != 0, dz, -1.0)) * direction


def pixel_centres(camera: Camera):
    """(px, py), each (height, width): every pixel centre in window coordinates, row 0 at
    the bottom (gl_FragCoord's convention)."""
    py, px = np.meshgrid(np.arange(camera.height) + 0.5, np.arange(camera.width) + 0.5,
                         indexing="ij")
    return px, py


def ray_frame(camera: Camera, px, py):
    """(near, d, o_x, o_y, d_x, d_y): the near-plane point and the unnormalised direction
    of the rays through window positions (px, py), and their change per pixel step in x
    and y.  Near- and far-plane points are affine in NDC for both projections, so a
    position (px + u, py + v) has the near point near + u o_x + v o_y and the direction
    d + u d_x + v d_y exactly."""
    inv_vp = camera.inverse_view_projection
    sx, sy = 2.0 / camera.width, 2.0 / camera.height
    nx, ny = np.asarray(px) * sx - 1.0, np.asarray(py) * sy - 1.0
    near = unproject(inv_vp, nx, ny, -1.0)
    far = unproject(inv_vp, nx, ny, 1.0)
    o_x = unproject(inv_vp, nx + sx, ny, -1.0) - near
    o_y = unproject(inv_vp, nx, ny + sy, -1.0) - near
    d_x = unproject(inv_vp, nx + sx, ny, 1.0) - far - o_x
    d_y = unproject(inv_vp, nx, ny + sy, 1.0) - far - o_y
    return near, far - near, o_x, o_y, d_x, d_y


def pixel_rays(camera: Camera, px=None, py=None) -> PixelRays:
    """Rays through pixel positions (default: every pixel centre), row 0 at the bottom."""
    if px is None:
        px, py = pixel_centres(camera)
    return pixel_rays_of(ray_frame(camera, px, py))


def pixel_rays_of(frame) -> PixelRays:
    """The rays, hits and footprints of a ``ray_frame``."""
    near, d, o_x, o_y, d_x, d_y = frame
    tau, valid = plane_hit(near, d)
    hit = near + tau[..., None] * d
    return PixelRays(near, d, hit, hit_footprint(near, d, o_x, d_x, tau),
                     hit_footprint(near, d, o_y, d_y, tau), valid)


def window_projection(projection, width, height, x0, y0, x1, y1) -> np.ndarray:
    """The projection that shows pixels [x0, x1) x [y0, y1) of a ``width`` x ``height``
    image at (x1 - x0) x (y1 - y0): the same rays through the same pixels (a render
    border).  It maps that window's NDC range onto [-1, 1] after ``projection``."""
    a, b = 2.0 * x0 / width - 1.0, 2.0 * x1 / width - 1.0
    c, d = 2.0 * y0 / height - 1.0, 2.0 * y1 / height - 1.0
    window = np.eye(4)
    window[0, 0], window[0, 3] = 2.0 / (b - a), -(a + b) / (b - a)
    window[1, 1], window[1, 3] = 2.0 / (d - c), -(c + d) / (d - c)
    return window @ np.asarray(projection, np.float64)


def plane_depth(camera: Camera) -> np.ndarray:
    """Each pixel centre's depth along the camera's axis to the plane z = 0 (Blender's Z
    pass), in closed form.  A clip-space point c = (x, y, z, 1) lies on the plane where
    row 2 of inv(P V) meets it, which is linear in the NDC depth z; its camera-space
    point is then inv(P) c.  Five multiply-adds a pixel, not the unprojections of a ray.
    Meaningful where the ray meets the plane in front (``plane_hit``'s valid)."""
    px, py = pixel_centres(camera)
    x = px * (2.0 / camera.width) - 1.0
    y = py * (2.0 / camera.height) - 1.0
    plane = camera.inverse_view_projection[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = -(plane[0] * x + plane[1] * y + plane[3]) / plane[2]
        to_camera = np.linalg.inv(camera.projection)
        cz = to_camera[2, 0] * x + to_camera[2, 1] * y + to_camera[2, 2] * z + to_camera[2, 3]
        cw = to_camera[3, 0] * x + to_camera[3, 1] * y + to_camera[3, 2] * z + to_camera[3, 3]
        return -cz / cw


def in_extent(hit, extent) -> np.ndarray:
    """Whether hits on the plane lie in the rectangle ``extent`` (x0, y0, x1, y1; None: the
    whole plane)."""
    if extent is None:
        return np.ones(hit.shape[:-1], bool)
    x, y = hit[..., 0], hit[..., 1]
    return (x >= extent[0]) & (x <= extent[2]) & (y >= extent[1]) & (y <= extent[3])


def box_coverage(s, nx, ny):
    """The share of a pixel (a unit square) on the inside of a straight edge at signed
    distance ``s`` (pixels) from its centre, the edge's unit normal (nx, ny): the exact
    area, the distribution function of nx X + ny Y for X, Y uniform on [-1/2, 1/2] (a
    trapezoid of ramps min(|nx|, |ny|) wide, a plateau |nx| - |ny| wide)."""
    a = np.maximum(np.abs(nx), np.abs(ny))
    b = np.minimum(np.abs(nx), np.abs(ny))
    u = np.asarray(s, np.float64) + 0.5 * (a + b)  # from where the edge first touches
    ramp = np.where(u < b, 0.5 * u * u / np.maximum(a * b, 1e-30), (u - 0.5 * b) / a)
    ramp = np.where(u > a, 1.0 - 0.5 * np.square(a + b - u) / np.maximum(a * b, 1e-30), ramp)
    ramp = np.where(b < 1e-12, u / a, ramp)  # an axis-aligned edge: linear across
    return np.clip(np.where(u <= 0.0, 0.0, np.where(u >= a + b, 1.0, ramp)), 0.0, 1.0)


def ocean_edges(near, d, o_x, o_y, d_x, d_y, extent=None):
    """The straight edges of the ocean on screen, at each pixel: (value, d/dpx, d/dpy) of
    functions that are positive inside and linear in the window position: the horizon
    (the ray descends: -d_z) and, with an ``extent`` (x0, y0, x1, y1), the rectangle's
    four sides.  A side x >= x0 of the hit O - (O_z / D_z) D, times -D_z (positive below
    the horizon), is O_z D_x - (O_x - x0) D_z: linear, because every ray passes through
    the eye (O x D = eye x D).  The derivatives are the product rule's on the ray frame
    (``ray_frame``)."""
    edges = [(-d[..., 2], -d_x[..., 2], -d_y[..., 2])]
    if extent is None:
        return edges
    x0, y0, x1, y1 = extent

    def side(axis, bound, sign):
        # sign * (O_z D_a - (O_a - bound) D_z)
        def value(o, dd):
            return o[..., 2] * dd[..., axis] - (o[..., axis] - bound) * dd[..., 2]

        def slope(o, dd, do, ddd):
            return (do[..., 2] * dd[..., axis] + o[..., 2] * ddd[..., axis]
                    - do[..., axis] * dd[..., 2] - (o[..., axis] - bound) * ddd[..., 2])
        return (sign * value(near, d), sign * slope(near, d, o_x, d_x),
                sign * slope(near, d, o_y, d_y))
    return [*edges, side(0, x0, 1.0), side(0, x1, -1.0), side(1, y0, 1.0), side(1, y1, -1.0)]


def ocean_coverage(near, d, o_x, o_y, d_x, d_y, extent=None):
    """(coverage, shift): the share of each pixel that the ocean covers, the product of
    its edges' ``box_coverage`` (exact where one edge crosses a pixel, as almost every
    edge pixel has; at a corner the product approximates the area), and where to shade a
    pixel whose centre lies outside while part of it is inside: (dx, dy) pixels that take
    its centre, for each edge it lies beyond, half way from that edge to the pixel's far
    corner."""
    coverage = np.ones(d.shape[:-1])
    shift = np.zeros((*d.shape[:-1], 2))
    for g, gx, gy in ocean_edges(near, d, o_x, o_y, d_x, d_y, extent):
        norm = np.hypot(gx, gy)
        safe = np.where(norm > 0, norm, 1.0)
        s = np.where(norm > 0, g / safe, np.where(g > 0, np.inf, -np.inf))
        nx, ny = gx / safe, gy / safe
        coverage = coverage * np.where(norm > 0, box_coverage(s, nx, ny), (g > 0) * 1.0)
        t = np.where((s < 0) & (norm > 0), 0.5 * (0.5 * (np.abs(nx) + np.abs(ny)) - s), 0.0)
        shift = shift + np.stack([nx * t, ny * t], -1)
    return coverage, shift


def pixel_ray(camera: Camera, px, py, dpdx, dpdy) -> PixelRays:
    """Rays through window positions (px, py) that take the footprint ``dpdx``, ``dpdy``
    given (a pixel's, for its cells: ``method.refine_cells``) instead of their own."""
    near, d = ray_frame(camera, px, py)[:2]
    tau, valid = plane_hit(near, d)
    return PixelRays(near, d, near + tau[..., None] * d, dpdx, dpdy, valid)


def with_start(rays: PixelRays, start: Camera | None, px, py) -> PixelRays:
    """The rays with the same window positions' rays through ``start``, the camera at the
    shutter's start (None: the view stays put, nothing is added).  Where the start ray
    misses the sea the end's stands in: that pixel's view is taken as still."""
    if start is None:
        return rays
    near, d = ray_frame(start, px, py)[:2]
    tau, valid = plane_hit(near, d)
    keep = valid[..., None]
    rays.start_hit = np.where(keep, near + tau[..., None] * d, rays.hit)
    rays.start_direction = np.where(keep, d, rays.direction)
    return rays


def reflect_dir(incident, normal):
    """Mirror reflection of a unit incident direction about a unit normal (GLSL reflect)."""
    return incident - 2.0 * np.sum(incident * normal, axis=-1, keepdims=True) * normal


@dataclass(frozen=True)
class Light:
    """A sphere light (``kind='POINT'``) or a sun (``kind='SUN'``), possibly moving.

    ``position`` is the sphere's centre (POINT) or the unit direction towards
    the sun (SUN) at the start of the interval; ``position_end`` at its end
    (None: static).  ``size`` is the sphere's radius in metres or the sun's
    angular *diameter* in radians (Blender's ``angle``).  ``radiance`` is RGB.
    """

    kind: str
    position: tuple
    size: float
    radiance: tuple = (1.0, 1.0, 1.0)
    position_end: tuple | None = None

    def validate(self) -> None:
        if self.kind not in ("POINT", "SUN"):
            raise ValueError(f"light kind must be POINT or SUN, got {self.kind!r}")
        for name in ("position", "position_end", "radiance"):
            value = getattr(self, name)
            if value is not None and not np.all(np.isfinite(value)):
                raise ValueError(f"light {name} is not finite")
        if not np.isfinite(self.size) or self.size < 0:
            raise ValueError(f"light size must be >= 0, got {self.size!r}")
        if self.kind == "SUN" and np.linalg.norm(self.position) == 0:
            raise ValueError("sun direction is the zero vector")

    def at(self, s):
        """Position or direction at shutter fraction s in [0, 1] (broadcast, (..., 3))."""
        p0 = np.asarray(self.position, np.float64)
        p1 = p0 if self.position_end is None else np.asarray(self.position_end, np.float64)
        s = np.asarray(s, np.float64)[..., None]
        p = p0 + (p1 - p0) * s
        return normalize(p) if self.kind == "SUN" else p

    @property
    def moves(self) -> bool:
        return self.position_end is not None and not np.allclose(self.position, self.position_end)

    def _heights(self):
        """The light's centre's height over the sea plane at the interval's ends and how
        far its extent reaches about it, in the same unit: a sun's direction's z and the
        sine of its disk's radius, a sphere's z and its radius."""
        reach = (np.sin(min(0.5 * self.size, 0.5 * np.pi)) if self.kind == "SUN"
                 else self.size)
        return [float(p[2]) for p in (self.at(0.0), self.at(1.0))], reach

    @property
    def crosses_horizon(self) -> bool:
        """Part of the light under the sea plane at either end of the interval: a sun whose
        disk reaches below the horizon, a sphere that dips under z = 0.  Seen from any
        point of the plane the sphere's cone then does too (its axis rises asin(z / d),
        its half-angle asin(R / d)), and no reflection, which leaves the sea upwards,
        reaches that part (``method.horizon_share``)."""
        heights, reach = self._heights()
        return any(z < reach for z in heights)

    @property
    def below_horizon(self) -> bool:
        """The whole light under the sea plane through the interval: no reflection (which
        leaves the sea upwards) can reach it.  The light moves linearly, so its ends
        decide: a sun whose disk lies below the horizon, a sphere under z = 0."""
        heights, reach = self._heights()
        return all(z < -reach for z in heights)


def point_light_radiance(power, radius):
    """Radiance of a sphere light of ``power`` watts: P = L * pi * 4 pi R^2 (Lambertian sphere)."""
    return power / (4.0 * np.pi**2 * max(radius, 1e-6) ** 2)


def sun_radiance(strength, angle):
    """Radiance of a sun disk of angular diameter ``angle`` giving ``strength`` W/m^2 at normal
    incidence: E = L * pi sin^2(angle / 2)."""
    return strength / (np.pi * max(np.sin(0.5 * angle), 1e-6) ** 2)


def light_cone(light: Light, point, s):
    """(unit direction from ``point`` to the light centre, angular radius) at fraction s.

    For a sphere this cone is exact: a ray from outside the sphere hits it iff
    it lies inside the tangent cone of half-angle asin(R / d).  Inside the
    sphere the cone is the whole sky (pi).
    """
    p = light.at(s)
    if light.kind == "SUN":
        direction = np.broadcast_to(p, np.shape(point)).copy()
        return direction, np.full(np.shape(point)[:-1], 0.5 * light.size)
    delta = p - point
    dist = np.linalg.norm(delta, axis=-1)
    ratio = light.size / np.maximum(dist, 1e-300)
    alpha = np.where(ratio < 1.0, np.arcsin(np.minimum(ratio, 1.0)), np.pi)
    return normalize(delta), alpha
