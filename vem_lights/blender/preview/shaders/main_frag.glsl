/* Illumination pass (paper 4.1, 4.2, 5.2): walk the TexL row of the normal's region (set H:
 * diffuse, and specular outside the cone C) and, for glossy materials, the row of the reflected
 * vector's region (set L: specular inside C), with PCF shadow-map visibility from the atlas.
 * Mirrors vem_eval/preview_oracle/render.py. Output: linear HDR radiance, alpha 1. */
#define VEM_PI 3.14159265358979

/* Lit fraction of the (2m+1)² taps of tile `tile` around texel t, tap (dx, dy) at texel
 * t + o, o = round((dx, dy) * step), for a receiver at window depth `depth` whose own plane
 * changes depth by grad texels per texel: a tap o texels away compares depth + o·grad / T
 * (receiver-plane depth, so a wide filter does not shadow a receiver with itself). */
float vem_taps_lit(ivec2 tile, ivec2 t, int m, float step, float depth, vec2 grad)
{
  int res = vem.shadow.y;
  float lit = 0.0;
  for (int dy = -m; dy <= m; dy++) {
    for (int dx = -m; dx <= m; dx++) {
      ivec2 o = ivec2(floor(vec2(float(dx), float(dy)) * step + 0.5));
      ivec2 s = clamp(t + o, ivec2(0), ivec2(res - 1)) + tile;
      float d = depth + dot(vec2(o), grad) / float(res);
      lit += (d <= texelFetch(atlas, s, 0).r) ? 1.0 : 0.0;
    }
  }
  return lit / float((2 * m + 1) * (2 * m + 1));
}

/* Visibility of p (shading normal n) for shadow map k: the map's direction and tan(angular
 * radius) come from shadow_dirs. Receiver moved along n by the normal bias × sin(incidence),
 * depth biased by (const + slope · tan(incidence)) texels. Where the map's direction is below
 * the receiver's horizon (a wide Sun lights it with the part of its disc above), the map says
 * nothing: unshadowed; the shadow fades in over N·L < soft.z, where tan(incidence) passes the
 * slope bias's clamp and no bias tells a receiver from itself (acne on grazing planes). A Sun with an angle gets PCSS: a
 * blocker search over the widest penumbra it can have from here, then taps spread over the
 * penumbra (blocker-to-receiver depth × T × tan(radius) texels). Mirrors render.visibility. */
float vem_visibility(int k, vec3 p, vec3 n)
{
  vec4 sd = texelFetch(shadow_dirs, ivec2(k, 0), 0);
  int res = vem.shadow.y;
  float texel = 2.0 * vem.scene.w / float(res);
  float ndl = dot(n, sd.xyz);
  if (ndl <= 0.0) {
    return 1.0;
  }
  float nl = clamp(ndl, 1e-3, 1.0);
  float fade = clamp(ndl / vem.soft.z, 0.0, 1.0);
  float sinv = sqrt(1.0 - nl * nl);
  float tanv = min(sinv / nl, 10.0);
  vec3 po = p + n * (vem.soft.x * texel * sinv);
  mat4 view = vem_look_at(sd.xyz, vem.scene.xyz, vem.scene.w);
  vec4 q = vem.shadow_proj * view * vec4(po, 1.0);
  vec2 uv = q.xy * 0.5 + 0.5;
  float depth = q.z * 0.5 + 0.5 - (vem.bias.x + vem.bias.y * tanv) / float(res);
  if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || depth > 1.0) {
    return 1.0;
  }
  ivec2 t = clamp(ivec2(floor(uv * float(res))), ivec2(0), ivec2(res - 1));
  ivec2 tile = ivec2(k % vem.shadow.x, k / vem.shadow.x) * res;
  int pcf = vem.shadow.z;
  /* Depth of the receiver's tangent plane per texel along the map's s and u axes (rows 0, 1
   * of the view): (N·s, N·u)/(N·d), at most the slope bias's tan. */
  vec2 grad = vec2(dot(n, vec3(view[0][0], view[1][0], view[2][0])),
                   dot(n, vec3(view[0][1], view[1][1], view[2][1]))) / nl;
  grad *= min(1.0, 10.0 / max(length(grad), 1e-6));
  if (vem.shadow.w == 0 || sd.w <= 0.0) {
    return mix(1.0, vem_taps_lit(tile, t, pcf, 1.0, depth, grad), fade);
  }
  int m = max(pcf, 2);
  float search = min(depth * float(res) * sd.w, vem.soft.y);
  float bsum = 0.0;
  float bcount = 0.0;
  for (int dy = -m; dy <= m; dy++) {
    for (int dx = -m; dx <= m; dx++) {
      ivec2 o = ivec2(floor(vec2(float(dx), float(dy)) * (search / float(m)) + 0.5));
      float z = texelFetch(atlas, clamp(t + o, ivec2(0), ivec2(res - 1)) + tile, 0).r;
      if (z < depth + dot(vec2(o), grad) / float(res)) {
        bsum += z;
        bcount += 1.0;
      }
    }
  }
  if (bcount == 0.0) {
    return 1.0;
  }
  float pen = clamp((depth - bsum / bcount) * float(res) * sd.w, float(pcf), vem.soft.y);
  return mix(1.0, vem_taps_lit(tile, t, m, pen / float(m), depth, grad), fade);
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

