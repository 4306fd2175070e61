/* Uniform block of the illumination pass (std140; packed by gpu_renderer.pack_params). */
struct VemParams {
  mat4 view_proj;    /* world -> clip of the camera */
  mat4 shadow_proj;  /* the one projection shared by every shadow map */
  vec4 cam_pos;      /* xyz camera position; w = 1 for an orthographic camera */
  vec4 cam_fwd;      /* xyz unit view direction */
  vec4 scene;        /* xyz bounding-sphere centre, w radius */
  vec4 bias;         /* const, slope (texels), cos(gamma/2), cos((1-softness) gamma/2) */
  ivec4 shadow;      /* atlas grid, tile resolution, PCF radius, soft shadows */
  vec4 soft;         /* normal bias (texels), widest penumbra (texels), grazing N·L, - */
  ivec4 lut;         /* LUT resolution S_H, S_L; S_H has >1 region, S_L has >1 region */
  ivec4 flags;       /* glossy path, soft cone, -, - */
};
