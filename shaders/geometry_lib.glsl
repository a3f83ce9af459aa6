/* Twin of the pixel geometry of addon/core/geometry.py: a pixel's ray, its hit on the
 * plane z = 0 and its footprint there, the ocean's share of a pixel, and the mirror
 * reflection.  Needs: u_inv_vp (the inverse of projection x view, rebased on the local
 * origin), u_size, u_extent (rebased too) and has_flag. */

/* Whether the frame has a feature (FLAG_*, from render.source.constants; u_flags is the
 * uniform block's, or compiled in: source.specialization). */
bool has_flag(int flag)
{
  return (u_flags & flag) != 0;
}

/* geometry.normalize (GLSL's normalize is a built-in, and gives NaN for a zero vector,
 * which stays zero here) */
vec3 safe_normalize(vec3 v)
{
  float n = length(v);
  return v / (n > 0.0 ? n : 1.0);
}

vec3 reflect_dir(vec3 incident, vec3 normal)
{
  return incident - 2.0 * dot(incident, normal) * normal;
}

/* asin as an arctangent: llvmpipe's asin is off by up to 7e-4 of small arguments (4e-4
 * rad near 1), this by 2e-5 of them (2e-6 rad), measured with a probe on a grid of
 * 1e-4 .. 1.  The numpy twin's np.arcsin. */
float precise_asin(float x)
{
  return atan(x, sqrt(max(1.0 - x * x, 0.0)));
}

vec3 unproject(vec2 ndc, float z)
{
  vec4 p = u_inv_vp * vec4(ndc, z, 1.0);
  return p.xyz / p.w;
}

/* A ray through a pixel position (window coordinates, bottom-left origin):
 * near-plane origin, direction, its hit on z = 0, and the footprint. */
struct PixelRay {
  vec3 origin;
  vec3 direction;
  vec3 hit;
  vec3 dpdx;
  vec3 dpdy;
  bool valid;
  vec3 start_hit;       /* the same pixel's ray at the shutter's start (with_start) */
  vec3 start_direction;
};

float plane_hit(vec3 origin, vec3 direction, out bool valid)
{
  valid = direction.z < 0.0 && origin.z > 0.0;
  return valid ? -origin.z / direction.z : 0.0;
}

vec3 hit_footprint(vec3 origin, vec3 direction, vec3 d_origin, vec3 d_direction, float tau)
{
  vec3 q = d_origin + tau * d_direction;
  float dz = direction.z != 0.0 ? direction.z : -1.0;
  return q - (q.z / dz) * direction;
}

/* geometry.pixel_ray: the ray and its hit alone, no footprint (a cell's, which takes its
 * pixel's: 2 unprojections, not 6). */
PixelRay pixel_ray(vec2 pixel, vec3 dpdx, vec3 dpdy)
{
  vec2 ndc = pixel * (2.0 / u_size) - 1.0;
  PixelRay ray;
  ray.origin = unproject(ndc, -1.0);
  ray.direction = unproject(ndc, 1.0) - ray.origin;
  ray.hit = ray.origin + plane_hit(ray.origin, ray.direction, ray.valid) * ray.direction;
  ray.dpdx = dpdx;
  ray.dpdy = dpdy;
  ray.start_hit = ray.hit;
  ray.start_direction = ray.direction;
  return ray;
}

/* geometry.ray_frame: the near-plane point and direction of the ray through a window
 * position, and their change per pixel step in x and y (both affine in the position). */
struct RayFrame {
  vec3 near;
  vec3 d;
  vec3 o_x;
  vec3 o_y;
  vec3 d_x;
  vec3 d_y;
};

RayFrame ray_frame(vec2 pixel)
{
  vec2 step_ndc = 2.0 / u_size;
  vec2 ndc = pixel * step_ndc - 1.0;
  RayFrame f;
  f.near = unproject(ndc, -1.0);
  vec3 far = unproject(ndc, 1.0);
  f.d = far - f.near;
  f.o_x = unproject(ndc + vec2(step_ndc.x, 0.0), -1.0) - f.near;
  f.o_y = unproject(ndc + vec2(0.0, step_ndc.y), -1.0) - f.near;
  f.d_x = unproject(ndc + vec2(step_ndc.x, 0.0), 1.0) - far - f.o_x;
  f.d_y = unproject(ndc + vec2(0.0, step_ndc.y), 1.0) - far - f.o_y;
  return f;
}

/* geometry.box_coverage: the share of a unit pixel inside a straight edge at signed
 * distance s from its centre, unit normal n (exact: a trapezoidal distribution). */
