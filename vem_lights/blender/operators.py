"""Operators for one image, the pool, linked playback and live mode. Each copies the Scene's
settings into a plain Settings object (settings.py) and calls functions that take it."""
import bpy

from ..core import native
from . import lamp_pool, live, playback
from .settings import from_scene


class VEM_OT_sample_image(bpy.types.Operator):
    """Sample the source image into the VEM Lights sun-lamp pool"""
    bl_idname = "vem.sample_image"
    bl_label = "Sample Lights"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None

    def execute(self, context):
        from ..core.pipeline.build import read_still, sample_image

        s = from_scene(context.scene)
        if not native.available():   # runs on the numpy references, slower: say so
            self.report({"WARNING"}, native.status()[1])
        try:
            rgb, _ = read_still(s)         # the camera preset's remap too, as a bake gets it
            lights = sample_image(rgb, s)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        lamp_pool.clear_animation(context.scene)
        lamp_pool.apply_lights(context.scene, lights, s.intensity_scale, s.rotation_offset, s.shadow_count)
        if lights.meta.get("sanitized"):
            self.report({"WARNING"}, f"{lights.meta['sanitized']} bad pixel channels set to zero")
        self.report({"INFO"}, f"{len(lights)} lights from {s.source_path}")
        return {"FINISHED"}


class VEM_OT_clear_pool(bpy.types.Operator):
    """Remove the VEM Lights lamps, their data and the baked rig action"""
    bl_idname = "vem.clear_pool"
    bl_label = "Clear Lamps"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from . import keyframes

        live.stop()
        context.scene.vem_lights.playback_linked = False
        keyframes.remove_rig_action(context.scene)
        lamp_pool.clear(context.scene)
        return {"FINISHED"}


class VEM_OT_link_playback(bpy.types.Operator):
    """Drive the lamps from the rig file on every frame change (no keyframes); locks the
    interface during renders"""
    bl_idname = "vem.link_playback"
    bl_label = "Link Rig to Playback"
    bl_options = {"REGISTER", "UNDO"}

    enable: bpy.props.BoolProperty(default=True)

    def execute(self, context):
        try:
            playback.set_linked(context.scene, self.enable)
        except (ValueError, OSError) as exc:
            context.scene.vem_lights.playback_linked = False
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class VEM_OT_live_start(bpy.types.Operator):
    """Start live mode: lamps follow the live probe (or a recording replayed as one)"""
    bl_idname = "vem.live_start"
    bl_label = "Start Live"

    def execute(self, context):
        s = from_scene(context.scene)
        if not native.available():   # runs on the numpy references, slower: say so
            self.report({"WARNING"}, native.status()[1])
        try:
            live.start(context.scene, s)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class VEM_OT_live_stop(bpy.types.Operator):
    """Stop live mode (the lamps keep their last values)"""
    bl_idname = "vem.live_stop"
    bl_label = "Stop Live"

    def execute(self, context):
        live.stop()
        return {"FINISHED"}


CLASSES = (VEM_OT_sample_image, VEM_OT_clear_pool, VEM_OT_link_playback, VEM_OT_live_start,
           VEM_OT_live_stop)
