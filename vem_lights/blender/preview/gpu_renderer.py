"""The preview's GPU passes through Blender's gpu module: shadow atlas, illumination, tone mapping.

Inputs are the plain arrays of core/preview (PreviewScene, LightSets, ShadingTables,
PreviewSettings); a GPU context must be current (RenderEngine with bl_use_gpu_context, or a
draw handler). Textures are RGBA32F/R32F, the atlas DEPTH_COMPONENT32F.
"""

import gpu
import numpy as np
from gpu_extras.batch import batch_for_shader

from ...core.preview import brdf
from ...core.preview import shadow as sh
from ...core.preview.params_block import pack_params, shadow_dir_texels
from . import shaders


def texture(arr, fmt):
    """GPUTexture from an (H, W, C) float32 array (row 0 = bottom)."""
    arr = np.ascontiguousarray(arr, dtype=np.float32)
    h, w = arr.shape[:2]
    buf = gpu.types.Buffer("FLOAT", arr.size, arr.ravel())
    return gpu.types.GPUTexture((w, h), format=fmt, data=buf)


def read(tex):
    """(H, W, C) (or (H, W) for depth) float32 numpy copy of a texture.

    Blender 5.0's texture-read Buffer holds C-order (H, W, C) floats but reports the strides
    reversed, so np.array(buffer) scrambles channels; view the memory with C strides instead."""
    buf = tex.read()
    dims = tuple(buf.dimensions)
    raw = np.asarray(memoryview(buf))
    if raw.dtype != np.float32:
        return np.array(buf.to_list(), dtype=np.float32).reshape(dims)
    strides = tuple(int(np.prod(dims[k + 1:])) * 4 for k in range(len(dims)))
    return np.lib.stride_tricks.as_strided(raw, shape=dims, strides=strides).copy()


def _mat(m):
    """mathutils.Matrix of a row-major 4×4 array, for uniform_float."""
    import mathutils
    return mathutils.Matrix(np.asarray(m, dtype=np.float64).tolist())


