"""The Scene's VEM Lights properties copied into a core Settings (core/pipeline/settings.py)."""
from ..core.pipeline.settings import Settings


def from_scene(scene):
    import bpy

    p = scene.vem_lights
    s = Settings()
    for name in Settings.__dataclass_fields__:
        if hasattr(p, name):
            setattr(s, name, getattr(p, name))
    s.source_path = bpy.path.abspath(s.source_path) if s.source_path else ""
    s.bake_blend_path = bpy.path.abspath(s.bake_blend_path) if s.bake_blend_path else ""
    # The panel's operators write lamps for the scene's engine: under EEVEE, "all" shadows means
    # the strongest few (Settings.shadow_lamps).
    s.shadow_count = s.shadow_lamps(scene.render.engine)
    return s


def scene_fps(scene):
    r = scene.render
    return r.fps / (r.fps_base or 1.0)
