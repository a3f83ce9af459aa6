/* Per-pixel antialiased glint.  The DATA variant writes the bake's passes in
 * scene-linear radiance.  The viewport variant draws into Blender's overlay
 * buffer, which holds display-space colour and the overlays already drawn (the
 * grid, outlines, wires, the 3D cursor): it shows the water through the scene's
 * view transform (display_transform) and composites it under those overlays,
 * premultiplied, from their copy in u_under.  The combined water is opaque; the
 * glint alone covers the scene by its displayed brightness. */

void main()
{
#ifdef GLINT_DATA
  if (has_flag(FLAG_JITTER)) { /* the supersampler's passes: their own samples per pixel */
    vec3 env, water;
    vec4 sum = jittered_coverage(gl_FragCoord.xy, env, water);
    out_glint = vec4(sum.y * u_radiance.rgb, sum.w);
    out_data = vec4(sum.x, 0.0, sum.z, u_sample.x);
    out_env = vec4(env, u_sample.x);
    out_water = vec4(water, u_sample.x);
    return;
  }
#endif
#ifdef GLINT_DATA
  /* the ocean's share of the pixel (its alpha), and its passes premultiplied by it; a
   * pixel covered in part whose centre lies outside is shaded nearer in (method.render) */
  vec2 pixel = gl_FragCoord.xy;
  RayFrame frame = ray_frame(pixel);
  vec3 ocean = ocean_coverage(frame);
  PixelRay ray = pixel_rays_of(frame);
  bool inside = ray.valid && in_extent(ray.hit.xy);
  if (ocean.x > 0.0 && !inside) {
    pixel += ocean.yz;
    ray = pixel_rays(pixel);
    inside = ray.valid && in_extent(ray.hit.xy);
  }
  if (ocean.x <= 0.0 || !inside) {
    out_glint = vec4(0.0);
    out_data = vec4(0.0);
    out_env = vec4(0.0);
    out_water = vec4(0.0);
    return;
  }
  with_start(ray, pixel);
  vec3 env, water;
  vec3 shade = shade_points(ray, pixel, env, water);
  float share = ocean.x;
  out_glint = vec4(share * shade.x * shade.z * u_radiance.rgb, share);
  out_data = vec4(share * shade.x, shade.y, shade.z, 1.0);
  out_env = vec4(share * env, 1.0);
  out_water = vec4(share * water, 1.0);
#else
  PixelRay ray = pixel_rays(gl_FragCoord.xy);
  if (!ray.valid) {
    discard;
  }
  vec3 env, water;
  vec3 shade = shade_points(ray, gl_FragCoord.xy, env, water);
  vec3 glint = shade.x * shade.z * u_radiance.rgb;
  vec4 shown;
  if (has_flag(FLAG_COMBINED)) {
    shown = vec4(display_transform(glint + env + water), 1.0);
  }
  else {
    vec3 added = max(display_transform(glint) - display_transform(vec3(0.0)), 0.0);
    shown = vec4(added, max(added.r, max(added.g, added.b)));
  }
  vec4 under = texelFetch(u_under, ivec2(gl_FragCoord.xy), 0);
#ifdef GLINT_SRGB_TARGET
  /* a 3D view's overlay buffer: an sRGB-encoded texture (read back encoded, in u_under;
   * blended in linear values) that Blender shows as the 2.2 root of its contents */
  shown.rgb = display_to_overlay(shown.rgb);
  under.rgb = srgb_to_linear(under.rgb);
#endif
  out_glint = under + shown * (1.0 - under.a);
#endif
}
