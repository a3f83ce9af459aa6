/* Twin of addon/core/optics.py: Schlick's Fresnel of water.  Needs: WATER_F0 (from
 * Python). */

float fresnel_schlick(float cos_theta)
{
  float c = clamp(cos_theta, 0.0, 1.0);
  float m = 1.0 - c, m2 = m * m;
  return WATER_F0 + (1.0 - WATER_F0) * (m2 * m2 * m);
}

/* method.facet_fresnel: a facet facing away from the viewer reflects as the facet
 * turned over, at the angle |v . n|. */
float facet_fresnel(vec3 incident, vec3 normal)
{
  return fresnel_schlick(abs(dot(incident, normal)));
}

float reflection_fresnel(vec3 incident, vec3 reflected)
{
  return fresnel_schlick(min(0.5 * length(reflected - incident), 1.0)); /* no cancellation */
}
