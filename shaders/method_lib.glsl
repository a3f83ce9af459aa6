/* Twin of addon/core/method.py (and light_cone from geometry.py): one pixel.  Needs:
 * every library before it (source.LIBS) and the uniform block's u_times, u_light_a,
 * u_light_b, u_band, u_radiance, u_grid. */

/* The FLAG_* bits, REFINE_FROM, REFINE_FULL, COVARIANCE_EPS, FAINT and SUPPORT_K come
 * from Python (render.source.constants), where the numpy twin reads them. */
/* The waves' phases are folded at the shutter's end (renderer.uniforms: t_b = 0), so the
 * loops evaluate them at time 0 and read no omega (each float a wave reads costs: the
 * start comes from the turn, wave_turn). */
#define SHUTTER_END 0.0

/* Unit direction to the light centre and its angular radius at shutter fraction s. */
float light_cone(vec3 point, float s, out vec3 direction)
{
  vec3 p = mix(u_light_a.xyz, u_light_b.xyz, s);
  float size = u_light_b.w;
  if (has_flag(FLAG_SUN)) {
    direction = normalize(p);
    return 0.5 * size;
  }
  vec3 delta = p - point;
  float dist = length(delta);
  float ratio = size / max(dist, 1e-30);
  direction = delta / max(dist, 1e-30);
  return ratio < 1.0 ? precise_asin(ratio) : M_PI;
}

float lobe_trace(vec3 c0, vec3 c1, mat2 slope_cov)
{
  return slope_cov[0][0] * dot(c0, c0) + 2.0 * slope_cov[1][0] * dot(c0, c1)
         + slope_cov[1][1] * dot(c1, c1);
}

bool unreachable(vec3 r_a, vec3 r_b, float theta, vec3 light_dir, float alpha, float trace)
{
  vec3 mid = r_a + r_b; /* atan below needs no unit vector */
  float gap = atan(length(cross(mid, light_dir)), dot(mid, light_dir)) - 0.5 * theta;
  return length(mid) > 1e-3
         && gap > alpha + (SUPPORT_K + 1.0) * sqrt(trace + 0.25 * alpha * alpha) + 1e-6;
}

bool faint(float h, float u0, float u1, float sigma2, float alpha)
{
  float rho = u0 * u1 <= 0.0 ? abs(h) : sqrt(h * h + min(u0 * u0, u1 * u1));
  float s2 = max(sigma2, 1e-30);
  float gap = max(rho - alpha, 0.0);
  return 0.5 * alpha * alpha / s2 * exp(-0.5 * gap * gap / s2) < FAINT;
}

/* One end of a shutter segment: its mirror reflection, the light's cone there and, when
 * the pixel classifies, the mirror's Jacobian dr/ds (rdf_jacobian), the lobe's total
 * variance with the view's (lobe_trace + view_trace; method.Lobe's traces) and the lobe's
 * centre and Jacobian (lobe_centre; the reflection's and dr/ds without
 * FLAG_LOBE_CENTRE).  Each is computed once where two segments meet (the split's inner
 * ends), and reused by the cells' counts and the environment pass. */
struct ShutterEnd {
  vec3 r;
  vec3 l;
  float alpha;
  vec3 j0;
  vec3 j1;
  float trace;
  vec3 q;
  vec3 k0;
  vec3 k1;
};

/* 1 where the slope offset lies within CENTRE_REACH_FULL standard deviations of the
 * slopes' Gaussian N(0, slope_cov), fading to 0 at CENTRE_REACH_NONE
 * (method.within_reach). */
float within_reach(vec2 offset, mat2 slope_cov)
{
  float xx = slope_cov[0][0] + REACH_EPS, xy = slope_cov[0][1];
  float yy = slope_cov[1][1] + REACH_EPS;
  float m2_det = offset.x * offset.x * yy - 2.0 * offset.x * offset.y * xy
                 + offset.y * offset.y * xx;
  float m2 = m2_det / max(xx * yy - xy * xy, REACH_EPS * REACH_EPS);
  return 1.0 - smoothstep(CENTRE_REACH_FULL * CENTRE_REACH_FULL,
                          CENTRE_REACH_NONE * CENTRE_REACH_NONE, m2);
}

