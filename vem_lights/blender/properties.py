"""The add-on's settings: one PropertyGroup on the Scene (``scene.vem_lights``)."""
import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty


class VEM_PG_settings(bpy.types.PropertyGroup):
    source_path: StringProperty(
        name="Source", subtype="FILE_PATH",
        description="HDR environment image (lat-long EXR/HDR) the lights are sampled from")
    light_count: IntProperty(
        name="Lights", default=64, min=1, max=4096, soft_max=1024,
        description="Number of sun lamps (N); lamp i is the same light for every N")
    warp: EnumProperty(
        name="Warp", default="standard",
        items=[("standard", "Standard inversion", "Marginal over rows, conditional per row")],
        description="How points of the fixed sequence are mapped onto the map")
    intensity_scale: FloatProperty(
        name="Intensity", default=1.0, min=0.0, soft_max=10.0,
        description="Multiplier on every lamp's strength (W/m²)")
    rotation_offset: FloatProperty(
        name="Rotation", default=0.0, subtype="ANGLE",
        description="Azimuth offset that lines the probe up with the set (about world Z)")
