/* Depth only; the colour output is unused (no colour attachment). */
void main()
{
  frag = vec4(0.0);
}