/* Where lobe_centre linearises the mirror: the mean of the product of the lobe's Gaussian
 * (about r, covariance J Sigma J^T and the view's spread) and the light's disk as a
 * Gaussian of variance a2, r + C (C + a2 I)^-1 d in the plane tangent at r, in the frame
 * along the light's offset d and across it (method.lobe_target, which derives it). */
vec3 lobe_target(vec3 r, vec3 j0, vec3 j1, mat2 slope_cov, vec3 g_x, vec3 g_y, vec3 l,
                 float a2)
{
  vec3 d = l - r;
  float radial = dot(d, r);
  vec3 d_t = d - radial * r;
  float len = length(d_t);
  vec3 e1 = d_t / max(len, 1e-30);
  vec3 e2 = cross(r, e1);
  mat2 cov = rdf_covariance(j0, j1, slope_cov, e1, e2) + view_covariance(g_x, g_y, e1, e2);
  float a = cov[0][0], b = cov[0][1], c = cov[1][1];
  /* K = I - a2 (C + a2 I)^-1, its first column: within [0, 1] along and 1/2 across
   * however nearly C is rank one (method.lobe_target) */
  float det = max(a2 * (a + c + a2) + max(a * c - b * b, 0.0), 1e-30);
  float along = 1.0 - a2 * (c + a2) / det;
  float across = b * a2 / det;
  float half_trace = 0.5 * (a + c);
  float w = half_trace / max(half_trace + a2, 1e-30);
  return safe_normalize(r + len * (along * e1 + across * e2) + w * radial * r);
}

/* Where the lobe is centred and the Jacobian that shapes it, linearised at the slope that
 * mirrors the view into lobe_target (method.lobe_centre, which derives it); (g_x, g_y)
 * the view's spread. */
void lobe_centre(vec3 incident, vec2 slopes, mat2 slope_cov, vec3 g_x, vec3 g_y,
                 inout ShutterEnd end)
{
  vec3 target = lobe_target(end.r, end.j0, end.j1, slope_cov, g_x, g_y, end.l,
                            0.25 * end.alpha * end.alpha);
  vec3 half_dir = safe_normalize(target - incident);
  float up = smoothstep(CENTRE_FROM, CENTRE_FULL, half_dir.z);
  vec2 s_star = -half_dir.xy / max(half_dir.z, CENTRE_FROM);
  up *= within_reach(slopes - s_star, slope_cov);
  vec3 k0, k1;
  rdf_jacobian(incident, s_star, k0, k1);
  vec2 ds = slopes - s_star;
  vec3 step = k0 * ds.x + k1 * ds.y; /* in the plane tangent at the target: its arc */
  float len = length(step);
  vec3 centre = cos(len) * target + (len > 0.0 ? sin(len) / len : 1.0) * step;
  end.q = safe_normalize(end.r + up * (centre - end.r));
  end.k0 = end.j0 + up * (k0 - end.j0);
  end.k1 = end.j1 + up * (k1 - end.j1);
}

/* The end of view ray incident and point-sampled slopes, the light's cone there given;
 * slope_cov and the view's spread (g_x, g_y; spread its trace) for the lobe's centre. */
ShutterEnd shutter_end(vec3 incident, vec2 slopes, bool jacobian, vec3 l, float alpha,
                       mat2 slope_cov, vec3 g_x, vec3 g_y, float spread)
{
  ShutterEnd end;
  end.r = reflect_dir(incident, surface_normal(slopes));
  end.l = l;
  end.alpha = alpha;
  end.j0 = vec3(0.0);
  end.j1 = vec3(0.0);
  end.trace = spread;
  if (jacobian) {
    rdf_jacobian(incident, slopes, end.j0, end.j1);
    end.trace += lobe_trace(end.j0, end.j1, slope_cov);
  }
  end.q = end.r;
  end.k0 = end.j0;
  end.k1 = end.j1;
  if (jacobian && has_flag(FLAG_LOBE_CENTRE) && !has_flag(FLAG_NO_GLINT)) {
    lobe_centre(incident, slopes, slope_cov, g_x, g_y, end);
  }
  return end;
}

/* The light's cone at shutter fraction s: a light that stays put keeps the one of the
 * shutter's start (Light.moves: its second cone is not computed). */
float cone_at(vec3 point, float s, ShutterEnd start, out vec3 direction)
{
  if (has_flag(FLAG_LIGHT_MOVES)) {
    return light_cone(point, s, direction);
  }
  direction = start.l;
  return start.alpha;
}

