"""Cycles accuracy of the rig: world-lit vs rig-lit renders of one scene.

Scene: a diffuse sphere (albedo 0.8) and a glossy sphere (metallic, GGX roughness 0.3) on a
diffuse plane (albedo 0.5), seen from above at an angle. Rendered with Cycles, fixed seed,
no denoising, film transparent (background pixels are masked out), 4 bounces:
  (a) lit by the world: Environment Texture with the HDRI (Blender's own lat-long mapping);
  (b) lit by the rig: N Sun lamps from sample_lights on the same HDRI, black world.
Reported per HDRI and N, on the luminance of non-background pixels:
  rel_l1      Σ|L_rig − L_world| / Σ L_world                    (the "mean relative difference")
  ratio       Σ L_rig / Σ L_world                               (energy scale; 1 is right)
  noise_floor rel_l1 between two world renders with different seeds (what noise alone gives)
  flipped     rel_l1 of the rig turned 180° about Z (a wrong azimuth convention): the
              direction check — the right convention must beat it clearly on lit maps.
Also per object (diffuse sphere, glossy sphere, plane) via object masks.

    .venv/bin/python benchmarks/cycles_accuracy.py --hdri courtyard sunset interior \
        --lights 16 32 64 128 256 --res 128 --samples 256 --json docs/benchmarks/cycles_accuracy.json
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from vem_lights.blender import lamp_pool  # noqa: E402
from vem_lights.core import paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.sampling.sampler import sample_lights  # noqa: E402

LUM = np.array([0.2126, 0.7152, 0.0722])


def build_scene(res, samples, bounces=4):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = samples
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.seed = 1
    sc.cycles.max_bounces = bounces
    sc.cycles.sample_clamp_direct = 0.0
    sc.cycles.sample_clamp_indirect = 0.0
    sc.render.film_transparent = True
    sc.render.resolution_x, sc.render.resolution_y = res, int(res * 3 / 4)
    sc.render.resolution_percentage = 100
    sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"

    def material(name, base, metallic=0.0, rough=0.5):
        m = bpy.data.materials.new(name)
        m.use_nodes = True
        p = m.node_tree.nodes["Principled BSDF"]
        p.inputs["Base Color"].default_value = (*base, 1.0)
        p.inputs["Metallic"].default_value = metallic
        p.inputs["Roughness"].default_value = rough
        p.inputs["Specular IOR Level"].default_value = 0.5 if metallic else 0.0
        return m

    bpy.ops.mesh.primitive_plane_add(size=8.0, location=(0, 0, 0))
    plane = bpy.context.object
    plane.data.materials.append(material("plane", (0.5, 0.5, 0.5), rough=1.0))
    objs = {"plane": plane}
    for name, loc, mat in (("diffuse", (-0.75, 0.0, 0.6), material("diffuse", (0.8, 0.8, 0.8), rough=1.0)),
                           ("glossy", (0.75, 0.0, 0.6), material("glossy", (0.9, 0.9, 0.9), metallic=1.0, rough=0.3))):
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.6, location=loc, segments=64, ring_count=32)
        o = bpy.context.object
        bpy.ops.object.shade_smooth()
        o.data.materials.append(mat)
        objs[name] = o
    for k, o in enumerate(objs.values()):
        o.pass_index = k + 1
    cam_data = bpy.data.cameras.new("cam")
    cam = bpy.data.objects.new("cam", cam_data)
    sc.collection.objects.link(cam)
    cam.location = (0.0, -4.2, 2.6)
    cam.rotation_euler = (math.radians(60), 0.0, 0.0)
    cam_data.lens = 40
    sc.camera = cam
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    sc.world = world
    return sc, objs


def set_world(sc, hdri_path, strength=1.0):
    nt = sc.world.node_tree
    bg = nt.nodes["Background"]
    env = nt.nodes.get("Environment Texture") or nt.nodes.new("ShaderNodeTexEnvironment")
    if hdri_path is None:
        for l in list(bg.inputs["Color"].links):
            nt.links.remove(l)
        bg.inputs["Color"].default_value = (0, 0, 0, 1)
        bg.inputs["Strength"].default_value = 0.0
        return
    env.image = bpy.data.images.load(hdri_path, check_existing=True)
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = strength


def render(sc, seed=1):
    sc.cycles.seed = seed
    with tempfile.TemporaryDirectory() as tmp:
        sc.render.filepath = os.path.join(tmp, "r.exr")
        sc.render.use_compositing = False
        bpy.ops.render.render(write_still=True)
        img = image_io_read_rgba(os.path.join(tmp, "r.exr"))
    return img


def image_io_read_rgba(path):
    import OpenImageIO as oiio

    inp = oiio.ImageInput.open(path)
    spec = inp.spec()
    px = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)).reshape(spec.height, spec.width, spec.nchannels)
    inp.close()
    return px


def compare(a, b, mask, block=4):
    """rel_l1 and ratio on pixel luminance; rel_l1_block on block×block means of the masked
    image (Monte Carlo noise averages out there, bias does not)."""
    la, lb = a[..., :3] @ LUM, b[..., :3] @ LUM
    s = lb[mask].sum()
    out = {"rel_l1": float(np.abs(la - lb)[mask].sum() / s), "ratio": float(la[mask].sum() / s)}
    h, w = (la.shape[0] // block) * block, (la.shape[1] // block) * block
    m = mask[:h, :w].reshape(h // block, block, w // block, block)
    full = m.all(axis=(1, 3))   # blocks entirely inside the mask
    ba = la[:h, :w].reshape(m.shape).mean(axis=(1, 3))[full]
    bb = lb[:h, :w].reshape(m.shape).mean(axis=(1, 3))[full]
    out["rel_l1_block"] = float(np.abs(ba - bb).sum() / max(bb.sum(), 1e-30))
    return out


def object_masks(sc, objs):
    """Pixel masks per object: a 1-sample render with every object emitting its pass index
    (a material override with an Object Info node), black world."""
    m = bpy.data.materials.new("index")
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    info, emit, out = (nt.nodes.new(t) for t in ("ShaderNodeObjectInfo", "ShaderNodeEmission", "ShaderNodeOutputMaterial"))
    nt.links.new(info.outputs["Object Index"], emit.inputs["Strength"])
    nt.links.new(emit.outputs["Emission"], out.inputs["Surface"])
    vl = sc.view_layers[0]
    spp, bounces = sc.cycles.samples, sc.cycles.max_bounces
    sc.cycles.samples, sc.cycles.max_bounces = 1, 0
    vl.material_override = m
    set_world(sc, None)
    idx = render(sc)[..., 0]
    vl.material_override = None
    sc.cycles.samples, sc.cycles.max_bounces = spp, bounces
    bpy.data.materials.remove(m)
    return {name: np.abs(idx - o.pass_index) < 0.02 for name, o in objs.items()}


def run(hdris, counts, res, samples, out_json=None, png_dir=None):
    sc, objs = build_scene(res, samples)
    masks = object_masks(sc, objs)
    results = {"res": [sc.render.resolution_x, sc.render.resolution_y], "samples": samples,
               "bounces": sc.cycles.max_bounces, "hdris": {}}
    for name in hdris:
        path = paths.bundled_hdri(name)
        rgb = read_image(path)
        t0 = time.perf_counter()
        set_world(sc, path)
        lamp_pool.clear(sc)
        world = render(sc, seed=1)
        world2 = render(sc, seed=2)
        alpha = world[..., 3] > 0.999
        nf = compare(world2, world, alpha)
        per = {"noise_floor": nf["rel_l1"], "noise_floor_block": nf["rel_l1_block"], "N": {}}
        set_world(sc, None)
        for n in counts:
            lights = sample_lights(rgb, n, sanitize=True)
            lamp_pool.apply_lights(sc, lights)
            img = render(sc, seed=1)
            row = compare(img, world, alpha)
            row["objects"] = {k: compare(img, world, m & alpha)["rel_l1"] for k, m in masks.items()}
            if n == max(counts):
                lamp_pool.apply_lights(sc, lights, rotation_offset=math.pi)
                fl = compare(render(sc, seed=1), world, alpha)
                row["flipped_rel_l1"], row["flipped_rel_l1_block"] = fl["rel_l1"], fl["rel_l1_block"]
                if png_dir:
                    save_png(os.path.join(png_dir, f"cycles_{name}_world.png"), world)
                    save_png(os.path.join(png_dir, f"cycles_{name}_rig{n}.png"), img)
            per["N"][str(n)] = row
            print(f"{name} N={n}: rel_l1 {row['rel_l1']:.4f} block {row['rel_l1_block']:.4f} "
                  f"ratio {row['ratio']:.4f} (noise floor {per['noise_floor']:.4f}, "
                  f"block {per['noise_floor_block']:.4f})", flush=True)
        lamp_pool.clear(sc)
        per["seconds"] = time.perf_counter() - t0
        results["hdris"][name] = per
        if out_json:   # after every HDRI, so a long run that is stopped keeps what it measured
            os.makedirs(os.path.dirname(os.path.abspath(out_json)), exist_ok=True)
            with open(out_json, "w") as f:
                json.dump(results, f, indent=1)
    return results


def save_png(path, img):
    from vem_lights.core import light_plot

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    light_plot.write_png(path, light_plot.tonemap_srgb(img[..., :3], exposure=1.0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hdri", nargs="+", default=["courtyard", "sunset", "interior"])
    ap.add_argument("--lights", nargs="+", type=int, default=[16, 32, 64, 128, 256])
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--json")
    ap.add_argument("--png-dir")
    a = ap.parse_args()
    res = run(a.hdri, a.lights, a.res, a.samples, a.json, a.png_dir)
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
