"""Operators. Each copies its settings into plain values and calls core functions."""
import bpy

from ..core import native


class VEM_OT_sample_image(bpy.types.Operator):
    """Sample the source image into the VEM Lights sun-lamp pool"""
    bl_idname = "vem.sample_image"
    bl_label = "Sample Lights"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        from ..core import image_io
        from ..core.sampling.sampler import sample_lights
        from . import lamp_pool

        s = context.scene.vem_lights
        path = bpy.path.abspath(s.source_path)
        if not native.available():
            self.report({"ERROR"}, native.status()[1])
            return {"CANCELLED"}
        try:
            rgb = image_io.read_rgb(path)
            lights = sample_lights(rgb, s.light_count, warp=s.warp, sanitize=True)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        lamp_pool.apply_lights(context.scene, lights, s.intensity_scale, s.rotation_offset)
        if lights.meta.get("sanitized"):
            self.report({"WARNING"}, f"{lights.meta['sanitized']} bad pixel channels set to zero")
        self.report({"INFO"}, f"{len(lights)} lights from {path}")
        return {"FINISHED"}
