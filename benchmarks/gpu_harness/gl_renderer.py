"""The VEM Preview passes with moderngl on a headless EGL context: no bpy.

Same .glsl files as the engine (vem_lights/blender/preview/shaders/), wrapped with the
declarations GPUShaderCreateInfo gives them (core/preview/shader_interface.py), same
uniform block (core/preview/params_block.pack_params, the engine's own packing), same
textures (RGBA32F/R32F, DEPTH_COMPONENT32F atlas compared in the shader) and pass order as
vem_lights/blender/preview/gpu_renderer.py.
"""
import ctypes.util
import os

import numpy as np

from vem_eval.preview_oracle import shader_interface as si
from vem_lights.core.preview import brdf
from vem_lights.core.preview import shadow as sh
from vem_lights.core.preview.params_block import pack_params, shadow_dir_texels

NEAREST = 0x2600   # GL_NEAREST (moderngl.NEAREST)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHADER_DIR = os.path.join(ROOT, "vem_lights", "blender", "preview", "shaders")


class ContextError(RuntimeError):
    pass


def create_context():
    """Headless EGL OpenGL ≥ 3.3 context; ContextError naming the missing piece otherwise."""
    try:
        import moderngl
    except ImportError as e:
        raise ContextError(f"moderngl is not installed ({e}); pip install -r constraints.txt") from e
    try:
        return moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as e:  # glcontext raises plain Exceptions
        libs = {n: ctypes.util.find_library(n) for n in ("EGL", "GL")}
        missing = [f"lib{n}.so (libEGL.so.1 / libGL.so.1; Debian: libegl1 libgl1 libegl-mesa0)"
                   for n, p in libs.items() if p is None]
        raise ContextError("could not create a headless EGL OpenGL context: "
                           f"{type(e).__name__}: {e}; "
                           + (f"missing library: {', '.join(missing)}" if missing
                              else f"libraries found: {libs}")) from e


def read_glsl(name):
    """A shader file's text with the same marker line as blender/preview/shaders.glsl."""
    with open(os.path.join(SHADER_DIR, name), encoding="utf-8") as f:
        return f"/* ---- {name} ---- */\n" + f.read()


def _mat(m):
    return np.asarray(m, np.float64).T.astype(np.float32).tobytes()   # column-major


