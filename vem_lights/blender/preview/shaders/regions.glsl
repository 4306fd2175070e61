/* Angular-region lookup (paper 4.1, 5.2): the cube-map-style LUT laid out as one (R, 6R)
 * R32F image, face f at columns f*R .. f*R+R-1. Mirrors core/preview/regions.py
 * cube_texel: faces +X -X +Y -Y +Z -Z; (u, v) = (y, z)/|x|, (x, z)/|y|, (x, y)/|z|. */
int vem_region_lookup(sampler2D lut, int res, vec3 d)
{
  vec3 a = abs(d);
  int face;
  float m, u, v;
  if (a.x >= a.y && a.x >= a.z) {
    face = d.x > 0.0 ? 0 : 1; m = a.x; u = d.y; v = d.z;
  }
  else if (a.y >= a.z) {
    face = d.y > 0.0 ? 2 : 3; m = a.y; u = d.x; v = d.z;
  }
  else {
    face = d.z > 0.0 ? 4 : 5; m = a.z; u = d.x; v = d.y;
  }
  m = m > 0.0 ? m : 1.0;
  int i = clamp(int(floor((u / m * 0.5 + 0.5) * float(res))), 0, res - 1);
  int j = clamp(int(floor((v / m * 0.5 + 0.5) * float(res))), 0, res - 1);
  return int(texelFetch(lut, ivec2(face * res + i, j), 0).r + 0.5);
}
