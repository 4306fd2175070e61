"""Reflections from the world, light from the lamps: the world keeps the environment map but
only glossy (and transmission) rays see it; diffuse rays and volume scattering get their light
from the Sun lamps alone, which glossy rays do not see — no light is counted twice.

Why: a few hundred Suns reproduce diffuse shading and shadows (the shadow metric), but a sharp
or rough reflection shows the map's structure, which Suns only approximate (the glossy sphere
of benchmarks/cycles_accuracy.py is 3–6 % off at N = 256). Per ray type in Blender:
  world   World.cycles_visibility: diffuse and scatter off, glossy, transmission and camera as
          they were (Cycles); EEVEE takes the world's light from its probe, so the world there
          still lights diffuse surfaces — the option is Cycles'.
  lamps   Object.visible_glossy off (Cycles: no specular highlight from a Sun), and
          Light.specular_factor 0 (EEVEE's equivalent).
The world's image shows the frame the lamps show (delay-matched) with World Shows the Map
(world_map.py: a bake plays the recording, live mode writes each map); such a world lights
nothing itself, camera rays see it and glossy rays with this option (``visibility``).
"""
import bpy

NODE = "VEM Environment"
MARK = "vem_world_map"   # on a world that shows the lamps' map (world_map.py)


def apply(scene, on):
    """Set the world's and every pool lamp's ray visibility for the option (on or off)."""
    from . import lamp_pool

    visibility(scene, on)
    for obj in lamp_pool.lamps(scene).values():
        lamp(obj, on)


def visibility(scene, on=None):
    """The world's ray visibility. A world that shows the recording's map for the lamps
    (world_map.py marks it ``MARK``) lights nothing itself: camera rays see it, glossy and
    transmission rays only with the option ``on``. Any other world: the option turns its
    diffuse and volume light off (glossy rays see it), off gives it back all of them.
    on=None: the scene's Reflections from the World."""
    w = scene.world
    if w is None:
        return
    if on is None:
        on = bool(getattr(getattr(scene, "vem_lights", None), "world_reflections", False))
    vis = w.cycles_visibility
    vis.diffuse = vis.scatter = False if w.get(MARK) else not on
    vis.glossy = vis.transmission = bool(on) if w.get(MARK) else True
    if w.get(MARK):
        vis.camera = True


def lamp(obj, on):
    """One lamp's share of the option: glossy rays (Cycles) and specular (EEVEE) off when on."""
    obj.visible_glossy = not on
    obj.data.specular_factor = 0.0 if on else 1.0


def set_world_image(scene, image, frame_start=1, frame_offset=0, strength=1.0):
    """World = an Environment Texture of ``image`` (a bpy Image, or a path); an image sequence
    plays frame k of the recording at scene frame frame_start + k − frame_offset."""
    if scene.world is None:
        scene.world = bpy.data.worlds.new("VEM World")
    w = scene.world
    if not w.use_nodes:
        w.use_nodes = True
    nt = w.node_tree
    bg = next((n for n in nt.nodes if n.type == "BACKGROUND"), None) or nt.nodes.new("ShaderNodeBackground")
    out = next((n for n in nt.nodes if n.type == "OUTPUT_WORLD"), None) or nt.nodes.new("ShaderNodeOutputWorld")
    env = nt.nodes.get(NODE) or nt.nodes.new("ShaderNodeTexEnvironment")
    env.name = NODE
    img = bpy.data.images.load(image, check_existing=True) if isinstance(image, str) else image
    env.image = img
    if img.source in ("SEQUENCE", "MOVIE"):
        env.image_user.frame_start = int(frame_start)
        env.image_user.frame_offset = int(frame_offset)
        env.image_user.use_auto_refresh = True
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    nt.links.new(bg.outputs["Background"], out.inputs["Surface"])
    bg.inputs["Strength"].default_value = float(strength)
    return env
