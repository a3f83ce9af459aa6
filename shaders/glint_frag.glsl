/* Per-pixel antialiased glint.  The DATA variant writes the bake's passes;
 * the viewport variant writes the combined water (opaque, FLAG_COMBINED) or
 * the glint alone, premultiplied for additive blending. */

void main()
{
  PixelRay ray = pixel_rays(gl_FragCoord.xy);
#ifdef GLINT_DATA
  if (!ray.valid) {
    out_glint = vec4(0.0);
    out_data = vec4(0.0);
    out_env = vec4(0.0);
    out_water = vec4(0.0);
    return;
  }
  vec3 env, water;
  vec3 shade = shade_points(ray, gl_FragCoord.xy, env, water);
  out_glint = vec4(shade.x * shade.z * u_radiance.rgb, 1.0);
  out_data = vec4(shade.x, shade.y, shade.z, 1.0);
  out_env = vec4(env, 1.0);
  out_water = vec4(water, 1.0);
#else
  if (!ray.valid) {
    discard;
  }
  vec3 env, water;
  vec3 shade = shade_points(ray, gl_FragCoord.xy, env, water);
  vec3 glint = shade.x * shade.z * u_radiance.rgb;
  out_glint = has_flag(FLAG_COMBINED) ? vec4(glint + env + water, 1.0) : vec4(glint, 0.0);
#endif
}
