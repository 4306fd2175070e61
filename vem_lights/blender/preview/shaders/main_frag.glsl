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

/* Unpolarised Fresnel reflectance of a dielectric of relative IOR eta at cos c. Mirrors
 * brdf.fresnel_dielectric. */
float vem_fresnel_dielectric(float c, float eta)
{
  c = clamp(c, 0.0, 1.0);
  float g = sqrt(max(eta * eta - 1.0 + c * c, 0.0));
  float a = (g - c) / max(g + c, 1e-12);
  float b = (c * (g + c) - 1.0) / max(c * (g - c) + 1.0, 1e-12);
  return 0.5 * a * a * (1.0 + b * b);
}

/* Fresnel of the specular layers at cos u: Schlick's of ks, the dielectric's part (weight
 * 1 − metallic, f0 = v_gloss.y) its real Fresnel at η(f0). Mirrors brdf.fresnel. */
vec3 vem_fresnel(float u)
{
  float x = pow(clamp(1.0 - u, 0.0, 1.0), 5.0);
  float f0 = v_gloss.y;
  vec3 sch = v_ks + (vec3(1.0) - v_ks) * x;
  float real = 0.0;
  if (f0 > 0.0) {
    float s = sqrt(min(f0, 0.999999));
    real = vem_fresnel_dielectric(u, (1.0 + s) / (1.0 - s));
  }
  return sch + vec3((1.0 - v_gloss.z) * (real - (f0 + (1.0 - f0) * x)));
}

float vem_lambda(float c, float a2)
{
  c = clamp(c, 1e-6, 1.0);
  return 0.5 * (sqrt(1.0 + a2 * (1.0 - c * c) / (c * c)) - 1.0);
}

/* F D' G / (4 cos_v) of one part (direction l, D widened to α'² = a2w), 0 below the horizon. */
vec3 vem_spec_part(vec3 n, vec3 v, vec3 l, float a2, float a2w, float cv, float lv)
{
  float cl = dot(n, l);
  if (cl <= 0.0) {
    return vec3(0.0);
  }
  vec3 h = normalize(v + l);
  float ch = dot(n, h);
  float q = 1.0 + (a2w - 1.0) * ch * ch;
  float dd = a2w / (VEM_PI * q * q);
  float g = 1.0 / (1.0 + vem_lambda(cl, a2) + lv);
  return vem_fresnel(dot(v, h)) * (dd * g / (4.0 * cv));
}

/* Specular reflection f·cos θ_l of a Sun of unit irradiance, direction d, sin² of its angular
 * radius s2 (GGX, height-correlated Smith, the layers' Fresnel at v·h), D widened over a
 * part's radius ρ: α'² = α² + ¼ tan²ρ. A disc that does not resolve the lobe (¼ tan² radius >
 * α²/16, brdf.RESOLVE) is cut into the equal-area parts of disc_parts.py: the centre and rings
 * i = 1 … R of 6i sectors, R the fewest (≤ VEM_MAX_RINGS) whose centre part resolves it; each part is the Sun of
 * its moments (direction β from d, radius r, Strength fraction w). Mirrors brdf.spec_disc. */
#define VEM_MAX_RINGS 3
vec3 vem_spec_disc(vec3 n, vec3 v, vec3 d, float s2)
{
  float cv = dot(n, v);
  if (cv <= 0.0) {
    return vec3(0.0);
  }
  float a2 = v_gloss.x * v_gloss.x;
  float lv = vem_lambda(cv, a2);
  float half_a = asin(sqrt(clamp(s2, 0.0, 1.0)));
  float t2 = s2 / max(1.0 - s2, 1e-6);
  if (0.25 * t2 <= 0.0625 * a2) {
    return vem_spec_part(n, v, d, a2, min(a2 + 0.25 * t2, 1.0), cv, lv);
  }
  float oc = 1.0 - cos(half_a);
  int rings = VEM_MAX_RINGS;
  for (int k = 1; k < VEM_MAX_RINGS; k++) {
    float rc = acos(1.0 - oc / float(1 + 3 * k * (k + 1)));
    float tr = tan(min(rc, 1.5));
    if (0.25 * tr * tr <= 0.0625 * a2) {
      rings = k;
      break;
    }
  }
  float total = float(1 + 3 * rings * (rings + 1));
  vec3 up = abs(d.z) < 0.9 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
  vec3 t = normalize(cross(d, up));
  vec3 b = cross(d, t);
  float sin2a = max(s2, 1e-12);
  /* the centre part: a disc of radius θ1, Strength fraction sin²θ1 / sin²a */
  float th0 = acos(1.0 - oc / total);
  float tc = tan(min(th0, 1.5));
  float st0 = sin(th0);
  vec3 sum = vem_spec_part(n, v, d, a2, min(a2 + 0.25 * tc * tc, 1.0), cv, lv) * (st0 * st0 / sin2a);
  for (int i = 1; i <= rings; i++) {
    float th1 = acos(clamp(1.0 - oc * float(1 + 3 * i * (i + 1)) / total, -1.0, 1.0));
    int c = 6 * i;
    float delta = 2.0 * VEM_PI / float(c);
    float omega = (cos(th0) - cos(th1)) * delta;
    float m_perp = 0.5 * ((th1 - th0) - cos(th0 + th1) * sin(th1 - th0)) * 2.0 * sin(0.5 * delta);
    float s0 = sin(th0);
    float s1 = sin(th1);
    float m_z = (s1 * s1 - s0 * s0) * 0.5 * delta;
    float m = sqrt(m_perp * m_perp + m_z * m_z);
    float beta = atan(m_perp, m_z);
    float r = acos(clamp(2.0 * m / max(omega, 1e-30) - 1.0, -1.0, 1.0));
    float tr = tan(min(r, 1.5));
    float a2w = min(a2 + 0.25 * tr * tr, 1.0);
    float w = m / (VEM_PI * sin2a);
    for (int j = 0; j < c; j++) {
      float ph = 2.0 * VEM_PI * float(j) / float(c) + VEM_PI * float(i - 1) / float(c);
      vec3 l = cos(beta) * d + sin(beta) * (cos(ph) * t + sin(ph) * b);
      sum += vem_spec_part(n, v, l, a2, a2w, cv, lv) * w;
    }
    th0 = th1;
  }
  return sum;
}

