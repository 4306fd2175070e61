"""The add-on's settings: one PropertyGroup on the Scene (``scene.vem_lights``).

Operators copy these into a plain settings object (settings.py) and call pure functions.
"""
import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from ..core.pipeline.settings import DEFAULTS as D
from ..core.pipeline.settings import LIMITS


def _world_reflections(scene, on):
    from . import world_reflections
    world_reflections.apply(scene, on)


def _fir_items(self, context):
    # AUTO first: a dynamic enum's default is its first item (Settings.fir_preset).
    items = [("AUTO", "Auto", "The FIR designed for the source's frame rate (presets/fir/fir_<fps>fps)"),
             ("NONE", "None", "No temporal filter (lights follow every frame)")]
    try:
        from ..core.temporal.filter_design import preset_names

        items += [(n, n, f"Temporal filter preset presets/fir/{n}.json") for n in preset_names()]
    except (ImportError, OSError):
        pass
    _fir_items.cache = items   # Blender needs the strings kept alive
    return items


def _calibration_items(self, context):
    import os

    items = [("NONE", "None", "Map is already calibrated (linear radiance, W/(m²·sr))")]
    try:
        from ..core.paths import presets_dir

        d = os.path.join(presets_dir(), "cameras")
        if os.path.isdir(d):
            items += [(f[:-5], f[:-5], f"presets/cameras/{f}") for f in sorted(os.listdir(d)) if f.endswith(".json")]
    except OSError:
        pass
    _calibration_items.cache = items
    return items


def _live_running(self):
    from . import live

    return live.running_on(self.id_data.name)


