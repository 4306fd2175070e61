"""The engine's settings in Render Properties (shown only while VEM Preview is the engine)."""
import bpy

from ...core.preview.frame_budget import stats_for, stats_key


class VEM_PT_preview(bpy.types.Panel):
    bl_label = "VEM Preview"
    bl_idname = "VEM_PT_preview"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {"VEM_PREVIEW"}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES

    def draw(self, context):
        s = context.scene.vem_preview
        layout = self.layout
        layout.use_property_split = True
        layout.prop(s, "light_source")
        col = layout.column(heading="Lights")
        col.prop(s, "high_count")
        col.prop(s, "use_glossy")
        sub = col.column()
        sub.enabled = s.use_glossy
        sub.prop(s, "cone_half_angle")
        sub.prop(s, "cone_softness")
        sub.prop(s, "budget_low")
        col = layout.column(heading="Shadows")
        col.prop(s, "shadow_count")
        col.prop(s, "shadow_fallback")
        col.prop(s, "soft_shadows")
        col.prop(s, "split_angle")
        col.prop(s, "shadow_resolution")
        col.prop(s, "pcf_radius")
        col.prop(s, "bias_const")
        col.prop(s, "bias_slope")
        col.prop(s, "bias_normal")
        col = layout.column(heading="Culling")
        col.prop(s, "use_culling")
        sub = col.column()
        sub.enabled = s.use_culling
        sub.prop(s, "regions_high")
        sub.prop(s, "regions_low")
        sub.prop(s, "lut_resolution")
        sub.prop(s, "budget_high")
        col = layout.column(heading="Tone Mapping")
        col.prop(s, "tonemap")
        sub = col.column()
        sub.enabled = s.tonemap
        sub.prop(s, "tonemap_final")
        sub.prop(s, "key")
        sub.prop(s, "white")
        sub.prop(s, "tau")
        col = layout.column(heading="Frame Budget")
        col.prop(s, "frame_budget")
        sub = col.column()
        sub.enabled = s.frame_budget
        sub.prop(s, "target_fps")
        for mode in ("viewport", "render"):
            last = stats_for(stats_key(context.scene.name, mode)).last
            if last is not None:
                fps = 1.0 / last.seconds if last.seconds > 0 else 0.0
                col.label(text=f"{mode.title()}: {last.seconds * 1e3:.1f} ms ({fps:.1f} fps), lights "
                               f"{last.lights_drawn}/{last.lights_total}, shadow maps {last.shadow_maps}")
