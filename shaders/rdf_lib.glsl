/* Twin of addon/core/rdf.py: band split, slope covariances, the affine map
 * into reflection space and the elliptical reduction.  Symmetric 2x2 matrices
 * are mat2; GLSL's built-in smoothstep is the core's smoothstep.  Needs: ROUND (from
 * Python), the wave suffix of waves_lib. */

float screen_frequency(vec2 k, vec3 dpdx, vec3 dpdy)
{
  float fx = dot(dpdx.xy, k);
  float fy = dot(dpdy.xy, k);
  return sqrt(fx * fx + fy * fy) / (2.0 * M_PI);
}

/* (s_min, s_max) of the footprint [dP/dx dP/dy] on the plane. */
vec2 footprint_stretch(vec3 dpdx, vec3 dpdy)
{
  float a = dpdx.x, b = dpdy.x, c = dpdx.y, d = dpdy.y;
  float s1 = a * a + b * b + c * c + d * d;
  float det = abs(a * d - b * c);
  float root = sqrt(max(s1 * s1 - 4.0 * det * det, 0.0));
  return vec2(sqrt(max(0.5 * (s1 - root), 0.0)), sqrt(0.5 * (s1 + root)));
}

/* rdf.cut_wavenumber: every wave from this |k| on aliases fully at the pixel. */
float cut_wavenumber(vec3 dpdx, vec3 dpdy, float hi)
{
  return 2.0 * M_PI * hi / max(footprint_stretch(dpdx, dpdy).x, 1e-30);
}

/* rdf.sharp_wavenumber: every wave up to this |k| is wholly point-sampled (weight 1). */
float sharp_wavenumber(vec3 dpdx, vec3 dpdy, float lo)
{
  return 2.0 * M_PI * lo / max(footprint_stretch(dpdx, dpdy).y, 1e-30);
}

float nyquist_weight(float freq, float lo, float hi)
{
  return 1.0 - smoothstep(lo, hi, freq);
}

/* One wave's term of aliasing_covariance: (1 - w^2) a^2 k k^T / 2. */
mat2 aliasing_covariance(vec2 k, float amplitude, float weight)
{
  float e = 0.5 * (1.0 - weight * weight) * amplitude * amplitude;
  return e * outerProduct(k, k);
}

/* footprint_covariance from the accumulated Hessian of the point-sampled band. */
mat2 footprint_covariance(mat2 hessian, vec3 dpdx, vec3 dpdy)
{
  mat2 jac = mat2(dpdx.xy, dpdy.xy); /* columns dP/dx, dP/dy */
  mat2 d = hessian * jac;
  return d * transpose(d) / 12.0;
}


void rdf_jacobian(vec3 incident, vec2 slopes, out vec3 col0, out vec3 col1)
{
  vec3 m = vec3(-slopes, 1.0);
  float inv_len = 1.0 / length(m);
  vec3 n = m * inv_len;
  float vn = dot(incident, n);
  vec3 dm0 = vec3(-1.0, 0.0, 0.0);
  vec3 dm1 = vec3(0.0, -1.0, 0.0);
  vec3 dn0 = (dm0 - n * dot(n, dm0)) * inv_len;
  vec3 dn1 = (dm1 - n * dot(n, dm1)) * inv_len;
  col0 = -2.0 * (dot(incident, dn0) * n + vn * dn0);
  col1 = -2.0 * (dot(incident, dn1) * n + vn * dn1);
}

mat2 rdf_covariance(vec3 col0, vec3 col1, mat2 slope_cov, vec3 e_along, vec3 e_across)
{
  /* m[row][col] = basis_row . jacobian_col; GLSL mat2 is column-major */
  mat2 m = mat2(dot(e_along, col0), dot(e_across, col0),
                dot(e_along, col1), dot(e_across, col1));
  return m * slope_cov * transpose(m);
}

/* rdf.view_spread: the reflection's change per pixel step from the view ray's own turn
 * across the pixel (distance: from the ray's origin to its hit), the normal held. */
void view_spread(vec3 incident, vec3 normal, vec3 dpdx, vec3 dpdy, float distance,
                 out vec3 g_x, out vec3 g_y)
{
  vec3 turn_x = (dpdx - dot(incident, dpdx) * incident) / distance;
  vec3 turn_y = (dpdy - dot(incident, dpdy) * incident) / distance;
  g_x = turn_x - 2.0 * dot(turn_x, normal) * normal;
  g_y = turn_y - 2.0 * dot(turn_y, normal) * normal;
}

/* rdf.view_covariance: that spread over a box pixel in the frame (e_along, e_across). */
mat2 view_covariance(vec3 g_x, vec3 g_y, vec3 e_along, vec3 e_across)
{
  vec2 qx = vec2(dot(e_along, g_x), dot(e_across, g_x));
  vec2 qy = vec2(dot(e_along, g_y), dot(e_across, g_y));
  return (outerProduct(qx, qx) + outerProduct(qy, qy)) / 12.0;
}

float view_trace(vec3 g_x, vec3 g_y)
{
  return (dot(g_x, g_x) + dot(g_y, g_y)) / 12.0;
}

float circular_variance(mat2 cov)
{
  return 0.5 * (cov[0][0] + cov[1][1]);
}

void principal_axes(mat2 cov, out float lmax, out float lmin, out vec2 e)
{
  float a = cov[0][0], b = cov[1][0], c = cov[1][1];
  float mean = 0.5 * (a + c);
  float r = sqrt(0.25 * (a - c) * (a - c) + b * b);
  lmax = mean + r;
  lmin = max(mean - r, 0.0);
  vec2 v = a >= c ? vec2(lmax - c, b) : vec2(b, lmax - a);
  float len = length(v);
  e = len > 0.0 ? v / len : vec2(1.0, 0.0);
}