/* The lobe's Gaussian over the disk's chords for y in [lo, hi] (method._disk_band). */
float disk_band(float lo, float hi, float x0, float y0, float sx, float sy, float radius)
{
  float half_width = 0.5 * (hi - lo), mid = 0.5 * (hi + lo);
  float total = 0.0;
  for (int i = 0; i < HORIZON_COUNT; i++) {
    float y = mid + half_width * HORIZON_NODES[i];
    float chord = sqrt(max(radius * radius - y * y, 0.0));
    float across = normal_cdf((chord - x0) / sx) - normal_cdf((-chord - x0) / sx);
    float u = (y - y0) / sy;
    total += HORIZON_WEIGHTS[i] * across * exp(-0.5 * u * u);
  }
  return half_width * total;
}

/* The share of the lobe's mass on the light's disk above the horizon, in the light's
 * gnomonic plane (method.horizon_share, which derives it). */
float horizon_share(float x0, float y0, float sx, float sy, float horizon, float radius)
{
  sx = max(sx, 1e-30);
  sy = max(sy, 1e-30);
  float off = max(abs(x0) - SUPPORT_K * sx, 0.0);
  float reach = sqrt(max(radius * radius - off * off, 0.0));
  float lo = max(-reach, y0 - SUPPORT_K * sy);
  float hi = min(reach, y0 + SUPPORT_K * sy);
  float cut = clamp(horizon, lo, max(lo, hi));
  float above = disk_band(cut, hi, x0, y0, sx, sy, radius);
  float whole = disk_band(lo, cut, x0, y0, sx, sy, radius) + above;
  if (hi > lo && whole > 0.0) {
    return clamp(above / whole, 0.0, 1.0);
  }
  return y0 > horizon ? 1.0 : 0.0;
}

/* horizon_share of a lobe centred on q, its covariance cov in the basis e0, e1, at the
 * light's gnomonic plane (method.visible_share and method._horizon_frame). */
float visible_share(vec3 q, vec3 l, float alpha, mat2 cov, vec3 e0, vec3 e1)
{
  vec3 up = vec3(0.0, 0.0, 1.0) - l.z * l;
  float height = length(up);
  float depth = dot(q, l);
  if (!(height > 1e-6 && depth > 1e-6)) {
    return 1.0;
  }
  up /= height;
  vec3 across = cross(up, l);
  vec2 v_x = vec2(dot(across, e0), dot(across, e1));
  vec2 v_y = vec2(dot(up, e0), dot(up, e1));
  float sx = sqrt(max(dot(v_x, cov * v_x), 0.0));
  float sy = sqrt(max(dot(v_y, cov * v_y), 0.0));
  return horizon_share(dot(q, across) / depth, dot(q, up) / depth, sx, sy, -l.z / height,
                       tan(min(alpha, HORIZON_WIDEST)));
}

/* visible_share of the lobe swept along its arc from q_a: at the middle of the part that
 * reaches the disk, that part's length along the arc as a box's variance
 * (method.swept_share, which derives it). */
float swept_share(vec3 q_a, vec3 axis_q, float theta_q, float h, float u0, vec3 l,
                  float alpha, mat2 cov)
{
  float spread = sqrt(max(cov[0][0] + cov[1][1], 0.0));
  float ring = alpha + SUPPORT_K * spread;
  float reach = sqrt(max(ring * ring - h * h, 0.0));
  float lo = clamp(-u0 - reach, 0.0, theta_q);
  float hi = clamp(-u0 + reach, 0.0, theta_q);
  vec3 q = rotate_about(q_a, axis_q, 0.5 * (lo + hi));
  mat2 swept = cov;
  swept[0][0] += (hi - lo) * (hi - lo) / 12.0;
  return visible_share(q, l, alpha, swept, cross(axis_q, q), axis_q);
}

/* The exact arc's time in the light: all of it, or with FLAG_HORIZON only its part above
 * the horizon (method.exact_coverage). */
float exact_coverage(vec3 r0, vec3 axis, float theta, vec3 light, float alpha)
{
  return has_flag(FLAG_HORIZON) ? visible_arc_fraction(r0, axis, theta, light, alpha)
                                : arc_fraction(r0, axis, theta, light, alpha);
}

/* One segment of the shutter, between two of its ends (method.segment_coverage, which
 * takes the fractions and slopes and computes the cones and Jacobians itself). */
