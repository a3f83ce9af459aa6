/* Twin of addon/core/optics.py: the exact Fresnel reflectance of water.  Needs:
 * WATER_INDEX (from Python). */

float fresnel_dielectric(float cos_theta)
{
  float c = clamp(cos_theta, 0.0, 1.0);
  float g = sqrt(WATER_INDEX * WATER_INDEX - 1.0 + c * c);
  float a = (g - c) / (g + c);
  float b = (c * (g + c) - 1.0) / (c * (g - c) + 1.0);
  return 0.5 * a * a * (1.0 + b * b);
}

/* optics.facet_fresnel: a facet facing away from the viewer reflects as the facet
 * turned over, at the angle |v . n|. */
float facet_fresnel(vec3 incident, vec3 normal)
{
  return fresnel_dielectric(abs(dot(incident, normal)));
}

float reflection_fresnel(vec3 incident, vec3 reflected)
{
  return fresnel_dielectric(min(0.5 * length(reflected - incident), 1.0)); /* no cancellation */
}
