/* Illumination pass (paper 4.1, 4.2, 5.2): walk the TexL row of the normal's region (set H:
 * diffuse, and specular outside the cone C) and, for glossy materials, the row of the reflected
 * vector's region (set L: specular inside C), with PCF shadow-map visibility from the atlas.
 * Mirrors core/preview_reference/render.py. Output: linear HDR radiance, alpha 1. */
#define VEM_PI 3.14159265358979

float vem_visibility(int k, vec3 d, vec3 p, float ndl)
{
  vec4 q = vem.shadow_proj * vem_look_at(d, vem.scene.xyz, vem.scene.w) * vec4(p, 1.0);
  vec2 uv = q.xy * 0.5 + 0.5;
  float nl = clamp(ndl, 1e-3, 1.0);
  float tanv = min(sqrt(1.0 - nl * nl) / nl, 10.0);
  float depth = q.z * 0.5 + 0.5 - (vem.bias.x + vem.bias.y * tanv) / float(vem.shadow.y);
  if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || depth > 1.0) {
    return 1.0;
  }
  ivec2 t = clamp(ivec2(floor(uv * float(vem.shadow.y))), ivec2(0), ivec2(vem.shadow.y - 1));
  ivec2 tile = ivec2(k % vem.shadow.x, k / vem.shadow.x) * vem.shadow.y;
  float lit = 0.0;
  for (int dy = -vem.shadow.z; dy <= vem.shadow.z; dy++) {
    for (int dx = -vem.shadow.z; dx <= vem.shadow.z; dx++) {
      ivec2 s = clamp(t + ivec2(dx, dy), ivec2(0), ivec2(vem.shadow.y - 1)) + tile;
      lit += (depth <= texelFetch(atlas, s, 0).r) ? 1.0 : 0.0;
    }
  }
  float taps = float((2 * vem.shadow.z + 1) * (2 * vem.shadow.z + 1));
  return lit / taps;
}

float vem_cone_weight(float c)
{
  if (vem.flags.y == 0) {
    return c >= vem.bias.z ? 1.0 : 0.0;
  }
  float t = clamp((c - vem.bias.z) / (vem.bias.w - vem.bias.z), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

float vem_phong(float c)
{
  return (v_shin + 2.0) / (2.0 * VEM_PI) * pow(max(c, 0.0), v_shin);
}

void main()
{
  vec3 n = normalize(v_nrm);
  vec3 v = (vem.cam_pos.w > 0.5) ? -vem.cam_fwd.xyz : normalize(vem.cam_pos.xyz - v_pos);
  if (dot(n, v) < 0.0) {
    n = -n;
  }
  vec3 r = 2.0 * dot(n, v) * n - v;
  bool spec = max(v_ks.r, max(v_ks.g, v_ks.b)) > 0.0;
  bool glossy = spec && (vem.flags.x != 0);
  int reg = (vem.lut.z != 0) ? vem_region_lookup(lut_h, vem.lut.x, n) : 0;
  int cnt = int(texelFetch(tex_h, ivec2(0, reg), 0).r + 0.5);
  vec3 dsum = vec3(0.0);
  vec3 ssum = vec3(0.0);
  for (int e = 0; e < cnt; e++) {
    vec4 a = texelFetch(tex_h, ivec2(1 + 2 * e, reg), 0);
    float ndl = dot(n, a.xyz);
    if (ndl <= 0.0) {
      continue;
    }
    vec3 c = texelFetch(tex_h, ivec2(2 + 2 * e, reg), 0).rgb;
    float vis = (a.w >= 0.0) ? vem_visibility(int(a.w + 0.5), a.xyz, v_pos, ndl) : 1.0;
    vec3 contrib = c * (ndl * vis);
    dsum += contrib;
    if (spec) {
      float cr = dot(r, a.xyz);
      float w = glossy ? vem_cone_weight(cr) : 0.0;
      ssum += ((1.0 - w) * vem_phong(cr)) * contrib;
    }
  }
  if (glossy) {
    int rl = (vem.lut.w != 0) ? vem_region_lookup(lut_l, vem.lut.y, r) : 0;
    int cl = int(texelFetch(tex_l, ivec2(0, rl), 0).r + 0.5);
    for (int e = 0; e < cl; e++) {
      vec4 a = texelFetch(tex_l, ivec2(1 + 2 * e, rl), 0);
      float cr = dot(r, a.xyz);
      float w = vem_cone_weight(cr);
      float ndl = dot(n, a.xyz);
      if (w <= 0.0 || ndl <= 0.0) {
        continue;
      }
      vec3 c = texelFetch(tex_l, ivec2(2 + 2 * e, rl), 0).rgb;
      float vis = 1.0;
      if (a.w >= 0.0) {
        int k = int(a.w + 0.5);
        vec3 sd = texelFetch(shadow_dirs, ivec2(k, 0), 0).xyz;
        vis = vem_visibility(k, sd, v_pos, dot(n, sd));
      }
      ssum += (w * vem_phong(cr) * ndl * vis) * c;
    }
  }
  frag = vec4(v_kd / VEM_PI * dsum + v_ks * ssum, 1.0);
}
