/* Twin of addon/core/supersample.py: a run of passes of the strongest plain supersampler,
 * the benchmark's baseline, in one draw.  The draw's u_sample.x passes have their 3-D
 * Halton points (x, y, shutter fraction) in u_points; each pixel turns every one by its
 * own toroidal shift, so that every sample of every pixel has its own position and its
 * own time, and sums them.  u_sample.w is the shutter's length in seconds: the waves'
 * phases are folded at its end (pack_waves, t_b = 0).
 * Needs: HASH_SCALE (from Python), geometry_lib, waves_lib, optics_lib, env_lib and
 * method_lib's light_cone. */

uvec3 pcg3d(uvec3 v)
{
  v = v * 1664525u + 1013904223u;
  v.x += v.y * v.z;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  v ^= v >> 16u;
  v.x += v.y * v.z;
  v.y += v.z * v.x;
  v.z += v.x * v.y;
  return v;
}

vec3 pixel_shift(ivec2 pixel)
{
  return vec3(pcg3d(uvec3(uvec2(pixel), 0u)) >> 8u) * HASH_SCALE;
}

vec3 jittered_sample(vec3 point, vec3 shift)
{
  return fract(point + shift);
}

/* angle(r, l) <= alpha: sines within a right angle (exact for a 1e-3 rad cone, where a
 * cosine loses half its digits), cosines beyond; a reflection below the horizon sees
 * the sea, not the light. */
bool light_hit(vec3 r, vec3 l_dir, float alpha)
{
  float cos_t = dot(r, l_dir);
  vec3 perp = r - cos_t * l_dir;
  float sin_a = sin(min(alpha, 0.5 * M_PI));
  bool inside = alpha < 0.5 * M_PI ? cos_t > 0.0 && dot(perp, perp) <= sin_a * sin_a
                                   : cos_t >= cos(alpha);
  return inside && r.z > 0.0;
}

/* The draw's passes at a pixel (numpy's jittered_coverage, one a pass), summed: (hits,
 * hits times their facets' Fresnel factors, Fresnel factors, samples on the ocean),
 * and with FLAG_ENV the mirror's environment and water.  A sample off the ocean (above
 * the horizon, or off its rectangle) adds nothing; the renderer divides the sums by the
 * samples of all the draws (renderer.render_accumulated). */
vec4 jittered_coverage(vec2 pixel, out vec3 env, out vec3 water)
{
  vec3 shift = pixel_shift(ivec2(pixel));
  vec4 sum = vec4(0.0);
  env = vec3(0.0);
  water = vec3(0.0);
  for (int n = 0; n < int(u_sample.x); n++) {
    vec3 u = jittered_sample(u_points[n].xyz, shift);
    PixelRay ray = pixel_ray(pixel + u.xy - 0.5, vec3(0.0), vec3(0.0));
    if (!(ray.valid && in_extent(ray.hit.xy))) {
      continue;
    }
    float t = (u.z - 1.0) * u_sample.w;
    vec2 slopes = vec2(0.0);
    for (int i = 0; i < u_wave_count; i++) {
      vec2 k;
      float omega, amplitude, phase0;
      vec4 turn;
      wave_fetch(i, k, omega, amplitude, phase0, turn);
      slopes += amplitude * cos(local_phase(k, omega, phase0, ray.hit.xy, t)) * k;
    }
    vec3 incident = normalize(ray.direction);
    vec3 normal = surface_normal(slopes);
    vec3 r = reflect_dir(incident, normal);
    vec3 l_dir;
    float alpha = light_cone(ray.hit, u.z, l_dir);
    float fres = facet_fresnel(incident, normal);
    float hit = light_hit(r, l_dir, alpha) ? 1.0 : 0.0;
    sum += vec4(hit, hit * fres, fres, 1.0);
    if (has_flag(FLAG_ENV)) {
      env += environment_segment(r, r, vec3(0.0), vec3(0.0), vec3(0.0), vec3(0.0), mat2(0.0),
                                 false, true, incident, true);
      water += water_radiance(fres, l_dir, alpha);
    }
  }
  return sum;
}
