/* Per-pixel antialiased glint.  The DATA variant writes the bake's passes;
 * the viewport variant writes premultiplied glint for additive blending. */

void main()
{
  PixelRay ray = pixel_rays(gl_FragCoord.xy);
#ifdef GLINT_DATA
  if (!ray.valid) {
    out_glint = vec4(0.0);
    out_data = vec4(0.0);
    return;
  }
  vec3 shade = shade_points(ray);
  out_glint = vec4(shade.x * shade.z * u_radiance.rgb, 1.0);
  out_data = vec4(shade.x, shade.y, shade.z, 1.0);
#else
  if (!ray.valid) {
    discard;
  }
  vec3 shade = shade_points(ray);
  out_glint = vec4(shade.x * shade.z * u_radiance.rgb, 0.0);
#endif
}
