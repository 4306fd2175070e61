"""The "VEM Lights" panel in the 3D View sidebar (and its sub-panels)."""
import bpy

from ..core import native


def count_label(s):
    """The Lights panel's line for the count the last frame drew: 'Chosen N 23, estimated error
    0.84 %' (the error only where the pipeline estimated it: the error target)."""
    err = f", estimated error {s.estimated_error_pct:.2f} %" if s.estimated_error_pct >= 0 else ""
    return f"Chosen N {s.chosen_lights}{err}"


class _Base:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "VEM Lights"


class VEM_PT_main(_Base, bpy.types.Panel):
    bl_label = "VEM Lights"
    bl_idname = "VEM_PT_main"

    def draw(self, context):
        layout = self.layout
        ok, text = native.status()
        if ok:
            layout.label(text=text[:1].upper() + text[1:], icon="CHECKMARK")
        else:
            # Everything works on the numpy references; the box says what that costs.
            box = layout.box()
            box.alert = True
            box.label(text="Native core missing: numpy fallback", icon="ERROR")
            for line in _wrap(text, 40):
                box.label(text=line)
        s = context.scene.vem_lights
        col = layout.column()
        col.prop(s, "source_kind")
        col.prop(s, "source_path")
        if s.source_kind in ("SEQUENCE", "LIVE"):
            col.prop(s, "source_fps")
        if s.source_kind != "RIG":
            col.prop(s, "projection")
            col.prop(s, "calibration")
        layout.operator("vem.sample_image", icon="LIGHT_SUN")
        layout.operator("vem.clear_pool", icon="TRASH")
        if s.last_report:
            layout.label(text=s.last_report, icon="INFO")


class VEM_PT_lights(_Base, bpy.types.Panel):
    bl_label = "Lights"
    bl_parent_id = "VEM_PT_main"

    def draw(self, context):
        s = context.scene.vem_lights
        col = self.layout.column()
        col.prop(s, "light_count_mode")
        col.prop(s, "light_count")
        if s.light_count_mode == "BUDGET":
            col.prop(s, "fps_budget")
        if s.light_count_mode == "AUTO":
            col.prop(s, "error_target_pct")
        if s.chosen_lights > 0:
            col.label(text=count_label(s))
        col.prop(s, "estimator")
        col.prop(s, "warp")
        col.prop(s, "fir_preset")
        col.prop(s, "cluster_budget")
        col.prop(s, "sun_extraction")
        col.prop(s, "world_reflections")
        col.prop(s, "world_map")
        col.prop(s, "intensity_scale")
        col.prop(s, "rotation_offset")
        col.prop(s, "shadow_count")
        if s.shadow_count < 0 and context.scene.render.engine.startswith("BLENDER_EEVEE"):
            col.prop(s, "eevee_shadow_count")
            col.label(text=f"EEVEE: the {s.eevee_shadow_count} strongest cast shadows (Cycles: all)", icon="INFO")


class VEM_PT_bake(_Base, bpy.types.Panel):
    bl_label = "Bake & Playback"
    bl_parent_id = "VEM_PT_main"

    def draw(self, context):
        s = context.scene.vem_lights
        col = self.layout.column()
        col.prop(s, "frame_mapping")
        col.prop(s, "time_offset")
        col.prop(s, "compensate_delay")
        col.prop(s, "interpolation")
        col.prop(s, "bake_blend_path")
        col.prop(s, "bake_resume")
        col.operator("vem.bake", icon="REC")
        row = col.row(align=True)
        row.operator("vem.import_rig", icon="IMPORT")
        row.operator("vem.export_rig", icon="EXPORT")
        if s.playback_linked:
            col.operator("vem.link_playback", text="Unlink Playback", icon="UNLINKED").enable = False
        else:
            col.operator("vem.link_playback", icon="LINKED").enable = True
        box = col.box()
        box.prop(s, "farm_address")
        row = box.row(align=True)
        row.prop(s, "farm_chunk")
        row.prop(s, "farm_samples")
        box.prop(s, "farm_output")
        box.operator("vem.render_farm", icon="NETWORK_DRIVE")
        if not bpy.app.online_access:
            box.label(text="Needs Allow Online Access (Preferences › System)", icon="INFO")
        if s.farm_status:
            for line in _wrap(s.farm_status, 40):
                box.label(text=line)


class VEM_PT_live(_Base, bpy.types.Panel):
    bl_label = "Live"
    bl_parent_id = "VEM_PT_main"

    def draw(self, context):
        s = context.scene.vem_lights
        col = self.layout.column()
        if s.live_running:
            col.operator("vem.live_stop", icon="PAUSE")
            col.label(text=f"{s.live_fps:.1f} fps   latency {s.live_latency_ms:.0f} ms")
            box = col.box()
            box.alert = s.live_status.startswith(("reconnecting", "ended"))
            for line in _wrap(s.live_status or "starting", 40):
                box.label(text=line)
        else:
            col.operator("vem.live_start", icon="PLAY")
            col.prop(s, "live_loop")
            if s.live_status:
                col.label(text=s.live_status)


def _wrap(text, width):
    words, lines, cur = text.split(), [], ""
    for w in words:
        if cur and len(cur) + 1 + len(w) > width:
            lines.append(cur)
            cur = w
        else:
            cur = f"{cur} {w}".strip()
    if cur:
        lines.append(cur)
    return lines


CLASSES = (VEM_PT_main, VEM_PT_lights, VEM_PT_bake, VEM_PT_live)
