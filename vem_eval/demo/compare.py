"""Cycles renders of the main job's set lit by the world against lit by the rig (bpy).

The world render: the set under an Environment Texture of the very map the rig was sampled from
(closest-pixel lookup: the piecewise-constant radiance the sampler integrates), the pool's lamps
hidden. The rig render: the baked lamps at the scene frame that shows that map (the bake's delay
compensation), the world black. Both with the same samples, bounces, denoiser and a transparent
film, so only the lighting differs; the difference is measured on the linear images the viewer
sees (denoised), over the pixels the set covers:

    rel_rms = sqrt(Σ (rig − world)²) / sqrt(Σ world²)      over pixels and RGB

per surface (which object each pixel's centre ray hits first: scene.ray_cast) and over the whole set, and the noise floor the same way: the
world against the world rendered with another seed. Below the floor, a difference is Cycles'
noise (after denoising), not the rig.
"""
import os

import numpy as np

LUM = np.array([0.2126, 0.7152, 0.0722])
# Each surface of blender/demo_set: its code in surface_index and its label.
SURFACES = {"VEM Set Plane": (1, "floor plane (diffuse, shadows)"),
            "VEM Set Diffuse": (2, "diffuse sphere"),
            "VEM Set Glossy": (3, "glossy metal sphere")}


def configure(scene, res, samples, denoise=True, bounces=4):
    """Cycles on the CPU with fixed samples (no adaptive stop: both renders get the same), the
    denoiser, ``bounces`` light bounces, no clamping, a transparent film."""
    c = scene.cycles
    scene.render.engine = "CYCLES"
    c.device = "CPU"
    c.samples = int(samples)
    c.use_adaptive_sampling = False
    c.use_denoising = bool(denoise)
    c.max_bounces = int(bounces)
    c.diffuse_bounces = c.glossy_bounces = min(int(bounces), 2)
    c.transmission_bounces = c.transparent_max_bounces = c.volume_bounces = 0
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    # Blender's default light tree stays on: with it off the rig rendered 3× faster but 24 %
    # from the world (6 % with it, the same frame), the glossy sphere without the sun's highlight.
    c.use_light_tree = True
    scene.render.resolution_x, scene.render.resolution_y = (int(v) for v in res)
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.use_compositing = False


def surface_index(scene):
    """(H, W) int: SURFACES' index of the object the camera ray through each pixel's centre
    hits first (0: none or another object), rows top-down as the renders are read."""
    import bpy
    from mathutils import Vector

    cam = scene.camera
    w, h = scene.render.resolution_x, scene.render.resolution_y
    corners = [Vector(c) for c in cam.data.view_frame(scene=scene)]
    xs, ys = sorted({c.x for c in corners}), sorted({c.y for c in corners})
    z = corners[0].z
    mw = cam.matrix_world
    origin = mw.translation
    depsgraph = bpy.context.evaluated_depsgraph_get()
    codes = {name: k for name, (k, _) in SURFACES.items()}
    out = np.zeros((h, w), int)
    for j in range(h):
        y = ys[1] + (ys[0] - ys[1]) * (j + 0.5) / h
        for i in range(w):
            x = xs[0] + (xs[1] - xs[0]) * (i + 0.5) / w
            d = (mw.to_3x3() @ Vector((x, y, z))).normalized()
            hit, _, _, _, obj, _ = scene.ray_cast(depsgraph, origin, d)
            if hit:
                out[j, i] = codes.get(obj.name, 0)
    return out


def write_exr(path, rgb):
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(path)
    if out is None:
        raise OSError(f"{path}: OpenImageIO cannot write EXR ({oiio.geterror()})")
    out.open(path, oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT))
    out.write_image(np.ascontiguousarray(rgb, dtype=np.float32))
    out.close()


def map_world(path):
    """A world whose radiance is the lat-long EXR at ``path`` (Environment Texture, closest)."""
    import bpy

    w = bpy.data.worlds.new("VEM Demo World (the map)")
    nt = w.node_tree
    bg = next(n for n in nt.nodes if n.type == "BACKGROUND")
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(path)
    env.interpolation = "Closest"
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 1.0
    return w


