/* Global Reinhard operator as a separate pass (paper 5.1); L̄_w and key come smoothed from the
 * CPU. Mirrors core/preview/tonemap.py apply. Output: linear display values. */
void main()
{
  vec4 h = texelFetch(hdr, ivec2(gl_FragCoord.xy), 0);
  float lw = dot(h.rgb, vec3(0.2126, 0.7152, 0.0722));
  float l = key / max(lavg, 1e-6) * lw;
  float ld = (white > 0.0) ? l * (1.0 + l / (white * white)) / (1.0 + l) : l / (1.0 + l);
  float ratio = (lw > 0.0) ? ld / max(lw, 1e-30) : 0.0;
  frag = vec4(clamp(h.rgb * ratio, 0.0, 1.0), h.a);
}
