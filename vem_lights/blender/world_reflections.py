"""Reflections from the world, light from the lamps: the world keeps the environment map but
only glossy (and transmission) rays see it; diffuse rays and volume scattering get their light
from the Sun lamps alone, which glossy rays do not see — no light is counted twice.

Why: a few hundred Suns reproduce diffuse shading and shadows (the shadow metric), but a sharp
or rough reflection shows the map's structure, which Suns only approximate (the glossy sphere
of benchmarks/cycles_accuracy.py is 3–6 % off at N = 256). Per ray type in Blender:
  world   World.cycles_visibility: diffuse and scatter off, glossy, transmission and camera as
          they were (Cycles). EEVEE ignores ray visibility: it lights the scene from the
          world's probe, which it renders from the same shader (``eevee_gate``).
  lamps   Object.visible_glossy off (Cycles: no specular highlight from a Sun); EEVEE keeps
          their specular (Light.specular_factor 1), as its world gives no glossy light.
The world's image shows the frame the lamps show (delay-matched) with World Shows the Map
(world_map.py: a bake plays the recording, live mode writes each map); such a world lights
nothing itself, camera rays see it and glossy rays with this option (``visibility``).

EEVEE: the world's shader runs for the background (Light Path "Is Camera Ray" = 1) and for the
world probe that all of EEVEE's world light comes from, diffuse and glossy alike (= 0). A world
that shows the map, or any world with this option, gets a second World Output for EEVEE alone
(``eevee_gate``): the background where the camera looks, black for the probe; the Cycles output
keeps the plain shader (Cycles ignores an EEVEE output, so its render is unchanged). EEVEE
derives the probe's diffuse light from the same capture as its reflections ("Is Glossy Ray" is
1 there, and a gate on it lights a diffuse plane as much as the ungated world does), so glossy
cannot see the world without diffuse seeing it too: in EEVEE the lamps give both (``lamp``).
"""
import bpy

NODE = "VEM Environment"
MARK = "vem_world_map"   # on a world that shows the lamps' map (world_map.py)
EEVEE_OUTPUT, EEVEE_GATE, EEVEE_PATH, EEVEE_BLACK = ("VEM EEVEE Output", "VEM EEVEE Gate",
                                                     "VEM Light Path", "VEM No Light")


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
    EEVEE: such a world is seen by the camera alone (``eevee_gate``).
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
    eevee_gate(w, bool(w.get(MARK)) or bool(on))


def eevee_gate(world, on):
    """EEVEE sees ``world``'s Background only from the camera (on), or as it is (off).

    On: the world's output is Cycles' alone, and an EEVEE output mixes the same Background
    with a black one by Light Path "Is Camera Ray": the background pixels show the map, the
    probe EEVEE lights the scene from is black. Off: one output for both engines again."""
    nt = world.node_tree if world.use_nodes else None
    if nt is None:
        return
    nodes = nt.nodes
    mine = [nodes.get(n) for n in (EEVEE_OUTPUT, EEVEE_GATE, EEVEE_PATH, EEVEE_BLACK)]
    main = next((n for n in nodes if n.type == "OUTPUT_WORLD" and n.name != EEVEE_OUTPUT), None)
    bg = next((n for n in nodes if n.type == "BACKGROUND" and n.name != EEVEE_BLACK), None)
    if not on or main is None or bg is None:
        for n in mine:
            if n is not None:
                nodes.remove(n)
        if main is not None:
            main.target = "ALL"
        return
    out, mix, path, black = mine
    if out is None:
        out = nodes.new("ShaderNodeOutputWorld")
        out.name = EEVEE_OUTPUT
    if mix is None:
        mix = nodes.new("ShaderNodeMixShader")
        mix.name = EEVEE_GATE
    if path is None:
        path = nodes.new("ShaderNodeLightPath")
        path.name = EEVEE_PATH
    if black is None:
        black = nodes.new("ShaderNodeBackground")
        black.name = EEVEE_BLACK
    black.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    black.inputs["Strength"].default_value = 0.0
    out.target, main.target = "EEVEE", "CYCLES"
    nt.links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    nt.links.new(black.outputs["Background"], mix.inputs[1])
    nt.links.new(bg.outputs["Background"], mix.inputs[2])
    nt.links.new(mix.outputs["Shader"], out.inputs["Surface"])


def lamp(obj, on):
    """One lamp's share of the option: glossy rays off when on (Cycles); EEVEE's specular stays,
    since EEVEE's world gives no light with the option (``eevee_gate``)."""
    obj.visible_glossy = not on
    obj.data.specular_factor = 1.0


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
