/* Twin of addon/core/arc.py: the non-aliasing band's exact arc integral.  Needs:
 * ZERO_ARC (from Python) and geometry_lib (precise_asin). */

vec3 perpendicular(vec3 v)
{
  float sign_z = v.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (sign_z + v.z);
  float b = v.x * v.y * a;
  return vec3(1.0 + sign_z * v.x * v.x * a, sign_z * b, -sign_z * v.x);
}

/* arc.arc_from_endpoints.  r0 x (r1 - r0), not r0 x r1: the same vector, but of a short
 * arc float32's cross product of two nearly equal vectors keeps little but its
 * rounding, while r1 - r0 is exact there.  Measured on the grazing sun split at the
 * shutter's middle: far pixels' half-arcs had coverage 0.011 in the GLSL against 5e-5
 * in numpy; with the difference, the twins agree within 4e-4 of the peak. */
void arc_from_endpoints(vec3 r0, vec3 r1, out vec3 axis, out float theta)
{
  vec3 c = cross(r0, r1 - r0);
  float s = length(c);
  theta = atan(s, dot(r0, r1));
  bool tiny = s <= 1e-12 * max(1.0, abs(theta));
  axis = tiny ? perpendicular(r0) : c / s;
}

vec3 rotate_about(vec3 v, vec3 axis, float angle)
{
  float c = cos(angle), s = sin(angle);
  return v * c + cross(axis, v) * s + axis * dot(axis, v) * (1.0 - c);
}

/* arc.relative_to_light: rotate_about by the angle from light1 to light0, its cosine and
 * sine read off the dot and cross products, not through an atan, a cosine and a sine
 * and back.  Both are divided by the
 * vectors' lengths' product: llvmpipe's normalize is not exact, and an unnormalised
 * cosine scaled r1 off the sphere (the twins then differed by up to 0.037 in coverage).
 * Where the cross product vanishes it is the identity, or a half turn about
 * perpendicular(light1) for opposite lights, the axis arc_from_endpoints takes. */
vec3 relative_to_light(vec3 r1, vec3 light0, vec3 light1)
{
  vec3 c = cross(light1, light0);
  float s = length(c), co = dot(light1, light0);
  float len = length(vec2(s, co));
  vec3 axis = s > 0.0 ? c / s : perpendicular(light1);
  s /= len;
  co /= len;
  return r1 * co + cross(axis, r1) * s + axis * dot(axis, r1) * (1.0 - co);
}

void arc_light_frame(vec3 r0, vec3 axis, vec3 light, out float phi_l, out float d)
{
  vec3 e2 = cross(axis, r0);
  phi_l = atan(dot(e2, light), dot(r0, light));
  d = dot(axis, light);
}

float cone_half_width(float d, float alpha)
{
  float sin_a = sin(alpha);
  return atan(sqrt(max(sin_a * sin_a - d * d, 0.0)), cos(alpha));
}

float interval_overlap(float len, float centre, float half_width)
{
  float total = 0.0;
  for (int m = -1; m <= 1; m++) {
    float lo = max(0.0, centre - half_width + 2.0 * M_PI * float(m));
    float hi = min(len, centre + half_width + 2.0 * M_PI * float(m));
    total += max(hi - lo, 0.0);
  }
  return total;
}

/* No early return for a zero arc: a select at the end, so that the arc's light frame,
 * computed first on every path, is the one arc_coordinates uses after it (the compiler
 * merges the two; llvmpipe runs both sides of a branch anyway). */
float arc_fraction(vec3 r0, vec3 axis, float theta, vec3 light, float alpha)
{
  float phi_l, d;
  arc_light_frame(r0, axis, light, phi_l, d);
  float beta = cone_half_width(d, alpha);
  float turns = floor(theta / (2.0 * M_PI));
  float rest = theta - turns * 2.0 * M_PI;
  float covered = turns * min(2.0 * beta, 2.0 * M_PI) + interval_overlap(rest, phi_l, beta);
  float point = dot(r0, light) >= cos(alpha) ? 1.0 : 0.0;
  /* min: rounding of a light covering the arc gives 1 + 1 ulp */
  return theta > ZERO_ARC ? min(covered / max(theta, ZERO_ARC), 1.0) : point;
}

/* arc.above_horizon: the angles a <= b along the arc between which it lies above the
 * horizon (z > 0), the half circle about psi; a = b where it lies wholly below. */
void above_horizon(vec3 r0, vec3 axis, float theta, out float a, out float b)
{
  vec3 e2 = cross(axis, r0);
  float psi = atan(e2.z, r0.z);
  a = 0.0;
  b = 0.0;
  for (int m = -1; m <= 1; m++) {
    float lo = max(0.0, psi - 0.5 * M_PI + 2.0 * M_PI * float(m));
    float hi = min(theta, psi + 0.5 * M_PI + 2.0 * M_PI * float(m));
    if (hi > lo) {
      a = lo;
      b = hi;
    }
  }
}

/* arc.visible_arc_fraction: arc_fraction of the arc's part above the horizon. */
float visible_arc_fraction(vec3 r0, vec3 axis, float theta, vec3 light, float alpha)
{
  float a, b;
  above_horizon(r0, axis, theta, a, b);
  /* a point has a, b within ZERO_ARC of 0: the part is the point, counted above it */
  float share = theta > ZERO_ARC ? (b - a) / theta : (r0.z > 0.0 ? 1.0 : 0.0);
  return arc_fraction(rotate_about(r0, axis, a), axis, b - a, light, alpha) * share;
}

vec3 arc_foot(vec3 r0, vec3 axis, vec3 light)
{
  vec3 p = light - dot(light, axis) * axis;
  float len = length(p);
  return len > 1e-12 ? p / len : r0;
}

void arc_coordinates(vec3 r0, vec3 axis, float theta, vec3 light,
                     out float h, out float u0, out float u1)
{
  float phi_l, d;
  arc_light_frame(r0, axis, light, phi_l, d);
  phi_l += 2.0 * M_PI * round((0.5 * theta - phi_l) / (2.0 * M_PI));
  h = precise_asin(clamp(d, -1.0, 1.0));
  u0 = -phi_l;
  u1 = theta - phi_l;
}

/* The arc's end (u, -h) on the light's azimuthal equidistant map: its direction from the
 * light's centre kept, its distance the true angle c, cos c = cos h cos u, taken from
 * q = sin^2(c / 2) (arc.equidistant_ends: why) as an arctangent: llvmpipe's asin is
 * good to 4e-4 only, its atan to 1.8e-5 (median 1.3e-6; measured with a probe). */
vec2 equidistant_end(float h, float u)
{
  float a = sin(0.5 * h), b = sin(0.5 * u);
  a *= a;
  b *= b;
  float q = clamp(a + b - 2.0 * a * b, 0.0, 1.0);
  float c = 2.0 * atan(sqrt(q), sqrt(1.0 - q));
  float planar = length(vec2(u, h));
  return vec2(u, -h) * (planar > 1e-12 ? c / planar : 1.0);
}

void equidistant_ends(float h, float u0, float u1, out vec2 p0, out vec2 p1)
{
  p0 = equidistant_end(h, u0);
  p1 = equidistant_end(h, u1);
}
