"""The "VEM Preview" render engine: the paper's GLSL shadow-atlas renderer (Sections 4, 5.2).

view_draw draws the 3D viewport (HDR, then the temporal Reinhard pass when enabled); render()
serves F12 and headless renders (linear HDR in Combined, tone-mapped only with "Tone Map Final
Renders"). Lights come from the scene's Sun lamps (extract.sun_lights). Every frame is timed
into core's frame_budget.stats_for(stats_key(scene, "viewport"|"render")); with Frame Budget on,
it draws only as many lights as hold the target fps (light_count.FrameBudget).
"""
import time

import bpy
import gpu
import numpy as np

from ...core.envmap import LUMINANCE_REC709
from ...core.preview import tonemap as tm
from ...core.preview.frame_budget import cut_lamps, stats_for, stats_key
from ...core.preview.light_sets import build_tables, lamp_sets, lights_drawn
from . import extract
from .gpu_renderer import PreviewRenderer, read
from .properties import to_settings

# Temporal tone-mapping state of final renders, per scene: (last frame, TemporalTonemap).
_FINAL_TONEMAP = {}


def draw_hdr(renderer, pscene, lamps, settings, stats=None, background=None):
    """Shadow and illumination passes of one frame; returns (hdr texture, LightSets).

    lamps: light_sets.Lamps; background: what shows behind the geometry (engine background_of).
    With stats (frame_budget.PreviewFrameStats) the frame is timed and recorded there, and with
    the frame budget on it draws only the first stats.limit lights, each as its cell's Sun (cut_lamps),
    and splits wide lamps into no more than that many lights in all.
    Counted in the time: the cut, light sets and region tables (numpy), their upload, the shadow
    atlas, the illumination pass and the wait for the GPU to finish it (renderer.finish). Not
    counted: scene extraction and mesh upload (only when the scene changes), tone mapping, the
    full read-back of render() and the tone-map statistics, display and Blender's own overhead."""
    limit = None
    if stats is not None:
        stats.configure(settings.target_fps if settings.frame_budget else 0.0,
                        min(settings.shadow_count, settings.high_count))
        limit = stats.limit
    t0 = time.perf_counter()
    drawn, scale = cut_lamps(lamps, limit)
    # The limit counts lights drawn, the parts of split wide lamps included (lights_drawn).
    sets = lamp_sets(drawn, settings.high_count, settings.shadow_count, settings.shadow_fallback,
                     settings.split_angle, limit)
    tables = build_tables(sets, settings)
    tex = renderer.illumination_pass(pscene, sets, tables, settings, pscene.width, pscene.height,
                                     background)
    if stats is not None:
        renderer.finish(tex)
        seconds = time.perf_counter() - t0
        lum = LUMINANCE_REC709
        total = len(sets.l_dirs) if limit is None else \
            lights_drawn(lamps.angle, lamps.rgb, settings.high_count, settings.split_angle)
        stats.record(seconds, len(sets.l_dirs), max(total, len(lamps)), len(sets.shadow_dirs),
                     float((np.asarray(drawn.rgb) @ lum).sum()) if len(drawn) else 0.0,
                     float((np.asarray(lamps.rgb) @ lum).sum()) if len(lamps) else 0.0, scale)
    return tex, sets


def final_tonemap_state(scene, settings):
    """TemporalTonemap for a final render of scene's current frame, and the frame step dt (s):
    consecutive frames continue the smoothing, any other frame starts afresh."""
    fps = scene.render.fps / max(scene.render.fps_base, 1e-6)
    last, state = _FINAL_TONEMAP.get(scene.name, (None, None))
    if state is None or last is None or scene.frame_current != last + 1 \
            or state.tau != settings.tau or state.key_override != settings.key:
        state = tm.TemporalTonemap(settings.tau, settings.key)
    _FINAL_TONEMAP[scene.name] = (scene.frame_current, state)
    return state, 1.0 / fps


