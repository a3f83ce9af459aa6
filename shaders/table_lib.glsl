/* Twin of addon/core/table.py: the blurred-disk line integral.  table_lookup is
 * the sampler's own trilinear filter at texel centres, the same arithmetic as the
 * core's hand-made one (u_table is a 3-D R32F texture of width N_u, height N_h and
 * depth N_s, filtered linearly and sampled between its texel centres only, so its
 * edge mode never matters).  llvmpipe filters float textures with float weights:
 * the twins agree to rounding.  GPUs round the weights to 8 bits: emulated in
 * numpy, that moves a pixel's coverage by at most 1.3e-4 on the benchmark's
 * scenes (tests/core/test_table.py).  The one filtered fetch replaces eight
 * texelFetch and their weights.  Needs: u_table, SUPPORT_K (from Python). */


/* Complementary error function, fractional error < 1.2e-7 (table.erfc, Numerical
 * Recipes' erfcc), and the standard normal CDF from it (table.normal_cdf). */
float erfc(float x)
{
  float z = abs(x);
  float t = 1.0 / (1.0 + 0.5 * z);
  float poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418
               + t * (-0.18628806 + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587
               + t * (-0.82215223 + t * 0.17087277))))))));
  float ans = t * exp(poly);
  return x >= 0.0 ? ans : 2.0 - ans;
}

float normal_cdf(float x)
{
  return 0.5 * erfc(-x / sqrt(2.0));
}

float table_lookup(float x_h, float x_u, float s)
{
  vec3 n = vec3(textureSize(u_table, 0)); /* (N_u, N_h, N_s) */
  float sign_u = x_u < 0.0 ? -1.0 : 1.0;
  vec3 f = clamp(vec3(abs(x_u), x_h, s), 0.0, 1.0) * (n - 1.0);
  return sign_u * texture(u_table, (f + 0.5) / n).r;
}

float table_axis(float v, float tail)
{
  v = abs(v);
  return min(v <= 1.0 ? 0.5 * v : 0.5 + 0.5 * (v - 1.0) / tail, 1.0);
}

float line_integral(float h, float u0, float u1, float sigma2, float alpha)
{
  alpha = max(alpha, 1e-9);
  float sigma = min(sqrt(max(sigma2, 0.0)) / alpha, 1e9);
  float tail = max(SUPPORT_K * sigma, 1e-6);
  const float big = 1e15;
  u0 = clamp(u0 / alpha, -big, big);
  u1 = clamp(u1 / alpha, -big, big);
  float mid = 0.5 * (u0 + u1);
  float cell = 2.0 / float(textureSize(u_table, 0).x - 1) * max(1.0, tail)
               + abs(mid) * exp2(-20.0);
  if (abs(u1 - u0) < cell) {
    u0 = mid - 0.5 * cell;
    u1 = mid + 0.5 * cell;
  }
  float x_h = table_axis(clamp(h / alpha, -big, big), tail);
  float s = sigma / (1.0 + sigma);
  float t0 = table_lookup(x_h, sign(u0) * table_axis(u0, tail), s);
  float t1 = table_lookup(x_h, sign(u1) * table_axis(u1, tail), s);
  float frac = (1.0 + tail) * (t1 - t0) / ((1.0 + sigma * sigma) * (u1 - u0));
  return clamp(frac, 0.0, 1.0);
}
