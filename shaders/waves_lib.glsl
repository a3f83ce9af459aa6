#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Twin of addon/core/waves.py.  Needs: the wave block u_wavebuf or the texture u_waves
 * (WAVES_IN_TEXTURE), u_wave_count.
 *
 * Per wave, in the loop's order (increasing wavenumber when waves are culled),
 * renderer.pack_waves gives two rows:
 *   wave: (k.x, k.y, amplitude, phase0)
 *   turn: (tan(d / 2), tan(d' / 2), omega, tan(d'' / 2))
 * from the uniform block u_wavebuf (or, past shader.WAVE_SLOTS_MAX waves, rows 0
 * and 1 of the texture u_waves, WAVES_IN_TEXTURE).  d = omega (t_b - t_a) is the
 * phase a wave advances over the shutter: the start's cosine is the end's turned
 * by d (wave_turn), not a second cosine; the inner ends' by d' and d'' (FLAG_SPLIT:
 * d' = d / 2 at the middle; FLAG_SPLIT3: d' = 2 d / 3 and d'' = d / 3 at the thirds).
 * Row 2 of u_waves holds the suffix covariance rdf.aliasing_suffix (xx, xy, yy),
 * read once at a pixel's cut.
 * phase0 is fold_phases(): k . x0 - omega t_ref + phi reduced mod 2 pi in
 * float64 on the CPU, so float32 here only sees local positions and times.
 */

vec3 surface_normal(vec2 slopes)
{
  return normalize(vec3(-slopes, 1.0));
}

void wave_fetch(int i, out vec2 k, out float omega, out float amplitude, out float phase0,
                out vec4 turn)
{
#ifdef WAVES_IN_TEXTURE
  vec4 a = texelFetch(u_waves, ivec2(i, 0), 0);
  turn = texelFetch(u_waves, ivec2(i, 1), 0);
#else
  vec4 a = u_wavebuf.wave[i];
  turn = u_wavebuf.turn[i];
#endif
  k = a.xy;
  amplitude = a.z;
  phase0 = a.w;
  omega = turn.z;
}

mat2 wave_suffix(int i)
{
  vec3 s = texelFetch(u_waves, ivec2(i, 2), 0).xyz;
  return mat2(s.x, s.y, s.y, s.z);
}

/* cos(phase + d) from cos and sin of phase and the wave's turn t = tan(d / 2):
 * cos d = (1 - t^2) / (1 + t^2), sin d = 2 t / (1 + t^2) (one float read, not two). */
/* cos(phase + d) from cos and sin of the phase and t = tan(d / 2). */
float wave_turn_by(float cos_phase, float sin_phase, float t)
{
  float t2 = t * t;
  return (cos_phase * (1.0 - t2) - 2.0 * t * sin_phase) / (1.0 + t2);
}

float wave_turn(float cos_phase, float sin_phase, vec4 turn)
{
  return wave_turn_by(cos_phase, sin_phase, turn.x);
}

float local_phase(vec2 k, float omega, float phase0, vec2 xy, float t)
{
  return k.x * xy.x + k.y * xy.y - omega * t + phase0;
}

/* Height of the displaced surface: waves the vertex grid (spacing cell)
 * resolves, faded out at its Nyquist limit like the per-pixel band split. */
float wave_height(vec2 xy, float t, float cell)
{
  float h = 0.0;
  for (int i = 0; i < u_wave_count; i++) {
    vec2 k;
    float omega, amplitude, phase0;
    vec4 turn;
    wave_fetch(i, k, omega, amplitude, phase0, turn);
    float weight = 1.0 - smoothstep(0.15, 0.3, cell * length(k) / (2.0 * M_PI));
    h += weight * amplitude * sin(local_phase(k, omega, phase0, xy, t));
  }
  return h;
}