/* Irradiance of a Blender Sun per unit Strength at cos θ from its direction: uniform radiance
 * over a disc of angular radius a (s2 = sin²a), clipped by the horizon (Snyder 1996; Lagarde &
 * de Rousiers 2014 eq. 21) over π sin²a; s2 = 0: max(cos θ, 0). Mirrors regions.cap_cosine. */
float vem_cap_cosine(float c, float s2)
{
  float sa = sqrt(s2);
  if (s2 <= 0.0 || c >= sa) {
    return max(c, 0.0);
  }
  if (c <= -sa) {
    return 0.0;
  }
  float st = sqrt(max(1.0 - c * c, 1e-12));
  float x = sqrt(max(1.0 / s2 - 1.0, 0.0));
  float y = clamp(-x * c / st, -1.0, 1.0);
  float sty = st * sqrt(1.0 - y * y);
  float ill = (c * acos(y) - x * sty) * s2 + atan(sty, x);
  return max(ill, 0.0) / (VEM_PI * s2);
}

/* Schlick's Fresnel of the specular layer (ks at normal incidence) at cos u. */
vec3 vem_fresnel(float u)
{
  float f = pow(clamp(1.0 - u, 0.0, 1.0), 5.0);
  return v_ks + (vec3(1.0) - v_ks) * f;
}

void main()
{
  vec3 n = normalize(v_nrm);
  vec3 v = (vem.cam_pos.w > 0.5) ? -vem.cam_fwd.xyz : normalize(vem.cam_pos.xyz - v_pos);
  if (!gl_FrontFacing) {   /* back faces from the side the camera sees (render.gbuffer) */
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
    vec4 c = texelFetch(tex_h, ivec2(2 + 2 * e, reg), 0);
    float irr = vem_cap_cosine(dot(n, a.xyz), c.w);
    if (irr <= 0.0) {
      continue;
    }
    float vis = (a.w >= 0.0) ? vem_visibility(int(a.w + 0.5), v_pos, n) : 1.0;
    vec3 contrib = c.rgb * (irr * vis);
    dsum += contrib;
    if (spec) {
      float cr = dot(r, a.xyz);
      float w = glossy ? vem_cone_weight(cr) : 0.0;
      ssum += vem_fresnel(dot(v, normalize(v + a.xyz))) * ((1.0 - w) * vem_phong(cr)) * contrib;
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
      float vis = (a.w >= 0.0) ? vem_visibility(int(a.w + 0.5), v_pos, n) : 1.0;
      ssum += vem_fresnel(dot(v, normalize(v + a.xyz))) * (w * vem_phong(cr) * ndl * vis) * c;
    }
  }
  /* The diffuse under the specular layer keeps what the layer does not reflect (Principled). */
  float fd = spec ? dot(vem_fresnel(dot(n, v)), vec3(0.2126, 0.7152, 0.0722)) : 0.0;
  frag = vec4(v_kd * (1.0 - fd) / VEM_PI * dsum + ssum, 1.0);
}