class GLRenderer:
    """moderngl twin of gpu_renderer.PreviewRenderer: set_scene, shadow_pass,
    illumination_pass, tonemap_pass, read."""

    def __init__(self, ctx=None):
        self.ctx = ctx or create_context()
        self.progs = {name: self._program(name) for name in si.SHADERS}
        self.main_vao = self.shadow_vao = None
        self.bounds = ((0.0, 0.0, 0.0), 1.0)
        tri = np.array([(-1, -1), (3, -1), (-1, 3)], np.float32)
        self.tone_vao = self.ctx.vertex_array(self.progs["tonemap"], [(self.ctx.buffer(tri), "2f", "pos")])

    def _program(self, name):
        prog = self.ctx.program(vertex_shader=si.stage_source(name, "vertex", read_glsl),
                                fragment_shader=si.stage_source(name, "fragment", read_glsl))
        for slot, _, inst in si.SHADERS[name]["uniform_bufs"]:
            if si.block_name(inst) in prog:
                prog[si.block_name(inst)].binding = slot
        for slot, _, sampler in si.SHADERS[name]["samplers"]:
            if sampler in prog:
                prog[sampler].value = slot
        return prog

    def set_scene(self, scene):
        attrs = scene.corner_attributes()
        fmt = {"pos": "3f", "nrm": "3f", "kd": "3f", "ks": "3f", "gloss": "3f"}
        if len(attrs["pos"]) == 0:
            self.main_vao = self.shadow_vao = None
            return
        bufs = {k: self.ctx.buffer(np.ascontiguousarray(v, np.float32).tobytes()) for k, v in attrs.items()}
        main = [(bufs[n], fmt[n], n) for _, n in si.SHADERS["main"]["vertex_in"]]
        self.main_vao = self.ctx.vertex_array(self.progs["main"], main)
        self.shadow_vao = self.ctx.vertex_array(self.progs["shadow"], [(bufs["pos"], "3f", "pos")])
        self.bounds = sh.bounding_sphere(scene.positions)

    def _texture(self, arr):
        arr = np.ascontiguousarray(arr, dtype=np.float32)
        h, w = arr.shape[:2]
        c = arr.shape[2] if arr.ndim == 3 else 1
        t = self.ctx.texture((w, h), c, arr.tobytes(), dtype="f4")
        t.filter = (NEAREST, NEAREST)
        return t

    def shadow_pass(self, sets, settings):
        """(depth texture atlas, grid)."""
        ctx = self.ctx
        dirs = sets.shadow_dirs
        res = int(settings.shadow_resolution)
        g = sh.grid_size(len(dirs))
        atlas = ctx.depth_texture((g * res, g * res))
        atlas.compare_func = ""                  # plain depth values, compared in the shader
        atlas.filter = (NEAREST, NEAREST)
        fb = ctx.framebuffer(depth_attachment=atlas)
        fb.use()
        fb.clear(depth=1.0)
        if self.shadow_vao is not None and len(dirs):
            ctx.enable(ctx.DEPTH_TEST)
            ctx.depth_func = "<"
            ctx.disable(ctx.CULL_FACE)
            p = self.progs["shadow"]
            centre, radius = self.bounds
            p["shadow_proj"].write(_mat(sh.projection(radius)))
            p["scene_centre"].value = tuple(float(x) for x in centre)
            p["scene_radius"].value = float(radius)
            for k, d in enumerate(dirs):
                cx, cy = sh.atlas_tile(k, g)
                fb.viewport = (cx * res, cy * res, res, res)
                p["light_dir"].value = tuple(float(x) for x in d)
                self.shadow_vao.render()
            ctx.disable(ctx.DEPTH_TEST)
        fb.release()
        return atlas, g

    def illumination_pass(self, scene, sets, tables, settings, width, height):
        """(colour texture RGBA32F, framebuffer): linear HDR radiance, alpha 1 on geometry."""
        ctx = self.ctx
        atlas, g = self.shadow_pass(sets, settings)
        colour = ctx.texture((width, height), 4, dtype="f4")
        depth = ctx.depth_texture((width, height))
        fb = ctx.framebuffer(color_attachments=[colour], depth_attachment=depth)
        sd = shadow_dir_texels(sets)
        tex = {"lut_h": self._texture(tables.table_h.lut), "lut_l": self._texture(tables.table_l.lut),
               "tex_h": self._texture(tables.tex_h), "tex_l": self._texture(tables.tex_l),
               "shadow_dirs": self._texture(sd), "atlas": atlas,
               "albedo_lut": self._texture(brdf.albedo_table())}
        ubo = ctx.buffer(pack_params(scene, tables, settings, self.bounds, g).tobytes())
        fb.use()
        fb.viewport = (0, 0, width, height)
        fb.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        if self.main_vao is not None:
            ctx.enable(ctx.DEPTH_TEST)
            ctx.depth_func = "<"
            ctx.disable(ctx.CULL_FACE)
            ubo.bind_to_uniform_block(0)
            for slot, _, name in si.SHADERS["main"]["samplers"]:
                tex[name].use(location=slot)
            self.main_vao.render()
            ctx.disable(ctx.DEPTH_TEST)
        for t in tex.values():
            if t is not atlas:
                t.release()
        ubo.release()
        atlas.release()
        depth.release()
        self._last_fb = fb
        return colour, fb

    def tonemap_pass(self, hdr, lavg, key, white):
        ctx = self.ctx
        w, h = hdr.size
        out = ctx.texture((w, h), 4, dtype="f4")
        fb = ctx.framebuffer(color_attachments=[out])
        fb.use()
        fb.viewport = (0, 0, w, h)
        p = self.progs["tonemap"]
        p["lavg"].value, p["key"].value, p["white"].value = float(lavg), float(key), float(white)
        hdr.use(location=0)
        self.tone_vao.render()
        return out, fb

    @staticmethod
    def read(fb, width, height):
        """(H, W, 4) float32 of a framebuffer's colour 0, row 0 = bottom."""
        raw = fb.read(components=4, dtype="f4")
        return np.frombuffer(raw, np.float32).reshape(height, width, 4).copy()
