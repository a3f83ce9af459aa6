/* The ocean's surface: its local plane, or a grid displaced by the waves the
 * grid resolves when u_band.w (displacement) > 0.  The shading is always that
 * of the plane (the core's model): displacement moves where the glint is drawn,
 * not what it is.
 *
 * The data variant of a flat surface covers the whole target instead (frame.covers_screen):
 * each fragment finds the ocean's share of its pixel (ocean_coverage).
 *
 * The surface lies on the object's own mesh, which Blender has drawn into the
 * depth buffer from its own float matrices: without a nudge towards the camera
 * the two would z-fight.  The nudge is DEPTH_NUDGE_ULPS steps of a 24-bit depth
 * buffer (2 / 2^24 in NDC each), about the rounding of the two transforms.  A
 * constant NDC step is a distance that grows as depth^2 / clip_start (at 300 m
 * and clip_start 1 cm, 0.5 m a step), but what it hides of an object standing in
 * the water is only where the water behind that object is within the nudge:
 * a height of about nudge * camera height / distance (a few cm at 300 m). */

#define DEPTH_NUDGE_ULPS 4.0

void main()
{
#ifdef GLINT_DATA
  if (u_grid.x == 0.0) { /* frame.covers_screen: the fragments find the ocean's edges */
    gl_Position = vec4(pos, 0.0, 1.0);
    return;
  }
#endif
  vec3 p = vec3(pos, 0.0);
  if (u_band.w > 0.0 && u_grid.x > 0.0 && u_wave_count > 0) {
    p.z = u_band.w * wave_height(pos, u_times.y, u_grid.x);
  }
  gl_Position = u_mvp * vec4(p, 1.0);
  gl_Position.z -= DEPTH_NUDGE_ULPS * (2.0 / 16777216.0) * gl_Position.w;
}