float segment_coverage(ShutterEnd a, ShutterEnd b, mat2 slope_cov, vec3 g_x, vec3 g_y,
                       bool blurred_path, out float variance)
{
  variance = 0.0;
  vec3 r_a = a.r, r_b = b.r, l_a = a.l, q_a = a.q, q_b = b.q;
  if (has_flag(FLAG_LIGHT_MOVES)) {
    r_b = relative_to_light(r_b, l_a, b.l);
    q_b = relative_to_light(q_b, l_a, b.l);
  }
  float alpha = 0.5 * (a.alpha + b.alpha);
  vec3 axis;
  float theta;
  arc_from_endpoints(r_a, r_b, axis, theta);
  bool far = has_flag(FLAG_EARLY_OUT) && unreachable(r_a, r_b, theta, l_a, alpha, 0.0);
  if (!blurred_path) {
    if (far) {
      return 0.0;
    }
    return exact_coverage(r_a, axis, theta, l_a, alpha);
  }
  vec3 axis_q; /* the lobe's arc: from centre to centre */
  float theta_q;
  arc_from_endpoints(q_a, q_b, axis_q, theta_q);
  if (far) { /* out of the exact arc's reach: is the lobe out of its own too? */
    float trace = max(lobe_trace(a.k0, a.k1, slope_cov), lobe_trace(b.k0, b.k1, slope_cov))
                  + view_trace(g_x, g_y);
    if (unreachable(q_a, q_b, theta_q, l_a, alpha, trace)) {
      return 0.0; /* variance 0 too, in both twins: the lobe is not evaluated */
    }
  }
  float exact = exact_coverage(r_a, axis, theta, l_a, alpha);
  float h, u0, u1;
  arc_coordinates(q_a, axis_q, theta_q, l_a, h, u0, u1);
  vec3 foot = arc_foot(q_a, axis_q, l_a);
  vec3 e_along = cross(axis_q, foot);
  mat2 cov = 0.5 * (rdf_covariance(a.k0, a.k1, slope_cov, e_along, axis_q)
                    + rdf_covariance(b.k0, b.k1, slope_cov, e_along, axis_q))
             + view_covariance(g_x, g_y, e_along, axis_q); /* 0 without FLAG_VIEW_SPREAD */
  variance = circular_variance(cov);
  float share = 1.0;
  if (has_flag(FLAG_HORIZON)) {
    share = swept_share(q_a, axis_q, theta_q, h, u0, l_a, alpha, cov);
  }
  float s2 = variance, a_used = alpha;
  vec2 p0, p1; /* the table's plane: true distances at the ends */
  equidistant_ends(h, u0, u1, p0, p1);
  if (has_flag(FLAG_ELLIPTICAL)) {
    elliptical_rescale(cov, alpha, p0, p1, s2, a_used);
  }
  segment_coordinates(p0, p1, h, u0, u1);
  float blurred = 0.0; /* where faint: the lookup is skipped, its value below FAINT */
  if (!(has_flag(FLAG_EARLY_OUT) && faint(h, u0, u1, s2, a_used))) {
    blurred = line_integral(h, u0, u1, s2, a_used);
  }
  float blur = sqrt(s2) / max(a_used, 1e-12);
  float weight = clamp(blur / u_band.z, 0.0, 1.0);
  return exact + weight * (share * blurred - exact);
}

/* The shutter fraction of the first inner end: the middle (FLAG_SPLIT), or the first
 * third (with FLAG_SPLIT3; the second is at 1 - inner_fraction()): equal segments, as
 * method.sample_times and frame.pack_waves cut the shutter. */
float inner_fraction()
{
  return 1.0 / (has_flag(FLAG_SPLIT3) ? 3.0 : 2.0);
}

/* A wave's slope factor cos(phase + (1 - f) d) at shutter fraction f, by its turn t
 * (tan((1 - f) d / 2)); with FLAG_VIEW_MOVES at the hit (1 - f) of start_shift on. */
float turned_at(float f, float phase, float c, float s, float t, float start_shift)
{
  if (has_flag(FLAG_VIEW_MOVES)) {
    c = cos(phase + (1.0 - f) * start_shift);
    s = sin(phase + (1.0 - f) * start_shift);
  }
  return wave_turn_by(c, s, t);
}

