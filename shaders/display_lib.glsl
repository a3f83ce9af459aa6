/* Twin of addon/core/display.py: the scene's view transform, read from the table
 * that Blender's own colour management filled (u_lut, a 3-D RGBA texture of
 * LUT_SIZE nodes an axis, red along x).  Each channel goes through the log
 * shaper, then the sampler's trilinear filter reads between node centres, as
 * display_transform does in numpy.  Needs: u_lut; LUT_SIZE, SHAPER_TOE,
 * SHAPER_MAX, SHAPER_SPAN and OVERLAY_GAMMA (emitted from the core by
 * render/source.py). */

vec3 lut_coordinate(vec3 radiance)
{
  vec3 v = clamp(radiance, 0.0, SHAPER_MAX);
  return log2(1.0 + v / SHAPER_TOE) / SHAPER_SPAN;
}

vec3 display_transform(vec3 radiance)
{
  float n = float(LUT_SIZE);
  return texture(u_lut, (lut_coordinate(radiance) * (n - 1.0) + 0.5) / n).rgb;
}

/* Blender shows a 3D view's overlay buffer as the 2.2 root of its decoded texels */
vec3 display_to_overlay(vec3 shown)
{
  return pow(max(shown, 0.0), vec3(OVERLAY_GAMMA));
}

vec3 srgb_to_linear(vec3 c)
{
  return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}
