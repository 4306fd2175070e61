/* Background pass: the world behind the geometry, as Cycles shows it with Film Transparent off.
 * The camera ray of the pixel (inverse view-projection, near to far plane) looks up the world's
 * equirectangular map with Blender's Environment Texture mapping, u = 0.5 − atan2(y, x)/2π,
 * v = 1 − acos(z)/π (v = 1: the zenith, the image's top row), times the world colour
 * (Background Color × Strength; with no map, the colour alone). Output: linear radiance, alpha 1. */
#define VEM_PI 3.14159265358979

void main()
{
  vec2 ndc = gl_FragCoord.xy / size * 2.0 - 1.0;
  vec4 a = inv_view_proj * vec4(ndc, -1.0, 1.0);
  vec4 b = inv_view_proj * vec4(ndc, 1.0, 1.0);
  vec3 d = normalize(b.xyz / b.w - a.xyz / a.w);
  vec3 c = tint.rgb;
  if (tint.w > 0.5) {
    float u = 0.5 - atan(d.y, d.x) / (2.0 * VEM_PI);
    float v = 1.0 - acos(clamp(d.z, -1.0, 1.0)) / VEM_PI;
    c *= textureLod(env, vec2(fract(u), v), 0.0).rgb;
  }
  frag = vec4(c, 1.0);
}