void elliptical_rescale(mat2 cov, float alpha, inout vec2 p0, inout vec2 p1,
                        out float sigma2, out float alpha_e)
{
  float lmax, lmin;
  vec2 e;
  principal_axes(cov, lmax, lmin, e);
  float disk = 0.25 * alpha * alpha;
  float kappa = sqrt((lmin + disk) / max(lmax + disk, 1e-30));
  p0 -= (1.0 - kappa) * dot(p0, e) * e;
  p1 -= (1.0 - kappa) * dot(p1, e) * e;
  sigma2 = lmin + disk * (1.0 - kappa);
  alpha_e = alpha * sqrt(kappa);
}

void segment_coordinates(vec2 q0, vec2 q1, out float h, out float u0, out float u1)
{
  vec2 delta = q1 - q0;
  float len = length(delta);
  vec2 dir = len > 1e-12 ? delta / len : vec2(1.0, 0.0);
  h = abs(dir.x * q0.y - dir.y * q0.x);
  u0 = dot(q0, dir);
  u1 = dot(q1, dir);
}

/* rdf.refine_axis: the screen direction the footprint stretches most along (y if round). */
vec2 refine_axis(vec3 dpdx, vec3 dpdy)
{
  /* scaled to the largest entry, as in the core: J^T J's squares neither under- nor
   * overflow */
  float scale = max(max(abs(dpdx.x), abs(dpdy.x)), max(abs(dpdx.y), abs(dpdy.y)));
  scale = scale > 0.0 ? scale : 1.0;
  float a = dpdx.x / scale, b = dpdy.x / scale, c = dpdx.y / scale, d = dpdy.y / scale;
  float lmax, lmin;
  vec2 e;
  principal_axes(mat2(a * a + c * c, a * b + c * d, a * b + c * d, b * b + d * d), lmax, lmin,
                 e);
  return lmax - lmin <= ROUND * (lmax + lmin) ? vec2(0.0, 1.0) : e;
}

/* rdf.cell_footprint: one of n cells cut along axis, the pixel's box squeezed along it. */
void cell_footprint(inout vec3 dpdx, inout vec3 dpdy, vec2 axis, float cells)
{
  vec3 squeeze = (1.0 - 1.0 / cells) * (axis.x * dpdx + axis.y * dpdy);
  dpdx -= axis.x * squeeze;
  dpdy -= axis.y * squeeze;
}

float cell_offset(float cell, float cells)
{
  return (cell + 0.5) / cells - 0.5;
}

/* rdf.most_passes: the most passes a pixel may run within llvmpipe's loop budget. */
int most_passes(int wave_count)
{
  return (LOOP_BUDGET - wave_count - FIXED_STEPS) / (wave_count + PASS_STEPS);
}

/* rdf.passes_within_budget: the cells (n, m) cut down, across first, so that the whole
 * pixel's pass, its coarse runs' and its cells' stay within most_passes (integers). */
vec2 passes_within_budget(vec2 counts, int wave_count)
{
  int budget = most_passes(wave_count) - 1;
  int n = int(counts.x);
  int m = min(int(counts.y), max(budget / max(n, 1) - 1, 1));
  n = n * (m + 1) > budget ? max(budget / 2, 1) : n;
  return vec2(float(n), float(m));
}

/* rdf.cell_counts: the cells along axis and across it (n, m) that bring the
 * reflection's sweep across a cell within REFINE_SWEEP light radii (alpha), at most
 * (most_along, and across most_across or, where each of that many cells would still
 * sweep past WIDE_SWEEP radii, as many as bring it there, up to twice as many); (jr0,
 * jr1) is the mirror's Jacobian dr/ds at the
 * shutter's end, (g_x, g_y) the view's spread.  A sharp lobe (its variance trace
 * under SHARP_LOBE radii squared) sees the light's rim as an edge: at least most_along
 * over SHARP_SHARES each way. */
vec2 cell_counts(vec3 jr0, vec3 jr1, vec3 dpdx, vec3 dpdy, vec3 g_x, vec3 g_y, vec2 axis,
                 float alpha, float most_along, float most_across, float trace)
{
  vec2 across = vec2(-axis.y, axis.x);
  vec2 step_e = axis.x * dpdx.xy + axis.y * dpdy.xy; /* J e */
  vec2 step_p = across.x * dpdx.xy + across.y * dpdy.xy;
  float limit = REFINE_SWEEP * max(alpha, 1e-12);
  vec2 need = vec2(length(axis.x * g_x + axis.y * g_y), length(across.x * g_x + across.y * g_y));
  for (int i = 0; i < u_wave_count; i++) {
    vec2 k;
    float omega, amplitude, phase0;
    vec4 turn;
    wave_fetch(i, k, omega, amplitude, phase0, turn);
    float swing = amplitude * length(k.x * jr0 + k.y * jr1); /* a |J_r k| */
    if (2.0 * swing > limit) {
      need = max(need, vec2(abs(dot(step_e, k)), abs(dot(step_p, k))) * swing);
    }
  }
  /* across, as many as bring the sweep to WIDE_SWEEP radii a cell, up to twice the most */
  float wide = has_flag(FLAG_WIDE) ? clamp(ceil(need.y / (WIDE_SWEEP * max(alpha, 1e-12))),
                                           most_across, 2.0 * most_across)
                                   : most_across;
  vec2 counts = clamp(ceil(need / limit), vec2(1.0), vec2(most_along, wide));
  float sharp = SHARP_LOBE * max(alpha, 1e-12);
  if (trace < sharp * sharp) {
    counts = max(counts, max(floor(most_along / vec2(SHARP_ALONG, SHARP_ACROSS)), 1.0));
  }
  return passes_within_budget(counts, u_wave_count);
}
