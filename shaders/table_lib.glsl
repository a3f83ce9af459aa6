/* Twin of addon/core/table.py: the blurred-disk line integral, looked up with
 * texelFetch and interpolated by hand exactly as table_lookup() does (the
 * hardware's filtering would round the weights to 8 bits).  u_table is a 3-D
 * R32F texture of width N_u, height N_h and depth N_s. */

#define SUPPORT_K 5.0

float table_lookup(float x_h, float x_u, float s)
{
  ivec3 n = textureSize(u_table, 0); /* (N_u, N_h, N_s) */
  float sign_u = x_u < 0.0 ? -1.0 : 1.0;
  vec3 f = clamp(vec3(abs(x_u), x_h, s), 0.0, 1.0) * vec3(n - 1);
  ivec3 i = min(ivec3(floor(f)), n - 2);
  vec3 w = f - vec3(i);
  float result = 0.0;
  for (int ds = 0; ds <= 1; ds++) {
    float ws = ds == 1 ? w.z : 1.0 - w.z;
    for (int dh = 0; dh <= 1; dh++) {
      float wh = dh == 1 ? w.y : 1.0 - w.y;
      for (int du = 0; du <= 1; du++) {
        float wu = du == 1 ? w.x : 1.0 - w.x;
        result += ws * wh * wu * texelFetch(u_table, i + ivec3(du, dh, ds), 0).r;
      }
    }
  }
  return sign_u * result;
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