/* One wave's point-sampled terms, amplitude a (times its weight): its slope at the
 * end of the shutter (phase) and at the start (phase + d, by the wave's turn; with
 * FLAG_VIEW_MOVES at the start's hit, start_shift = k . (start hit - hit) further on),
 * with FLAG_SPLIT at the inner ends (the middle, phase + d / 2 and half the shift, or
 * with FLAG_SPLIT3 the thirds, turn.y and turn.w), and its Hessian at the end for the
 * footprint covariance. */
void point_sampled(vec2 k, float a, float phase, vec4 turn, float start_shift,
                   inout vec2 slopes_a, inout vec2 slopes_m, inout vec2 slopes_n,
                   inout vec2 slopes_b, inout mat2 hessian)
{
  float c = cos(phase), s = sin(phase);
  float c_a = c, s_a = s;
  if (has_flag(FLAG_VIEW_MOVES)) {
    c_a = cos(phase + start_shift);
    s_a = sin(phase + start_shift);
  }
  slopes_a += a * (has_flag(FLAG_STATIC) ? c_a : wave_turn(c_a, s_a, turn)) * k;
  if (has_flag(FLAG_SPLIT)) {
    float f = inner_fraction();
    slopes_m += a * turned_at(f, phase, c, s, turn.y, start_shift) * k;
    if (has_flag(FLAG_SPLIT3)) {
      slopes_n += a * turned_at(1.0 - f, phase, c, s, turn.w, start_shift) * k;
    }
  }
  slopes_b += a * c * k;
  if (has_flag(FLAG_FOOTPRINT)) {
    hessian -= a * s * outerProduct(k, k);
  }
}

/* The shutter's end at fraction f inside it (FLAG_SPLIT): the view ray between its ends,
 * the point-sampled slopes there and the light's cone at that time.  The incident itself
 * where the view holds: renormalised, its rounding alone would make a still pixel's
 * arcs float32's few ulps long, not points. */
ShutterEnd inner_end(PixelRay ray, float f, vec3 incident_a, vec3 incident, vec2 slopes,
                     bool jacobians, ShutterEnd end_a, mat2 slope_cov, vec3 g_x, vec3 g_y,
                     float spread)
{
  vec3 incident_f = has_flag(FLAG_VIEW_MOVES)
                    ? normalize(incident_a + f * (incident - incident_a)) : incident;
  vec3 l;
  float alpha = cone_at(ray.hit, u_times.z + f * (u_times.w - u_times.z), end_a, l);
  return shutter_end(incident_f, slopes, jacobians, l, alpha, slope_cov, g_x, g_y, spread);
}

/* What the environment pass reuses of a pixel's lobe (method.shade_cell's "lobe"). */
struct Lobe {
  vec3 incident;
  mat2 slope_cov;
  ShutterEnd a; /* the shutter's start and end */
  ShutterEnd b;
  vec3 g_x; /* the view's spread (rdf.view_spread), zero without FLAG_VIEW_SPREAD */
  vec3 g_y;
};

/* The coverage and RDF variance of a pixel or of one of its cells (method.shade_cell),
 * and its lobe. */
