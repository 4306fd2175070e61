/* Shadow-map pass: one tile of the atlas per draw (viewport set by the caller). */
void main()
{
  gl_Position = shadow_proj * vem_look_at(light_dir, scene_centre, scene_radius) * vec4(pos, 1.0);
}
