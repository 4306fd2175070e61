"""Plain settings object of the preview, copied from the Blender PropertyGroup (or built in tests).

Units: angles in radians, shadow bias in shadow-map texels, tau in seconds. The Blender
PropertyGroup (blender/preview/properties.py) takes its defaults from here.
"""
from dataclasses import dataclass


@dataclass
class PreviewSettings:
    light_source: str = "ALL"       # "ALL": every Sun the render sees; "VEM": the VEM Lights pool only
    high_count: int = 72            # |H|: bright lights used for diffuse (and specular outside C)
    shadow_count: int = 72          # K: shadow maps, given to the first K lights of H
    shadow_resolution: int = 256    # one tile of the atlas, texels
    pcf_radius: int = 1             # PCF kernel (2r+1)², texel taps
    bias_const: float = 1.0         # depth bias, texels of world size
    bias_slope: float = 1.5         # extra bias × tan(angle of incidence), texels
    bias_normal: float = 1.0        # receiver moved along its normal × sin(incidence), texels
    soft_shadows: bool = True       # penumbra sized from each Sun's angle (PCSS); off: PCF only
    shadow_fallback: bool = True    # lights without a map of their own use the nearest map
    split_angle: float = 0.1745     # lamps split while their parts are wider than this radius (10°), 0 = off
    use_culling: bool = True        # angular regions (4.1); False = one region holding every light
    regions_high: int = 200         # |S_H| region centres
    regions_low: int = 256          # |S_L| region centres (glossy, looked up by R)
    lut_resolution: int = 32        # cube-map LUT texels per face edge
    budget_high: int = 1024         # most lights per S_H row (Observation 1 beyond)
    budget_low: int = 216           # most lights per S_L row (paper: 216)
    use_glossy: bool = True         # sets H and L with the cone C (4.2)
    cone_half_angle: float = 0.2618  # γ/2 of cone C around R (15°)
    cone_softness: float = 0.5      # 0 = the paper's hard cone; >0 blends L/H over the outer part
    tonemap: bool = True            # temporal global Reinhard pass
    tonemap_final: bool = False     # apply it in final (F12/headless) renders too
    key: float = 0.0                # Reinhard key a; 0 = estimated per frame (Reinhard 2002)
    white: float = 0.0              # L_white in scaled luminance; 0 = none (L / (1 + L))
    tau: float = 0.5                # temporal smoothing time constant, s
    frame_budget: bool = False      # hold target_fps by drawing fewer lights (frame_budget.py)
    target_fps: float = 30.0        # preview frames per second the budget holds