class PreviewRenderer:
    """Holds compiled shaders and the scene's batches; render() draws one frame."""

    def __init__(self):
        self.shadow_sh = shaders.shadow_shader()
        self.main_sh = shaders.main_shader()
        self.tone_sh = shaders.tonemap_shader()
        self.bg_sh = shaders.background_shader()
        self.main_batch = self.shadow_batch = None
        self.bounds = ((0.0, 0.0, 0.0), 1.0)
        self.tone_batch = batch_for_shader(self.tone_sh, "TRIS", {"pos": [(-1, -1), (3, -1), (-1, 3)]})
        self.bg_batch = batch_for_shader(self.bg_sh, "TRIS", {"pos": [(-1, -1), (3, -1), (-1, 3)]})
        self._env = (None, None)     # (key of the world's map, its GPUTexture)
        self._blank = None
        self._albedo = None          # the specular layers' albedo table (brdf.albedo_table)
        self.last_depth = None

    def set_scene(self, scene):
        """Upload the scene's triangles (call again when geometry or materials change)."""
        attrs = scene.corner_attributes()
        if len(attrs["pos"]) == 0:
            self.main_batch = self.shadow_batch = None
            return
        self.main_batch = batch_for_shader(self.main_sh, "TRIS", attrs)
        self.shadow_batch = batch_for_shader(self.shadow_sh, "TRIS", {"pos": attrs["pos"]})
        self.bounds = sh.bounding_sphere(scene.positions)

    def shadow_pass(self, sets, settings):
        """DEPTH_COMPONENT32F atlas of the shadowed lights' maps; returns (texture, grid)."""
        dirs = sets.shadow_dirs
        res = int(settings.shadow_resolution)
        g = sh.grid_size(len(dirs))
        atlas = gpu.types.GPUTexture((g * res, g * res), format="DEPTH_COMPONENT32F")
        fb = gpu.types.GPUFrameBuffer(depth_slot=atlas)
        centre, radius = self.bounds
        with fb.bind():
            fb.clear(depth=1.0)
            if self.shadow_batch is not None and len(dirs):
                gpu.state.depth_test_set("LESS")
                gpu.state.depth_mask_set(True)
                gpu.state.face_culling_set("NONE")
                s = self.shadow_sh
                s.bind()
                s.uniform_float("shadow_proj", _mat(sh.projection(radius)))
                s.uniform_float("scene_centre", tuple(float(x) for x in centre))
                s.uniform_float("scene_radius", float(radius))
                for k, d in enumerate(dirs):
                    cx, cy = sh.atlas_tile(k, g)
                    gpu.state.viewport_set(cx * res, cy * res, res, res)
                    s.uniform_float("light_dir", tuple(float(x) for x in d))
                    self.shadow_batch.draw(s)
                gpu.state.depth_test_set("NONE")
                gpu.state.depth_mask_set(False)
        return atlas, g

    def _env_texture(self, background):
        """GPUTexture of the background's map (cached while the image stays the same)."""
        img = background.get("image")
        if img is None:
            if self._blank is None:
                self._blank = texture(np.ones((1, 1, 4), np.float32), "RGBA32F")
            return self._blank
        key = background.get("key")
        if self._env[0] != key or self._env[1] is None:
            self._env = (key, gpu.texture.from_image(img))
        return self._env[1]

    def background_pass(self, scene, background, width, height):
        """Draw the world behind the geometry into the bound frame buffer (depth test off)."""
        s = self.bg_sh
        s.bind()
        s.uniform_float("inv_view_proj", _mat(np.linalg.inv(np.asarray(scene.view_proj, np.float64))))
        s.uniform_float("size", (float(width), float(height)))
        rgb = background.get("colour", (0.0, 0.0, 0.0))
        s.uniform_float("tint", (*(float(c) for c in rgb), 1.0 if background.get("image") is not None else 0.0))
        s.uniform_sampler("env", self._env_texture(background))
        self.bg_batch.draw(s)

    def illumination_pass(self, scene, sets, tables, settings, width, height, background=None):
        """RGBA32F HDR texture of the frame (linear radiance, alpha 1 on geometry). background
        (extract.world_background): the world drawn behind the geometry, alpha 1; None: nothing
        (alpha 0, Film Transparent)."""
        atlas, g = self.shadow_pass(sets, settings)
        colour = gpu.types.GPUTexture((width, height), format="RGBA32F")
        depth = gpu.types.GPUTexture((width, height), format="DEPTH_COMPONENT32F")
        fb = gpu.types.GPUFrameBuffer(depth_slot=depth, color_slots=(colour,))
        self.last_depth = depth       # depth < 1: the geometry's pixels (tone-mapping statistics)
        sd = shadow_dir_texels(sets)
        tex = {"lut_h": texture(tables.table_h.lut[..., None], "R32F"),
               "lut_l": texture(tables.table_l.lut[..., None], "R32F"),
               "tex_h": texture(tables.tex_h, "RGBA32F"), "tex_l": texture(tables.tex_l, "RGBA32F"),
               "shadow_dirs": texture(sd, "RGBA32F"), "atlas": atlas}
        if self._albedo is None:
            self._albedo = texture(brdf.albedo_table(), "RGBA32F")
        tex["albedo_lut"] = self._albedo
        ubo = gpu.types.GPUUniformBuf(pack_params(scene, tables, settings, self.bounds, g).tobytes())
        with fb.bind():
            fb.clear(color=(0.0, 0.0, 0.0, 0.0), depth=1.0)
            gpu.state.viewport_set(0, 0, width, height)
            if background is not None:
                gpu.state.depth_test_set("NONE")
                self.background_pass(scene, background, width, height)
            if self.main_batch is not None:
                gpu.state.depth_test_set("LESS")
                gpu.state.depth_mask_set(True)
                gpu.state.face_culling_set("NONE")
                s = self.main_sh
                s.bind()
                s.uniform_block("vem", ubo)
                for name, t in tex.items():
                    s.uniform_sampler(name, t)
                self.main_batch.draw(s)
                gpu.state.depth_test_set("NONE")
                gpu.state.depth_mask_set(False)
        return colour

    def geometry_mask(self):
        """(H, W) bool: the pixels the last illumination pass drew geometry in."""
        return read(self.last_depth) < 1.0

    def finish(self, tex):
        """Wait until the GPU has drawn tex: reads one texel back (the gpu module has no glFinish),
        so a frame's measured time includes the GPU work, not only its submission."""
        fb = gpu.types.GPUFrameBuffer(color_slots=(tex,))
        with fb.bind():
            fb.read_color(0, 0, 1, 1, 4, 0, "FLOAT")

    def tonemap_pass(self, hdr, lavg, key, white):
        """RGBA32F texture of the tone-mapped frame (linear display values)."""
        w, h = hdr.width, hdr.height
        out = gpu.types.GPUTexture((w, h), format="RGBA32F")
        fb = gpu.types.GPUFrameBuffer(color_slots=(out,))
        with fb.bind():
            gpu.state.viewport_set(0, 0, w, h)
            s = self.tone_sh
            s.bind()
            s.uniform_float("lavg", float(lavg))
            s.uniform_float("key", float(key))
            s.uniform_float("white", float(white))
            s.uniform_sampler("hdr", hdr)
            self.tone_batch.draw(s)
        return out
