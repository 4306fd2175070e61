"""The preview engine's settings: its own PropertyGroup on the Scene (``scene.vem_preview``),
copied into core's PreviewSettings by ``to_settings``."""
import math

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

from ...core.preview.settings import PreviewSettings


class VEM_PG_preview(bpy.types.PropertyGroup):
    light_source: EnumProperty(
        name="Lights", default="AUTO",
        items=[("AUTO", "Auto", "The VEM Lights collection's suns if there are any, else every sun"),
               ("VEM", "VEM Lights", "Only the suns of the VEM Lights collection"),
               ("ALL", "All Suns", "Every Sun lamp in the scene")])
    high_count: IntProperty(name="Bright Lights |H|", default=72, min=1, max=4096,
                            description="Lights used for diffuse shading (first |H| by id, power rescaled)")
    shadow_count: IntProperty(name="Shadow Maps K", default=72, min=0, max=1024,
                              description="Shadow maps, given to the first K bright lights")
    shadow_resolution: IntProperty(name="Shadow Resolution", default=256, min=16, max=2048)
    pcf_radius: IntProperty(name="PCF Radius", default=1, min=0, max=3,
                            description="PCF kernel of (2r+1)² texel taps")
    bias_const: FloatProperty(name="Bias", default=1.0, min=0.0, soft_max=8.0,
                              description="Constant depth bias, shadow-map texels")
    bias_slope: FloatProperty(name="Slope Bias", default=1.5, min=0.0, soft_max=8.0,
                              description="Depth bias per unit tan(incidence), texels")
    use_culling: BoolProperty(name="Angular Regions", default=True,
                              description="Cull lights per region of normals (off: brute force)")
    regions_high: IntProperty(name="Regions S_H", default=200, min=1, max=4096)
    regions_low: IntProperty(name="Regions S_L", default=256, min=1, max=4096)
    lut_resolution: IntProperty(name="LUT Resolution", default=32, min=4, max=256)
    budget_high: IntProperty(name="Row Budget H", default=1024, min=1, max=8000)
    budget_low: IntProperty(name="Row Budget L", default=216, min=1, max=8000)
    use_glossy: BoolProperty(name="Glossy Path", default=True,
                             description="Many dim lights L inside the cone around R (paper 4.2)")
    cone_half_angle: FloatProperty(name="Cone Half-Angle", default=math.radians(15.0), subtype="ANGLE",
                                   min=math.radians(0.5), max=math.radians(89.0))
    cone_softness: FloatProperty(name="Cone Softness", default=0.5, min=0.0, max=1.0,
                                 description="0: the paper's hard cone; >0: L fades into H at its rim")
    tonemap: BoolProperty(name="Tone Mapping", default=True,
                          description="Temporal global Reinhard pass in the viewport")
    tonemap_final: BoolProperty(name="Tone Map Final Renders", default=False,
                                description="Also tone-map F12/headless renders (else linear HDR)")
    key: FloatProperty(name="Key", default=0.0, min=0.0, max=1.0,
                       description="Reinhard key a; 0 = estimated per frame")
    white: FloatProperty(name="White", default=0.0, min=0.0, soft_max=16.0,
                         description="Burn-out white L_white; 0 = none")
    tau: FloatProperty(name="Adaptation", default=0.5, min=0.0, soft_max=5.0, unit="TIME_ABSOLUTE",
                       description="Time constant smoothing world luminance and key, seconds")
    frame_budget: BoolProperty(name="Frame Budget", default=False,
                               description="Hold the target frame rate by drawing only the first lights "
                                           "(power rescaled); live mode samples no more than are drawn")
    target_fps: FloatProperty(name="Target FPS", default=30.0, min=0.1, soft_max=120.0, max=1000.0,
                              description="Preview frames per second the frame budget holds")

    @classmethod
    def register(cls):
        bpy.types.Scene.vem_preview = PointerProperty(type=cls)

    @classmethod
    def unregister(cls):
        if hasattr(bpy.types.Scene, "vem_preview"):
            del bpy.types.Scene.vem_preview


_FIELDS = [f for f in PreviewSettings.__dataclass_fields__]


def to_settings(pg):
    """PreviewSettings copied from a VEM_PG_preview."""
    return PreviewSettings(**{f: getattr(pg, f) for f in _FIELDS})