vec2 shade_cell(PixelRay ray, out Lobe lobe)
{
  vec3 incident = normalize(ray.direction);
  vec2 local = ray.hit.xy;
  vec3 incident_a = has_flag(FLAG_VIEW_MOVES) ? normalize(ray.start_direction) : incident;
  vec2 start_offset = ray.start_hit.xy - local;
  bool classify = has_flag(FLAG_CLASSIFY);
  vec2 slopes_a = vec2(0.0), slopes_m = vec2(0.0), slopes_n = vec2(0.0);
  vec2 slopes_b = vec2(0.0);
  mat2 slope_cov = mat2(0.0), hessian = mat2(0.0);
  /* With FLAG_CULL the waves come in increasing wavenumber and split in three runs at
   * the pixel's band edges (rdf.sharp_wavenumber, rdf.cut_wavenumber): weight 1 (the
   * point-sampled sum alone), the soft split, and weight 0 (one suffix covariance).
   * Both edges are exact: the skipped terms are zero there. */
  bool cull = classify && has_flag(FLAG_CULL);
  float k_sharp = cull ? sharp_wavenumber(ray.dpdx, ray.dpdy, u_band.x) : -1.0;
  float k_cut = cull ? cut_wavenumber(ray.dpdx, ray.dpdy, u_band.y) : 1e38;
  /* compared squared with k . k: the loop reads no |k| (one gather a wave fewer on
   * llvmpipe); clamped so that the squares stay finite */
  float k_sharp2 = k_sharp < 0.0 ? -1.0 : min(k_sharp, 1e19) * min(k_sharp, 1e19);
  float k_cut2 = min(k_cut, 1e19) * min(k_cut, 1e19);
  int i = 0;
  for (; i < u_wave_count; i++) {
    vec2 k;
    float omega, amplitude, phase0;
    vec4 turn;
    wave_fetch(i, k, omega, amplitude, phase0, turn);
    if (classify && dot(k, k) > k_sharp2) {
      break; /* the rest need their weights */
    }
    point_sampled(k, amplitude, local_phase(k, omega, phase0, local, SHUTTER_END), turn,
                  dot(k, start_offset), slopes_a, slopes_m, slopes_n, slopes_b, hessian);
  }
  for (; i < u_wave_count; i++) {
    vec2 k;
    float omega, amplitude, phase0;
    vec4 turn;
    wave_fetch(i, k, omega, amplitude, phase0, turn);
    if (dot(k, k) >= k_cut2) {
      break; /* this wave and all after it: weight 0, the suffix below */
    }
    float weight = nyquist_weight(screen_frequency(k, ray.dpdx, ray.dpdy), u_band.x, u_band.y);
    slope_cov += aliasing_covariance(k, amplitude, weight);
    point_sampled(k, weight * amplitude, local_phase(k, omega, phase0, local, SHUTTER_END),
                  turn, dot(k, start_offset), slopes_a, slopes_m, slopes_n, slopes_b, hessian);
  }
  if (i < u_wave_count) {
    slope_cov += wave_suffix(i);
  }
  if (classify && has_flag(FLAG_FOOTPRINT)) {
    slope_cov += footprint_covariance(hessian, ray.dpdx, ray.dpdy);
  }
  vec3 normal_b = surface_normal(slopes_b);
  /* the Jacobians: for the lobe, the cells' counts and the environment pass */
  bool jacobians = classify && (!has_flag(FLAG_NO_GLINT) || has_flag(FLAG_ENV));
  vec3 g_x = vec3(0.0), g_y = vec3(0.0);
  if (classify && has_flag(FLAG_VIEW_SPREAD)) {
    float distance = length(ray.hit - ray.origin);
    view_spread(incident, normal_b, ray.dpdx, ray.dpdy, distance > 0.0 ? distance : 1.0,
                g_x, g_y);
  }
  float spread = view_trace(g_x, g_y);
  vec3 l_a, l_b;
  float alpha_a = light_cone(ray.hit, u_times.z, l_a);
  ShutterEnd end_a = shutter_end(incident_a, slopes_a, jacobians, l_a, alpha_a, slope_cov,
                                 g_x, g_y, spread);
  float alpha_b = cone_at(ray.hit, u_times.w, end_a, l_b);
  ShutterEnd end_b = shutter_end(incident, slopes_b, jacobians, l_b, alpha_b, slope_cov,
                                 g_x, g_y, spread);
  bool blurred_path = classify && (slope_cov[0][0] + slope_cov[1][1] + spread)
                                  > COVARIANCE_EPS;
  float variance = 0.0, coverage = 0.0;
  if (!has_flag(FLAG_NO_GLINT)) {
    if (has_flag(FLAG_SPLIT)) { /* two or three arcs, met at the inner ends' reflections */
      float f = inner_fraction();
      ShutterEnd end_m = inner_end(ray, f, incident_a, incident, slopes_m, jacobians, end_a,
                                   slope_cov, g_x, g_y, spread);
      float variance_m, variance_b = 0.0, variance_n = 0.0;
      coverage = segment_coverage(end_a, end_m, slope_cov, g_x, g_y, blurred_path,
                                  variance_m);
      if (has_flag(FLAG_SPLIT3)) {
        ShutterEnd end_n = inner_end(ray, 1.0 - f, incident_a, incident, slopes_n, jacobians,
                                     end_a, slope_cov, g_x, g_y, spread);
        coverage += segment_coverage(end_m, end_n, slope_cov, g_x, g_y, blurred_path,
                                     variance_n);
        end_m = end_n;
      }
      coverage += segment_coverage(end_m, end_b, slope_cov, g_x, g_y, blurred_path,
                                   variance_b);
      coverage *= f; /* the mean over the segments, each f of the shutter */
      /* the mean over the segments whose lobe was evaluated (method.shade_cell) */
      variance = (variance_m + variance_n + variance_b)
                 / max(float(variance_m > 0.0) + float(variance_n > 0.0)
                       + float(variance_b > 0.0), 1.0);
    }
    else {
      coverage = segment_coverage(end_a, end_b, slope_cov, g_x, g_y, blurred_path, variance);
    }
  }
  lobe = Lobe(incident, slope_cov, end_a, end_b, g_x, g_y);
  return vec2(clamp(coverage, 0.0, 1.0), variance);
}

