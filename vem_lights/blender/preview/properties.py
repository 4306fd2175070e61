"""The preview engine's settings: its own PropertyGroup on the Scene (``scene.vem_preview``),
copied into core's PreviewSettings by ``to_settings``."""
import math

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

from ...core.preview.settings import PreviewSettings

_D = PreviewSettings()     # the one place the preview's defaults are set


class VEM_PG_preview(bpy.types.PropertyGroup):
    light_source: EnumProperty(
        name="Lights", default=_D.light_source,
        items=[("ALL", "All Suns", "Every Sun lamp the render sees, as Cycles renders them", 2),
               ("VEM", "VEM Lights", "Only the suns of the VEM Lights collection", 1)])
    high_count: IntProperty(name="Bright Lights |H|", default=_D.high_count, min=1, max=4096,
                            description="Lights used for diffuse shading (first |H| by id, power rescaled)")
    shadow_count: IntProperty(name="Shadow Maps K", default=_D.shadow_count, min=0, max=1024,
                              description="Shadow maps, given to the first K bright lights")
    shadow_resolution: IntProperty(name="Shadow Resolution", default=_D.shadow_resolution, min=16, max=2048)
    pcf_radius: IntProperty(name="PCF Radius", default=_D.pcf_radius, min=0, max=3,
                            description="PCF kernel of (2r+1)² texel taps")
    bias_const: FloatProperty(name="Bias", default=_D.bias_const, min=0.0, soft_max=8.0,
                              description="Constant depth bias, shadow-map texels")
    bias_normal: FloatProperty(name="Normal Bias", default=_D.bias_normal, min=0.0, soft_max=8.0,
                               description="Receiver moved along its normal × sin(incidence), texels: "
                                           "no acne on curved low-poly surfaces")
    soft_shadows: BoolProperty(name="Soft Shadows", default=_D.soft_shadows,
                               description="Penumbra sized from each Sun's Angle, as Cycles renders it "
                                           "(PCSS); off: PCF of the fixed radius only")
    shadow_fallback: BoolProperty(name="Shadow Unmapped Lights", default=_D.shadow_fallback,
                                  description="Lights beyond K use the shadow map of the nearest mapped "
                                              "light (off: they light through occluders)")
    split_angle: FloatProperty(name="Split Wide Lamps", default=_D.split_angle, subtype="ANGLE",
                               min=0.0, max=math.radians(90.0),
                               description="While there are fewer lamps than |H|, the widest are cut into "
                                           "parts of about this angular radius, each with its own shadow "
                                           "map (0: off)")
    bias_slope: FloatProperty(name="Slope Bias", default=_D.bias_slope, min=0.0, soft_max=8.0,
                              description="Depth bias per unit tan(incidence), texels")
    use_culling: BoolProperty(name="Angular Regions", default=_D.use_culling,
                              description="Cull lights per region of normals (off: brute force)")
    regions_high: IntProperty(name="Regions S_H", default=_D.regions_high, min=1, max=4096)
    regions_low: IntProperty(name="Regions S_L", default=_D.regions_low, min=1, max=4096)
    lut_resolution: IntProperty(name="LUT Resolution", default=_D.lut_resolution, min=4, max=256)
    budget_high: IntProperty(name="Row Budget H", default=_D.budget_high, min=1, max=8000)
    budget_low: IntProperty(name="Row Budget L", default=_D.budget_low, min=1, max=8000)
    use_glossy: BoolProperty(name="Glossy Path", default=_D.use_glossy,
                             description="Many dim lights L inside the cone around R (paper 4.2)")
    cone_half_angle: FloatProperty(name="Cone Half-Angle", default=_D.cone_half_angle, subtype="ANGLE",
                                   min=math.radians(0.5), max=math.radians(89.0))
    cone_softness: FloatProperty(name="Cone Softness", default=_D.cone_softness, min=0.0, max=1.0,
                                 description="0: the paper's hard cone; >0: L fades into H at its rim")
    tonemap: BoolProperty(name="Tone Mapping", default=_D.tonemap,
                          description="Temporal global Reinhard pass in the viewport")
    tonemap_final: BoolProperty(name="Tone Map Final Renders", default=_D.tonemap_final,
                                description="Also tone-map F12/headless renders (else linear HDR)")
    key: FloatProperty(name="Key", default=_D.key, min=0.0, max=1.0,
                       description="Reinhard key a; 0 = estimated per frame")
    white: FloatProperty(name="White", default=_D.white, min=0.0, soft_max=16.0,
                         description="Burn-out white L_white; 0 = none")
    tau: FloatProperty(name="Adaptation", default=_D.tau, min=0.0, soft_max=5.0, unit="TIME_ABSOLUTE",
                       description="Time constant smoothing world luminance and key, seconds")
    frame_budget: BoolProperty(name="Frame Budget", default=_D.frame_budget,
                               description="Hold the target frame rate by drawing only the first lights "
                                           "(power rescaled); live mode samples no more than are drawn")
    target_fps: FloatProperty(name="Target FPS", default=_D.target_fps, min=0.1, soft_max=120.0, max=1000.0,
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
