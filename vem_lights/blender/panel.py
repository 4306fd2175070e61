"""The "VEM Lights" panel in the 3D View sidebar."""
import bpy

from ..core import native


class VEM_PT_main(bpy.types.Panel):
    bl_label = "VEM Lights"
    bl_idname = "VEM_PT_main"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "VEM Lights"

    def draw(self, context):
        layout = self.layout
        ok, text = native.status()
        if not ok:
            # The add-on stays usable for settings; sampling needs the native core.
            box = layout.box()
            box.alert = True
            box.label(text="Native core missing", icon="ERROR")
            for line in _wrap(text, 40):
                box.label(text=line)
        settings = context.scene.vem_lights
        layout.prop(settings, "source_path")
        layout.prop(settings, "light_count")
        layout.prop(settings, "warp")
        layout.prop(settings, "intensity_scale")
        layout.prop(settings, "rotation_offset")
        row = layout.row()
        row.enabled = ok
        row.operator("vem.sample_image", icon="LIGHT_SUN")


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