float refine_weight(float coverage)
{
  return clamp((coverage - REFINE_FROM) / (REFINE_FULL - REFINE_FROM), 0.0, 1.0);
}

/* The angle between two directions of any length (method.angle_between). */
float angle_between(vec3 u, vec3 v)
{
  return atan(length(cross(u, v)), dot(u, v));
}

/* How far a pixel whose sharp lobe could reach the light over the shutter is cut into
 * cells whatever its coverage says (method.rim_weight, which derives the test). */
float rim_weight(Lobe lobe)
{
  if (!has_flag(FLAG_RIM) || has_flag(FLAG_NO_GLINT)) {
    return 0.0;
  }
  float gaps = angle_between(lobe.a.r, lobe.a.l) - lobe.a.alpha - RIM_REACH * sqrt(lobe.a.trace)
               + angle_between(lobe.b.r, lobe.b.l) - lobe.b.alpha
               - RIM_REACH * sqrt(lobe.b.trace);
  bool reached = gaps < angle_between(lobe.a.r, lobe.b.r) + angle_between(lobe.a.l, lobe.b.l);
  float edge = SHARP_LOBE * lobe.b.alpha; /* 0: no lobe is sharp */
  float narrow = clamp(2.0 * (edge - sqrt(lobe.b.trace)) / max(edge, 1e-12), 0.0, 1.0);
  return reached ? narrow : 0.0;
}

/* The whole pixel (shade_cell) and, where its lobe lights it (refine_weight), the mean
 * of its grid of cells in its coverage, n along the footprint's axis and m across it
 * as its estimate asks (rdf.cell_counts; method.refine_cells).  With a coarse run
 * (u_grid.w > 0 cells, fewer than n) the cells come in runs of that many along, all
 * across: each run is first shaded as one cell, and its own cells only where that cell
 * is lit (refine_weight, as the pixel's own; the last run may be shorter).  One loop
 * runs it all: pass 0 is the whole pixel (offset 0, no squeeze: its own ray), then run
 * after run its coarse cell and, if lit, its cells, row by row along the axis.  A lane
 * pays for a loop's later passes only if it or a neighbour needs them (llvmpipe's 8
 * pixels, a GPU's warp), but llvmpipe runs the body of an if, and a loop's first pass,
 * for every lane: the cells after the whole pixel's shading, in a loop of their own,
 * would cost a whole pass everywhere.  A do-while, not a for: a for's test at the top
 * of the loop masks the whole body, pass 0 too. */