class VEM_PG_settings(bpy.types.PropertyGroup):
    # --- source -------------------------------------------------------------------------
    source_kind: EnumProperty(
        name="Source", default=D.source_kind,
        items=[("IMAGE", "Image", "One HDR environment image"),
               ("SEQUENCE", "Sequence", "A recorded HDR sequence: a folder, glob or frame.####.exr pattern"),
               ("RIG", "Rig File", "A rig written earlier (vem-lights-rig JSON)"),
               ("LIVE", "Live Probe", "A live HDR light probe (or a recording replayed as one)")])
    source_path: StringProperty(
        name="Path", subtype="FILE_PATH",
        description="HDR image, sequence (folder, glob or frame.####.exr) or rig file")
    source_fps: FloatProperty(name="Source FPS", default=D.source_fps, min=LIMITS["source_fps"][0],
                              max=LIMITS["source_fps"][1],
                              description="Frame rate of the recording / probe")
    projection: EnumProperty(
        name="Projection", default=D.projection,
        items=[("latlong", "Lat-long", "Equirectangular, Blender's Environment Texture mapping"),
               ("polar_hemi", "Polar hemisphere", "The paper's hemisphere map (rows uniform in θ)")])
    calibration: EnumProperty(name="Calibration", items=_calibration_items,
                              description="Camera preset (presets/cameras): lens model, orientation and response that turn camera images into the map")
    # --- lights -------------------------------------------------------------------------
    light_count_mode: EnumProperty(
        name="Count", default=D.light_count_mode,
        items=[("FIXED", "Fixed", "Always N lights"),
               ("AUTO", "Auto", "As many as the map needs, up to N (adaptive N)"),
               ("BUDGET", "FPS Budget", "As many as keep the frame rate, up to N")])
    light_count: IntProperty(
        name="Lights", default=D.light_count, min=LIMITS["light_count"][0], max=LIMITS["light_count"][1], soft_max=1024,
        description="Number of sun lamps (N); lamp i is the same light for every N")
    fps_budget: FloatProperty(name="Target FPS", default=D.fps_budget, min=1.0, max=240.0)
    error_target_pct: FloatProperty(
        name="Error target (%)", default=D.error_target_pct, min=0.05, max=20.0,
        description="Auto: the fewest lights whose rendered error (diffuse shading and shadows, RMS) "
                    "stays under this; 1 % is about what the eye can see on smooth shading")
    warp: EnumProperty(
        name="Warp", default=D.warp,
        items=[("hds", "HDS (paper)", "Havran et al.'s warp: concentric disk, interpolated CDFs, equal-area sphere"),
               ("standard", "Standard inversion", "Marginal over rows, conditional per row")],
        description="How points of the fixed sequence are mapped onto the map")
    estimator: EnumProperty(
        name="Estimator", default=D.estimator,
        items=[("tracked", "Tracked cells", "Cells that follow the map from frame to frame, exact power per cell (steadiest)"),
               ("cell", "Cells (per frame)", "Exact power per cell, each frame solved afresh"),
               ("paper", "Paper (equal power)", "Havran et al.: equal-power lights of the fixed sequence")],
        description="How the map is turned into lights")
    fir_preset: EnumProperty(name="Temporal Filter", items=_fir_items,
                             description="Filter on light power, direction and colour over time")
    cluster_budget: IntProperty(name="Cluster Budget Q", default=D.cluster_budget, min=LIMITS["cluster_budget"][0],
                                max=LIMITS["cluster_budget"][1],
                                description="Merge lights into at most Q clusters (0: off)")
    sun_extraction: BoolProperty(name="Source Lights", default=D.sun_extraction,
                                 description="Compact bright sources (a sun, a lamp) get their own lamps with sharp angles")
    intensity_scale: FloatProperty(
        name="Intensity", default=D.intensity_scale, min=0.0, soft_max=10.0,
        description="Multiplier on every lamp's strength (W/m²)")
    rotation_offset: FloatProperty(
        name="Rotation", default=D.rotation_offset, subtype="ANGLE",
        description="Azimuth offset that lines the probe up with the set (about world Z)")
    shadow_count: IntProperty(
        name="Shadow Lamps", default=D.shadow_count, min=LIMITS["shadow_count"][0], max=LIMITS["shadow_count"][1],
        description="Only the K strongest lamps cast shadows; −1: all (under EEVEE: the EEVEE Shadow Lamps strongest)")
    eevee_shadow_count: IntProperty(
        name="EEVEE Shadow Lamps", default=D.eevee_shadow_count, min=LIMITS["eevee_shadow_count"][0],
        max=LIMITS["eevee_shadow_count"][1],
        description="With Shadow Lamps −1 and EEVEE: only this many strongest lamps cast shadows "
                    "(EEVEE's shadow buffer fills and slows down with dozens of shadowed suns)")
    # --- playback / bake ----------------------------------------------------------------
    playback_linked: BoolProperty(
        name="Drive Lamps on Frame Change", default=False,
        description="A frame-change handler sets the lamps from the rig file (no keyframes)")
    frame_mapping: EnumProperty(
        name="Mapping", default=D.frame_mapping,
        items=[("nearest", "Nearest", "The VEM frame nearest in time"),
               ("hold", "Hold", "The last VEM frame at or before the time"),
               ("linear", "Linear", "Blend the two neighbouring VEM frames")])
    time_offset: FloatProperty(name="Time Offset", default=D.time_offset, unit="TIME_ABSOLUTE",
                               description="Recording time (s) shown at the scene's start frame")
    compensate_delay: BoolProperty(name="Compensate Filter Delay", default=D.compensate_delay,
                                   description="Shift the lights back by the temporal filter's delay so they line up with the plate")
    bake_blend_path: StringProperty(name="Save .blend", subtype="FILE_PATH",
                                    description="Save the baked scene here (atomically) when the bake ends; empty: do not save")
    interpolation: EnumProperty(
        name="Interpolation", default=D.interpolation,
        items=[("LINEAR", "Linear", "Keys blend linearly between VEM frames"),
               ("CONSTANT", "Constant", "Each VEM frame holds until the next")],
        description="Interpolation of the baked keys")
    bake_resume: BoolProperty(name="Resume", default=D.bake_resume,
                              description="Continue a stopped bake from its checkpoint")
    live_loop: BoolProperty(name="Loop Recording", default=D.live_loop,
                            description="A recording used as the live probe starts again when it ends")
    # --- render on farm (operators_farm.py) ----------------------------------------------
    farm_address: StringProperty(
        name="Farm", default=D.farm_address,
        description="Dask scheduler (tcp://HOST:8786) or Flamenco Manager URL (http://HOST:8080)")
    farm_output: StringProperty(name="Frames Folder", default=D.farm_output, subtype="DIR_PATH",
                                description="Where the farm writes frame_NNNNN.png (shared storage)")
    farm_chunk: IntProperty(name="Chunk", default=D.farm_chunk, min=1, max=10000,
                            description="Frames per farm task (the .blend is loaded once per chunk)")
    farm_samples: IntProperty(name="Samples", default=D.farm_samples, min=1, max=65536,
                              description="Cycles samples per pixel of the farm render")
    farm_status: StringProperty(name="Farm Status", default="", options={"SKIP_SAVE"})
    # --- live status (written by the live timer, shown in the panel) ---------------------
    # Run-time state: live_running is read from the live session (never stored in the .blend);
    # the other three are reset when a file loads (live.py's load_post handler).
    live_running: BoolProperty(name="Live", get=_live_running,
                               description="Live mode is running on this scene")
    live_status: StringProperty(name="Status", default="")
    live_fps: FloatProperty(name="FPS", default=0.0)
    live_latency_ms: FloatProperty(name="Latency (ms)", default=0.0)
    world_reflections: BoolProperty(
        name="Reflections from the world", default=D.world_reflections,
        update=lambda self, context: _world_reflections(context.scene, self.world_reflections),
        description="The world (the environment map) is seen by glossy rays only and the lamps by "
                    "all others: reflections show the real environment, diffuse light and shadows "
                    "come from the lamps (Cycles; EEVEE: the lamps' specular is off)")
    world_map: BoolProperty(
        name="World Shows the Map", default=D.world_map,
        description="Live mode and bakes set the world to the environment map of the frame the "
                    "lamps show (the filter's delay included): the background, and with Reflections "
                    "from the World what glossy surfaces reflect; the world lights nothing else")
    # --- the count the last frame drew (Auto shows it with its estimated error) -----------
    chosen_lights: IntProperty(name="Chosen N", default=0, options={"SKIP_SAVE"})
    estimated_error_pct: FloatProperty(name="Estimated error (%)", default=-1.0, options={"SKIP_SAVE"})
    # --- last result ---------------------------------------------------------------------
    last_report: StringProperty(name="Last", default="", options={"SKIP_SAVE"})
