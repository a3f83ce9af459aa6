/* Twin of the pixel geometry of addon/core/geometry.py: a pixel's ray, its hit on the
 * plane z = 0 and its footprint there, and the mirror reflection.  Needs: u_inv_vp (the
 * inverse of projection x view, rebased on the local origin) and u_size. */

vec3 reflect_dir(vec3 incident, vec3 normal)
{
  return incident - 2.0 * dot(incident, normal) * normal;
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
  return ray;
}

PixelRay pixel_rays(vec2 pixel)
{
  vec2 step_ndc = 2.0 / u_size;
  vec2 ndc = pixel * step_ndc - 1.0;
  PixelRay ray;
  vec3 near = unproject(ndc, -1.0);
  vec3 far = unproject(ndc, 1.0);
  vec3 d = far - near;
  vec3 o_x = unproject(ndc + vec2(step_ndc.x, 0.0), -1.0) - near;
  vec3 o_y = unproject(ndc + vec2(0.0, step_ndc.y), -1.0) - near;
  vec3 d_x = unproject(ndc + vec2(step_ndc.x, 0.0), 1.0) - far - o_x;
  vec3 d_y = unproject(ndc + vec2(0.0, step_ndc.y), 1.0) - far - o_y;
  float tau = plane_hit(near, d, ray.valid);
  ray.origin = near;
  ray.direction = d;
  ray.hit = near + tau * d;
  ray.dpdx = hit_footprint(near, d, o_x, d_x, tau);
  ray.dpdy = hit_footprint(near, d, o_y, d_y, tau);
  return ray;
}
