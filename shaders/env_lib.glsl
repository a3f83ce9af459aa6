/* Twin of addon/core/environment.py: the World reflected through the pixel's
 * reflection distribution, and the water body's colour.  u_env is the
 * prefiltered map's atlas with one wrap column on each side of every level
 * (renderer.padded_atlas; RGBA32F, width 2 H0 + 2): level l in rows
 * [2 H0 - 2 H_l, 2 H0 - H_l), columns [1, 2 H_l + 1), column 0 a copy of its last
 * and column 2 H_l + 1 of its first.  So env_fetch is one bilinear sample of the
 * sampler's own filter, wrapping in u and clamped to the level's row centres in v,
 * the arithmetic of the core's hand-made one (float weights on llvmpipe; a GPU's
 * 8-bit weights move a lookup by at most 1/512 of a texel step).
 * u_env_info = (levels, sigma0, yaw, 0).  Needs: u_env, u_env_info, u_water, u_sky,
 * u_radiance, MAX_TAPS (from Python), geometry_lib, optics_lib and arc_lib. */


vec2 env_uv(vec3 direction, float yaw)
{
  float u = (M_PI - atan(direction.y, direction.x) - yaw) / (2.0 * M_PI);
  float v = (0.5 * M_PI - precise_asin(clamp(direction.z, -1.0, 1.0))) / M_PI;
  return vec2(u, v);
}

vec3 env_fetch(int level, vec2 uv)
{
  vec2 size = vec2(textureSize(u_env, 0));
  int h0 = (int(size.x) - 2) / 2;
  int hi = h0 >> level;
  float h = float(hi);
  float x = fract(uv.x) * 2.0 * h + 1.0; /* texel i's centre is at i + 1.5 */
  float y = float(2 * h0 - 2 * hi) + clamp(uv.y * h, 0.5, h - 0.5);
  return texture(u_env, vec2(x, y) / size).rgb;
}

float env_level(float sigma)
{
  float ratio = max(sigma, 1e-30) / u_env_info.y;
  return clamp(log2(max(ratio, 1.0)), 0.0, u_env_info.x - 1.0);
}

vec3 env_sample(vec3 direction, float sigma)
{
  float lf = env_level(sigma);
  int l0 = int(floor(lf));
  int l1 = min(l0 + 1, int(u_env_info.x) - 1);
  vec2 uv = env_uv(direction, u_env_info.z);
  return mix(env_fetch(l0, uv), env_fetch(l1, uv), lf - float(l0));
}

void lobe_taps(mat2 cov, out float n, out float sigma, out float spacing, out vec2 e)
{
  float lmax, lmin;
  principal_axes(cov, lmax, lmin, e);
  lmax = max(lmax, 0.0);
  float spread = sqrt(max(lmax - lmin, 0.0));
  float sigma_min = sqrt(lmin);
  n = clamp(ceil(sqrt(3.0) * spread / max(sigma_min, u_env_info.y)), 1.0, float(MAX_TAPS));
  sigma = clamp(sqrt(3.0) * spread / n, sigma_min, sqrt(lmax));
  float rest = max(lmax - sigma * sigma, 0.0);
  spacing = n > 1.0 ? sqrt(rest * 12.0 / max(n * n - 1.0, 1.0)) : 0.0;
}

vec3 env_lobe(vec3 mean, vec3 e1, vec3 e2, mat2 cov, vec3 incident, bool fresnel)
{
  float n, sigma, spacing;
  vec2 e;
  lobe_taps(cov, n, sigma, spacing, e);
  vec3 major = e.x * e1 + e.y * e2;
  vec3 total = vec3(0.0);
  int taps = int(n); /* a per-pixel trip count: the loop stays a loop (see shader.py) */
  for (int j = 0; j < taps; j++) {
    float x = (float(j) - 0.5 * (n - 1.0)) * spacing;
    vec3 d = normalize(cos(x) * mean + sin(x) * major);
    float weight = fresnel ? reflection_fresnel(incident, d) : 1.0;
    d.z = abs(d.z);
    total += weight * env_sample(d, sigma);
  }
  return total / n;
}

vec3 environment_segment(vec3 r_a, vec3 r_b, vec3 ja0, vec3 ja1, vec3 jb0, vec3 jb1,
                         mat2 slope_cov, bool blurred, bool circular, vec3 incident,
                         bool fresnel)
{
  vec3 axis;
  float theta;
  arc_from_endpoints(r_a, r_b, axis, theta);
  vec3 mid = rotate_about(r_a, axis, 0.5 * theta);
  vec3 along = cross(axis, mid);
  mat2 cov = mat2(0.0);
  if (blurred) {
    cov = 0.5 * (rdf_covariance(ja0, ja1, slope_cov, along, axis)
                 + rdf_covariance(jb0, jb1, slope_cov, along, axis));
    if (circular) {
      cov = circular_variance(cov) * mat2(1.0);
    }
  }
  cov[0][0] += theta * theta / 12.0;
  return env_lobe(mid, along, axis, cov, incident, fresnel);
}

vec3 water_radiance(float fresnel, vec3 light_direction, float light_alpha)
{
  float sin_a = sin(min(light_alpha, 0.5 * M_PI));
  vec3 e_light = M_PI * sin_a * sin_a * max(light_direction.z, 0.0) * u_radiance.rgb;
  return (1.0 - fresnel) * u_water.rgb * (u_sky.rgb + e_light) / M_PI;
}
