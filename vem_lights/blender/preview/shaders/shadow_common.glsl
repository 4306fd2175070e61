/* The paper's lookAt trick (5.2.1): one shared projection, each light's view rebuilt from its
 * direction alone. gluLookAt(eye = c + r d, centre = c, up = +Z, or +Y when |d.z| > 0.99).
 * Mirrors core/preview/shadow.py look_at. */
mat4 vem_look_at(vec3 d, vec3 c, float r)
{
  vec3 eye = c + r * d;
  vec3 f = -d;
  vec3 up = abs(d.z) > 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0);
  vec3 s = normalize(cross(f, up));
  vec3 u = cross(s, f);
  mat4 m;
  m[0] = vec4(s.x, u.x, -f.x, 0.0);
  m[1] = vec4(s.y, u.y, -f.y, 0.0);
  m[2] = vec4(s.z, u.z, -f.z, 0.0);
  m[3] = vec4(-dot(s, eye), -dot(u, eye), dot(f, eye), 1.0);
  return m;
}