vec2 shade_refined(PixelRay ray, vec2 pixel, out Lobe lobe)
{
  Lobe cell_lobe;
  vec2 whole = vec2(0.0);
  float total = 0.0, weight = 0.0;
  vec2 counts = vec2(1.0);
  vec2 axis = vec2(0.0), across = vec2(0.0);
  /* before the loop: in it, the q == 0 branch's work runs again in every cell's pass */
  vec2 cut_axis = refine_axis(ray.dpdx, ray.dpdy);
  int passes = 1, q = 0, along = 1, over = 1;
  /* the run being shaded: its first cell along, its cells along (run: a whole run's),
   * its next cell (-1: the run as one coarse cell), and how far its cells replace it */
  int run = 1, first = 0, width = 1, next = 0;
  float blend = 1.0;
  do {
    /* this pass's cell: its index and the cells along, its index and the cells across;
     * pass 0 the whole pixel (axis and across are 0 there) */
    vec4 index = vec4(0.0, 1.0, 0.0, 1.0);
    if (q > 0) {
      int j = next / width;
      index = next < 0 ? vec4(float(first) / float(width), counts.x / float(width), 0.0, 1.0)
                       : vec4(float(first + next - j * width), counts.x, float(j), counts.y);
    }
    vec2 at = pixel + cell_offset(index.x, index.y) * axis + cell_offset(index.z, index.w)
                      * across;
    PixelRay cell = pixel_ray(at, ray.dpdx, ray.dpdy);
    with_start(cell, at);
    cell_footprint(cell.dpdx, cell.dpdy, axis, index.y);
    cell_footprint(cell.dpdx, cell.dpdy, across, index.w);
    vec2 shade = shade_cell(cell, cell_lobe);
    float value = cell.valid ? shade.x : 0.0; /* a cell past the horizon sees no sea */
    if (q == 0) {
      whole = shade;
      lobe = cell_lobe;
      weight = has_flag(FLAG_REFINE) ? max(refine_weight(shade.x), rim_weight(lobe)) : 0.0;
      if (weight > 0.0) {
        counts = cell_counts(lobe.b.j0, lobe.b.j1, ray.dpdx, ray.dpdy, lobe.g_x, lobe.g_y,
                             cut_axis, lobe.b.alpha, u_grid.y, u_grid.z, lobe.b.trace);
        along = int(counts.x);
        over = int(counts.y);
        run = int(u_grid.w) > 0 && along > int(u_grid.w) ? int(u_grid.w) : along;
        width = run;
        next = run < along ? -1 : 0; /* method.coarse_runs */
        passes = 1 + (next < 0 ? 1 : along * over);
        axis = cut_axis;
        across = vec2(-cut_axis.y, cut_axis.x);
      }
    }
    else {
      bool run_done = false;
      if (next < 0) { /* the run's coarse cell, which stands for width x over cells */
        blend = refine_weight(value);
        total += (1.0 - blend) * float(width * over) * value;
        run_done = !(blend > 0.0);
        if (!run_done) {
          next = 0;
          passes += width * over;
        }
      }
      else {
        total += blend * value;
        next++;
        run_done = next == width * over;
      }
      if (run_done) { /* the next run, if any: its coarse cell first */
        first += width;
        width = min(run, along - first);
        next = -1;
        passes += first < along ? 1 : 0;
      }
    }
    q++;
  } while (q < passes);
  /* uncut: weight 0, total 0, one cell */
  whole.x += weight * (total / (counts.x * counts.y) - whole.x);
  return whole;
}

/* The pixel's coverage, RDF variance and Fresnel factor (method.shade_points), refined
 * where lit with FLAG_REFINE, and with FLAG_ENV the environment's and the water body's
 * radiance from the whole pixel's lobe.  Without FLAG_REFINE a specialised shader runs
 * no loop (a loop alone, even at one pass, costs a tenth of a calm sea's frame). */
vec3 shade_points(PixelRay ray, vec2 pixel, out vec3 env, out vec3 water)
{
  Lobe lobe;
#ifdef GLINT_GENERIC
  vec2 whole = shade_refined(ray, pixel, lobe); /* flags unknown: one path, not both */
#else
  vec2 whole = has_flag(FLAG_REFINE) ? shade_refined(ray, pixel, lobe)
                                     : shade_cell(ray, lobe);
#endif
  /* the glint's Fresnel factor, once a pixel: the facet's that mirrors the view into
   * the light at the shutter's end (optics.reflection_fresnel) */
  float fres = has_flag(FLAG_FRESNEL) ? reflection_fresnel(lobe.incident, lobe.b.l) : 1.0;
  env = vec3(0.0);
  water = vec3(0.0);
  if (has_flag(FLAG_ENV)) {
    env = environment_segment(lobe.a.r, lobe.b.r, lobe.a.j0, lobe.a.j1, lobe.b.j0,
                              lobe.b.j1, lobe.slope_cov, has_flag(FLAG_CLASSIFY),
                              !has_flag(FLAG_ELLIPTICAL), lobe.incident,
                              has_flag(FLAG_FRESNEL));
    /* the body shows through the mean surface's facet: 1 minus its Fresnel factor */
    float surface = has_flag(FLAG_FRESNEL) ? reflection_fresnel(lobe.incident, lobe.b.r) : 1.0;
    water = water_radiance(surface, lobe.b.l, lobe.b.alpha);
  }
  return vec3(clamp(whole.x, 0.0, 1.0), whole.y, fres);
}