class VEM_RE_preview(bpy.types.RenderEngine):
    bl_idname = "VEM_PREVIEW"
    bl_label = "VEM Preview"
    bl_use_gpu_context = True
    bl_use_preview = False
    bl_use_shading_nodes_custom = False

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._renderer = None
        self._dirty = True
        self._cache = None
        self._tonemap = None
        self._last_draw = None

    def _get_renderer(self):
        if self._renderer is None:
            self._renderer = PreviewRenderer()
        return self._renderer

    # F12 / headless -----------------------------------------------------------------------
    def render(self, depsgraph):
        scene = depsgraph.scene
        r = scene.render
        w = max(1, int(r.resolution_x * r.resolution_percentage / 100))
        h = max(1, int(r.resolution_y * r.resolution_percentage / 100))
        if scene.camera is None:
            self.report({"ERROR"}, "VEM Preview: the scene has no active camera to render from")
            return
        settings = to_settings(scene.vem_preview)
        renderer = self._get_renderer()
        pscene = extract.preview_scene(depsgraph, extract.camera_from_object(depsgraph, scene.camera, w, h), w, h)
        renderer.set_scene(pscene)
        lights = extract.sun_lights(depsgraph, scene.vem_preview.light_source)
        tex, _ = draw_hdr(renderer, pscene, lights, settings, stats_for(stats_key(scene.name, "render")),
                          extract.world_background(scene))
        if settings.tonemap and settings.tonemap_final:
            state, dt = final_tonemap_state(scene, settings)
            lavg, key = state.update(read(tex), dt, renderer.geometry_mask())
            tex = renderer.tonemap_pass(tex, lavg, key, settings.white)
        pixels = read(tex).reshape(-1, 4)
        result = self.begin_result(0, 0, w, h)
        result.layers[0].passes["Combined"].rect = pixels
        self.end_result(result)
        # An F12 render's engine is freed after this call, outside any GPU context: free the
        # renderer's textures, shaders and batches now, while the render's context is current
        # (Blender 4.5 aborts on GPU objects freed without one).
        del tex
        self._renderer = None

    # Viewport -----------------------------------------------------------------------------
    def view_update(self, context, depsgraph):
        self._dirty = True

    def view_draw(self, context, depsgraph):
        if bpy.app.background:
            return
        scene = depsgraph.scene
        region, rv3d = context.region, context.region_data
        w, h = region.width, region.height
        settings = to_settings(scene.vem_preview)
        renderer = self._get_renderer()
        if self._dirty or self._cache is None:
            self._cache = (extract.meshes(depsgraph), extract.sun_lights(depsgraph, scene.vem_preview.light_source))
            self._dirty = False
            self._uploaded = False
        (p, n, m, kd, ks, ex), lights = self._cache
        vp, pos, fwd, ortho = extract.camera_from_view(rv3d)
        pscene = extract.PreviewScene(p, n, m, kd, ks, ex, vp, pos, fwd, bool(ortho), w, h)
        if not getattr(self, "_uploaded", False):
            renderer.set_scene(pscene)
            self._uploaded = True
        viewport = gpu.state.viewport_get()
        tex, _ = draw_hdr(renderer, pscene, lights, settings, stats_for(stats_key(scene.name, "viewport")),
                          extract.world_background(scene))
        if settings.tonemap:
            now = time.perf_counter()
            if self._tonemap is None or self._tonemap.tau != settings.tau or self._tonemap.key_override != settings.key:
                self._tonemap = tm.TemporalTonemap(settings.tau, settings.key)
            dt = 0.0 if self._last_draw is None else now - self._last_draw
            self._last_draw = now
            lavg, key = self._tonemap.update(read(tex), dt, renderer.geometry_mask())
            tex = renderer.tonemap_pass(tex, lavg, key, settings.white)
        gpu.state.viewport_set(*viewport)
        from gpu_extras.presets import draw_texture_2d
        gpu.state.blend_set("ALPHA_PREMULT")
        self.bind_display_space_shader(scene)
        draw_texture_2d(tex, (0, 0), w, h)
        self.unbind_display_space_shader()
        gpu.state.blend_set("NONE")

    # Standard panels that make sense for this engine ----------------------------------------
    _PANEL_EXCLUDE = {"VIEWLAYER_PT_filter", "VIEWLAYER_PT_layer_passes", "RENDER_PT_simplify"}

    @classmethod
    def _panels(cls):
        out = []
        for p in bpy.types.Panel.__subclasses__():
            ce = getattr(p, "COMPAT_ENGINES", None)
            if ce is not None and "BLENDER_EEVEE" in ce and p.__name__ not in cls._PANEL_EXCLUDE:
                out.append(p)
        return out

    @classmethod
    def register(cls):
        for p in cls._panels():
            p.COMPAT_ENGINES.add(cls.bl_idname)

    @classmethod
    def unregister(cls):
        for p in cls._panels():
            p.COMPAT_ENGINES.discard(cls.bl_idname)
