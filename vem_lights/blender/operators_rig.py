"""Rig export and import operators (File ▸ Export/Import and the panel): JSON and USD."""
import bpy
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import rig_io
from .settings import from_scene

_FORMATS = [("JSON", "Rig JSON", "vem-lights-rig JSON (docs/rig-format.md)"),
            ("USD", "USD", "UsdLux DistantLights with animated transform, intensity, colour, angle")]


class VEM_OT_export_rig(bpy.types.Operator, ExportHelper):
    """Export the VEM Lights rig (baked keyframes, or the current lamps) as JSON or USD"""
    bl_idname = "vem.export_rig"
    bl_label = "Export VEM Rig"
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json;*.usd;*.usda;*.usdc", options={"HIDDEN"})

    def execute(self, context):
        path = self.filepath
        try:
            from ..core.pipeline.bake_job import check_output_file

            check_output_file(path, "rig file")     # a folder, or under a file: named, no temp path
            if path.lower().endswith((".usd", ".usda", ".usdc")):
                n = rig_io.export_usd(context.scene, path)
            else:
                n = rig_io.export_json(context.scene, path)
        except (ValueError, OSError, ImportError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f"exported {n} frames to {path}")
        return {"FINISHED"}


class VEM_OT_import_rig(bpy.types.Operator, ImportHelper):
    """Import a VEM rig (JSON or USD) as keyframes on the VEM Lights lamps"""
    bl_idname = "vem.import_rig"
    bl_label = "Import VEM Rig"
    bl_options = {"REGISTER", "UNDO"}
    filter_glob: bpy.props.StringProperty(default="*.json;*.usd;*.usda;*.usdc", options={"HIDDEN"})

    def execute(self, context):
        try:
            n = rig_io.import_file(context.scene, self.filepath, from_scene(context.scene))
        except (ValueError, OSError, ImportError, KeyError) as exc:
            msg = str(exc)
            self.report({"ERROR"}, msg if self.filepath in msg else f"{self.filepath}: {msg}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"imported {n} frames from {self.filepath}")
        return {"FINISHED"}


def menu_export(self, context):
    self.layout.operator(VEM_OT_export_rig.bl_idname, text="VEM Lights Rig (.json/.usd)")


def menu_import(self, context):
    self.layout.operator(VEM_OT_import_rig.bl_idname, text="VEM Lights Rig (.json/.usd)")


CLASSES = (VEM_OT_export_rig, VEM_OT_import_rig)
MENUS = ((bpy.types.TOPBAR_MT_file_export, menu_export), (bpy.types.TOPBAR_MT_file_import, menu_import))