def _read_layers(path):
    """{pass name: (H, W, C) float32} of a multilayer EXR written by Cycles, rows top-down."""
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise OSError(f"{path}: cannot read ({oiio.geterror()})")
    spec = inp.spec()
    px = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)).reshape(spec.height, spec.width, -1)
    inp.close()
    out = {}
    for k, name in enumerate(spec.channelnames):
        parts = name.split(".")
        layer = parts[-2] if len(parts) >= 2 else ""
        out.setdefault(layer, []).append((parts[-1], px[..., k]))
    res = {}
    for layer, chans in out.items():
        order = {"R": 0, "G": 1, "B": 2, "A": 3, "X": 0, "V": 0}
        chans.sort(key=lambda c: order.get(c[0], 9))
        res[layer] = np.stack([c[1] for c in chans], axis=-1)
    return res


def render(scene, stem, seed):
    """Render once with ``seed``: ``stem``.exr (multilayer, linear) and ``stem``.png (the
    scene's view transform, what a viewer sees). Returns the rgba (H, W, 4) linear image."""
    import bpy

    scene.cycles.seed = int(seed)
    st = scene.render.image_settings
    if hasattr(st, "media_type"):        # Blender 5: multilayer is a media type first
        st.media_type = "MULTI_LAYER_IMAGE"
    st.file_format = "OPEN_EXR_MULTILAYER"
    st.color_depth, st.exr_codec = "32", "ZIP"
    scene.render.filepath = stem + ".exr"
    bpy.ops.render.render(write_still=True)
    if hasattr(st, "media_type"):
        st.media_type = "IMAGE"
    st.file_format, st.color_mode, st.color_depth = "PNG", "RGBA", "8"
    bpy.data.images["Render Result"].save_render(stem + ".png", scene=scene)
    layers = _read_layers(stem + ".exr")
    comb = layers.get("Combined")
    if comb is None:
        raise OSError(f"{stem}.exr: no Combined pass (channels: {sorted(layers)})")
    return comb


def rel_rms(a, b, mask):
    """sqrt(Σ (a − b)²) / sqrt(Σ b²) over the masked pixels and RGB (fraction)."""
    d = (a[..., :3] - b[..., :3])[mask]
    return float(np.sqrt(np.sum(d ** 2) / max(np.sum(b[..., :3][mask] ** 2), 1e-30)))


def measures(rig, world, world2, index):
    """{region: {'rig_vs_world', 'floor' (world seed 2 against seed 1), 'pixels',
    'brightness_ratio' (Σ rig luminance / Σ world luminance)}} for the whole set and each surface."""
    regions = {"set": world[..., 3] > 0.5}
    for _, (k, label) in SURFACES.items():
        regions[label] = (index == k) & (world[..., 3] > 0.99)
    out = {}
    for name, m in regions.items():
        if not m.any():
            continue
        out[name] = {"rig_vs_world": rel_rms(rig, world, m), "floor": rel_rms(world2, world, m),
                     "pixels": int(m.sum()),
                     "brightness_ratio": float((rig[..., :3][m] @ LUM).sum() / max((world[..., :3][m] @ LUM).sum(), 1e-30))}
    return out


def compare_frame(scene, rgb, scene_frame, out, tag, seeds=(1, 2)):
    """World against rig at one scene frame (module docstring). ``rgb``: the map that frame's
    lamps were sampled from. Writes {tag}_world.png, {tag}_world_seed2.png, {tag}_rig.png and the
    EXRs beside them; returns (measures, images {name: linear rgba}, paths)."""
    from vem_lights.blender import lamp_pool

    scene.frame_set(int(scene_frame))
    rig_world = scene.world
    exr = os.path.join(out, f"{tag}_map.exr")
    write_exr(exr, rgb)
    coll = lamp_pool.collection(scene, create=False)
    paths, img = {}, {}
    try:
        scene.world = map_world(exr)
        if coll is not None:
            coll.hide_render = True
        for k, seed in (("world", seeds[0]), ("world_seed2", seeds[1])):
            paths[k] = os.path.join(out, f"{tag}_{k}")
            img[k] = render(scene, paths[k], seed)
    finally:
        scene.world = rig_world
        if coll is not None:
            coll.hide_render = False
    paths["rig"] = os.path.join(out, f"{tag}_rig")
    img["rig"] = render(scene, paths["rig"], seeds[0])
    paths["map"] = exr
    return measures(img["rig"], img["world"], img["world_seed2"], surface_index(scene)), img, paths
