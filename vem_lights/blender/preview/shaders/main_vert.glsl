void main()
{
  v_pos = pos;
  v_nrm = nrm;
  v_kd = kd;
  v_ks = ks;
  v_gloss = gloss;
  gl_Position = vem.view_proj * vec4(pos, 1.0);
}
