#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Twin of addon/core/waves.py and the pixel geometry of addon/core/geometry.py.
 *
 * Per wave, in the loop's order (increasing wavenumber when waves are culled),
 * renderer.pack_waves gives two rows:
 *   wave: (k.x, k.y, amplitude, phase0)     turn: (tan(d / 2), 0, omega, |k|)
 * from the uniform block u_wavebuf (or, past shader.WAVE_SLOTS_MAX waves, rows 0
 * and 1 of the texture u_waves, WAVES_IN_TEXTURE).  d = omega (t_b - t_a) is the
 * phase a wave advances over the shutter: the start's cosine is the end's turned
 * by d (wave_turn), not a second cosine.  Row 2 of u_waves holds the suffix
 * covariance rdf.aliasing_suffix (xx, xy, yy), read once at a pixel's cut.
 * phase0 is fold_phases(): k . x0 - omega t_ref + phi reduced mod 2 pi in
 * float64 on the CPU, so float32 here only sees local positions and times.
 */

vec3 surface_normal(vec2 slopes)
{
  return normalize(vec3(-slopes, 1.0));
}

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

void wave_fetch(int i, out vec2 k, out float omega, out float amplitude, out float phase0,
                out vec4 turn)
{
#ifdef WAVES_IN_TEXTURE
  vec4 a = texelFetch(u_waves, ivec2(i, 0), 0);
  turn = texelFetch(u_waves, ivec2(i, 1), 0);
#else
  vec4 a = u_wavebuf.wave[i];
  turn = u_wavebuf.turn[i];
#endif
  k = a.xy;
  amplitude = a.z;
  phase0 = a.w;
  omega = turn.z;
}

mat2 wave_suffix(int i)
{
  vec3 s = texelFetch(u_waves, ivec2(i, 2), 0).xyz;
  return mat2(s.x, s.y, s.y, s.z);
}

/* cos(phase + d) from cos and sin of phase and the wave's turn t = tan(d / 2):
 * cos d = (1 - t^2) / (1 + t^2), sin d = 2 t / (1 + t^2) (one float read, not two). */
float wave_turn(float cos_phase, float sin_phase, vec4 turn)
{
  float t = turn.x, t2 = t * t;
  return (cos_phase * (1.0 - t2) - 2.0 * t * sin_phase) / (1.0 + t2);
}

float local_phase(vec2 k, float omega, float phase0, vec2 xy, float t)
{
  return k.x * xy.x + k.y * xy.y - omega * t + phase0;
}

/* Height of the displaced surface: waves the vertex grid (spacing cell)
 * resolves, faded out at its Nyquist limit like the per-pixel band split. */
float wave_height(vec2 xy, float t, float cell)
{
  float h = 0.0;
  for (int i = 0; i < u_wave_count; i++) {
    vec2 k;
    float omega, amplitude, phase0;
    vec4 turn;
    wave_fetch(i, k, omega, amplitude, phase0, turn);
    float weight = 1.0 - smoothstep(0.15, 0.3, cell * length(k) / (2.0 * M_PI));
    h += weight * amplitude * sin(local_phase(k, omega, phase0, xy, t));
  }
  return h;
}