float box_coverage(float s, vec2 n)
{
  float a = max(abs(n.x), abs(n.y));
  float b = min(abs(n.x), abs(n.y));
  float u = s + 0.5 * (a + b);
  if (u <= 0.0) {
    return 0.0;
  }
  if (u >= a + b) {
    return 1.0;
  }
  if (b < 1e-12) {
    return clamp(u / a, 0.0, 1.0);
  }
  float ramp = u < b ? 0.5 * u * u / (a * b) : (u - 0.5 * b) / a;
  if (u > a) {
    ramp = 1.0 - 0.5 * (a + b - u) * (a + b - u) / (a * b);
  }
  return clamp(ramp, 0.0, 1.0);
}

/* One edge of ocean_coverage: g > 0 inside, (gx, gy) its change per pixel. */
void ocean_edge(float g, float gx, float gy, inout float coverage, inout vec2 shift)
{
  float norm = length(vec2(gx, gy));
  if (norm <= 0.0) {
    coverage *= g > 0.0 ? 1.0 : 0.0;
    return;
  }
  vec2 n = vec2(gx, gy) / norm;
  float s = g / norm;
  coverage *= box_coverage(s, n);
  if (s < 0.0) {
    shift += n * (0.5 * (0.5 * (abs(n.x) + abs(n.y)) - s));
  }
}

/* geometry.ocean_edges along one axis of the rectangle: sign (O_z D_a - (O_a - bound) D_z)
 * and its product-rule change per pixel. */
void ocean_side(RayFrame f, int axis, float bound, float sign, inout float coverage,
                inout vec2 shift)
{
  float g = f.near.z * f.d[axis] - (f.near[axis] - bound) * f.d.z;
  float gx = f.o_x.z * f.d[axis] + f.near.z * f.d_x[axis] - f.o_x[axis] * f.d.z
             - (f.near[axis] - bound) * f.d_x.z;
  float gy = f.o_y.z * f.d[axis] + f.near.z * f.d_y[axis] - f.o_y[axis] * f.d.z
             - (f.near[axis] - bound) * f.d_y.z;
  ocean_edge(sign * g, sign * gx, sign * gy, coverage, shift);
}

/* geometry.ocean_coverage: (coverage, shift) of the pixel: the horizon and, with
 * FLAG_EXTENT, the rectangle u_extent (x0, y0, x1, y1, on the rebased plane). */
vec3 ocean_coverage(RayFrame f)
{
  float coverage = 1.0;
  vec2 shift = vec2(0.0);
  ocean_edge(-f.d.z, -f.d_x.z, -f.d_y.z, coverage, shift);
  if (has_flag(FLAG_EXTENT)) {
    ocean_side(f, 0, u_extent.x, 1.0, coverage, shift);
    ocean_side(f, 0, u_extent.z, -1.0, coverage, shift);
    ocean_side(f, 1, u_extent.y, 1.0, coverage, shift);
    ocean_side(f, 1, u_extent.w, -1.0, coverage, shift);
  }
  return vec3(coverage, shift);
}

/* geometry.pixel_rays_of: a ray frame's ray, its hit and its footprint. */
PixelRay pixel_rays_of(RayFrame f)
{
  PixelRay ray;
  float tau = plane_hit(f.near, f.d, ray.valid);
  ray.origin = f.near;
  ray.direction = f.d;
  ray.hit = f.near + tau * f.d;
  ray.dpdx = hit_footprint(f.near, f.d, f.o_x, f.d_x, tau);
  ray.dpdy = hit_footprint(f.near, f.d, f.o_y, f.d_y, tau);
  ray.start_hit = ray.hit;
  ray.start_direction = ray.direction;
  return ray;
}

/* geometry.with_start: with FLAG_VIEW_MOVES, the window position's ray through the view
 * at the shutter's start (u_inv_vp_start); where it misses the sea the end's stays. */
void with_start(inout PixelRay ray, vec2 pixel)
{
  if (!has_flag(FLAG_VIEW_MOVES)) {
    return;
  }
  vec2 ndc = pixel * (2.0 / u_size) - 1.0;
  vec4 a = u_inv_vp_start * vec4(ndc, -1.0, 1.0);
  vec4 b = u_inv_vp_start * vec4(ndc, 1.0, 1.0);
  vec3 near = a.xyz / a.w;
  vec3 d = b.xyz / b.w - near;
  bool valid;
  float tau = plane_hit(near, d, valid);
  if (valid) {
    ray.start_hit = near + tau * d;
    ray.start_direction = d;
  }
}

PixelRay pixel_rays(vec2 pixel)
{
  return pixel_rays_of(ray_frame(pixel));
}

/* geometry.in_extent: the hit lies on the ocean's rectangle (with FLAG_EXTENT). */
bool in_extent(vec2 hit)
{
  return !has_flag(FLAG_EXTENT) || (hit.x >= u_extent.x && hit.x <= u_extent.z
                                    && hit.y >= u_extent.y && hit.y <= u_extent.w);
}