/* (E, a) at μ_v for the fragment's material: GGX's single-scattering albedo at F = 1 and the
 * dielectric layer's albedo, bilinear between the table's texel centres (column μ, row
 * roughness = √α), piecewise linear in f0 over the knots 0, 0.04, 0.12, 0.36, 1 (a = 0, the
 * three channels, E). Mirrors brdf.albedo_lookup. */
vec2 vem_albedo(float mu)
{
  int res = textureSize(albedo_lut, 0).x;
  float x = clamp(mu * float(res) - 0.5, 0.0, float(res - 1));
  float y = clamp(sqrt(v_gloss.x) * float(res) - 0.5, 0.0, float(res - 1));
  int x0 = min(int(floor(x)), res - 2);
  int y0 = min(int(floor(y)), res - 2);
  float fx = x - float(x0);
  float fy = y - float(y0);
  vec4 c = mix(mix(texelFetch(albedo_lut, ivec2(x0, y0), 0), texelFetch(albedo_lut, ivec2(x0 + 1, y0), 0), fx),
               mix(texelFetch(albedo_lut, ivec2(x0, y0 + 1), 0), texelFetch(albedo_lut, ivec2(x0 + 1, y0 + 1), 0), fx),
               fy);
  float f = clamp(v_gloss.y, 0.0, 1.0);
  float a;
  if (f < 0.04) {
    a = c.y * (f / 0.04);
  }
  else if (f < 0.12) {
    a = mix(c.y, c.z, (f - 0.04) / 0.08);
  }
  else if (f < 0.36) {
    a = mix(c.z, c.w, (f - 0.12) / 0.24);
  }
  else {
    a = mix(c.w, c.x, (f - 0.36) / 0.64);
  }
  return vec2(c.x, a);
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
    dsum += c.rgb * (irr * vis);
    if (spec) {
      float w = glossy ? vem_cone_weight(dot(r, a.xyz)) : 0.0;
      ssum += vem_spec_disc(n, v, a.xyz, c.w) * ((1.0 - w) * vis) * c.rgb;
    }
  }
  if (glossy) {
    int rl = (vem.lut.w != 0) ? vem_region_lookup(lut_l, vem.lut.y, r) : 0;
    int cl = int(texelFetch(tex_l, ivec2(0, rl), 0).r + 0.5);
    for (int e = 0; e < cl; e++) {
      vec4 a = texelFetch(tex_l, ivec2(1 + 2 * e, rl), 0);
      vec4 c = texelFetch(tex_l, ivec2(2 + 2 * e, rl), 0);
      float w = vem_cone_weight(dot(r, a.xyz));
      if (w <= 0.0 || vem_cap_cosine(dot(n, a.xyz), c.w) <= 0.0) {
        continue;
      }
      float vis = (a.w >= 0.0) ? vem_visibility(int(a.w + 0.5), v_pos, n) : 1.0;
      ssum += vem_spec_disc(n, v, a.xyz, c.w) * (w * vis) * c.rgb;
    }
  }
  /* The diffuse under the dielectric keeps what the layer does not reflect; the lobe gets the
   * energy single scattering loses (Principled BSDF, Multiscatter GGX: brdf.layer_terms). */
  vec2 ea = vem_albedo(clamp(dot(n, v), 0.0, 1.0));
  float e_ss = max(ea.x, 1e-3);
  vec3 favg = v_ks + (vec3(1.0) - v_ks) / 21.0;
  vec3 ms = vec3(1.0) + favg * ((1.0 - e_ss) / e_ss);
  frag = vec4(v_kd * (1.0 - ea.y) / VEM_PI * dsum + ms * ssum, 1.0);
}
