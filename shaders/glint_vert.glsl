/* The ocean's surface: its local plane, or a grid displaced by the waves the
 * grid resolves when u_band.w (displacement) > 0, nudged towards the camera
 * in depth so the object's own mesh underneath never z-fights with it.  The
 * shading is always that of the plane (the core's model): displacement moves
 * where the glint is drawn, not what it is. */

void main()
{
  vec3 p = vec3(pos, 0.0);
  if (u_band.w > 0.0 && u_grid.x > 0.0 && u_wave_count > 0) {
    p.z = u_band.w * wave_height(pos, u_times.y, u_grid.x);
  }
  gl_Position = u_mvp * vec4(p, 1.0);
  gl_Position.z -= 2e-5 * gl_Position.w;
}
