#!/usr/bin/env python3
"""Cycles renders of the shadow metric's own scene: what the disk metric models, rendered.

Scene (= metrics.ShadowScene): a Lambertian plane z = 0 of albedo 1 over [−4, 4]², a sphere r = 1
centred 1.5 above it that casts shadows but is invisible to the camera, seen straight down by an
orthographic camera whose G×G pixels are the metric's G×G plane cells. Direct light only
(0 bounces), no denoising, fixed seeds, narrowest pixel filter. A pixel's radiance is E/π, so
π × the render is the plane's shadowed irradiance (W/m²), compared like the metric does.

(a) the world: an Environment Texture of the map the metric integrates (the bundled HDRI
    box-filtered to 256×128, written as EXR, closest-pixel lookup: the same piecewise-constant
    radiance), rendered with two seeds;
(b) the rig: each method's N lights as Sun lamps (lamp_pool.apply_lights: Strength, colour,
    angle from the light's solid angle as the add-on sets them), black world.

Reported per HDRI, method and N (RGB irradiance of the plane, over pixels and channels as the
metric measures; luminance alone as lum_rel_rms — a sunset's cells carry one colour for glow and
sky, so most of their error there is colour):
  rel_rms       sqrt(Σ(rig − world)²)/sqrt(Σ world²) per pixel, the metric's measure
  rel_rms_block the same on 4×4-pixel means (noise averages out, bias does not)
  noise floor   the same measures between the two world renders (seed 1 against seed 2)
  rel_rms_unbiased  sqrt(max(0, Σ(r1 − w1)(r2 − w2))) / sqrt(Σ w1·w2), r1, r2 and w1, w2 the rig
                and the world rendered with seeds 1 and 2: the four noises are independent, so
                the cross term's expectation is the squared bias alone (Monte Carlo noise of
                either render drops out; what is left is its statistical spread, about
                σ_pixel/√pixels)
and the same method's disk and point metric figures on the same map, for the ordering check.

    .venv/bin/python benchmarks/cycles_shadow.py --hdri courtyard forest interior sunset \
        --lights 16 64 256 --methods ours ours:region median_cut variance_min --samples 128 \
        --json docs/benchmarks/cycles_shadow.json
"""
import argparse
import json
import math
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from common import bundled_maps, machine  # noqa: E402
from cycles_accuracy import image_io_read_rgba  # noqa: E402
from vem_eval.rig_methods import rig_methods  # noqa: E402
from vem_lights.blender import lamp_pool  # noqa: E402
from vem_eval import metrics  # noqa: E402
from vem_eval.metrics import shadow_disk  # noqa: E402

LUM = np.array([0.2126, 0.7152, 0.0722])


def build_scene(scene_def, samples):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = "CYCLES"
    sc.cycles.device = "CPU"
    sc.cycles.samples = samples
    sc.cycles.use_adaptive_sampling = False
    sc.cycles.use_denoising = False
    sc.cycles.max_bounces = 0
    sc.cycles.sample_clamp_direct = 0.0
    sc.cycles.sample_clamp_indirect = 0.0
    sc.cycles.filter_width = 0.01
    g = scene_def.grid
    sc.render.resolution_x = sc.render.resolution_y = g
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = False
    sc.view_settings.view_transform = "Standard"
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"

    def material(name, colour):
        m = bpy.data.materials.new(name)
        m.use_nodes = True
        nt = m.node_tree
        nt.nodes.clear()
        bsdf = nt.nodes.new("ShaderNodeBsdfDiffuse")
        bsdf.inputs["Color"].default_value = (colour, colour, colour, 1.0)
        bsdf.inputs["Roughness"].default_value = 0.0      # Lambert
        out = nt.nodes.new("ShaderNodeOutputMaterial")
        nt.links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
        return m

    e = scene_def.half_extent
    bpy.ops.mesh.primitive_plane_add(size=2.0 * e, location=(0, 0, 0))
    bpy.context.object.data.materials.append(material("plane", 1.0))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=scene_def.radius, location=(0, 0, scene_def.centre_height),
                                         segments=128, ring_count=64)
    sph = bpy.context.object
    bpy.ops.object.shade_smooth()
    sph.data.materials.append(material("sphere", 0.0))
    sph.visible_camera = False
    cam_data = bpy.data.cameras.new("cam")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 2.0 * e
    cam_data.clip_end = 100.0
    cam = bpy.data.objects.new("cam", cam_data)
    sc.collection.objects.link(cam)
    cam.location = (0.0, 0.0, 10.0)        # looking down −Z, image x = world x, image up = world y
    sc.camera = cam
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    sc.world = world
    return sc


def set_world(sc, exr_path):
    nt = sc.world.node_tree
    bg = nt.nodes["Background"]
    if exr_path is None:
        for link in list(bg.inputs["Color"].links):
            nt.links.remove(link)
        bg.inputs["Color"].default_value = (0, 0, 0, 1)
        bg.inputs["Strength"].default_value = 0.0
        return
    env = nt.nodes.get("Environment Texture") or nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(exr_path, check_existing=True)
    env.interpolation = "Closest"
    nt.links.new(env.outputs["Color"], bg.inputs["Color"])
    bg.inputs["Strength"].default_value = 1.0


def render_irradiance(sc, seed):
    """(G·G, 3) RGB irradiance W/m² on the plane, rows from y = −e up (the metric's point order)."""
    sc.cycles.seed = seed
    with tempfile.TemporaryDirectory() as tmp:
        sc.render.filepath = os.path.join(tmp, "r.exr")
        sc.render.use_compositing = False
        bpy.ops.render.render(write_still=True)
        img = image_io_read_rgba(os.path.join(tmp, "r.exr"))
    return np.pi * img[::-1, :, :3].reshape(-1, 3)     # file rows top-down → y increasing


def compare(rig, w1, w2, rig2=None, block=4):
    """Measures of one render (G·G, 3) against the world's, over pixels and RGB like the metric
    (see the module docstring); ``rig2`` (another seed of the rig) makes the cross term free of
    the rig's noise too. ``lum_rel_rms``: the per-pixel measure on luminance alone."""
    g = int(round(np.sqrt(w1.shape[0])))

    def blocks(a):
        a = a.reshape(g, g, 3)[:g // block * block, :g // block * block]
        return a.reshape(g // block, block, g // block, block, 3).mean(axis=(1, 3))
    cross = float(np.sum((rig - w1) * ((rig if rig2 is None else rig2) - w2)))
    return {"rel_rms": metrics.relative_rms(rig, w1),
            "rel_rms_block": metrics.relative_rms(blocks(rig), blocks(w1)),
            "rel_rms_unbiased": math.sqrt(max(cross, 0.0) / float(np.sum(w1 * w2))),
            "lum_rel_rms": metrics.relative_rms(rig @ LUM, w1 @ LUM),
            "ratio": float((rig @ LUM).sum() / (w1 @ LUM).sum())}


def write_exr(path, rgb):
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(path)
    spec = oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT)
    out.open(path, spec)
    out.write_image(np.ascontiguousarray(rgb, dtype=np.float32))
    out.close()


def run(hdris, counts, method_names, samples, out_json=None, log=print):
    scene_def = metrics.ShadowScene()
    sc = build_scene(scene_def, samples)
    maps, _ = bundled_maps(4, hdris)
    methods = {k: v for k, v in rig_methods().items() if k in method_names}
    res = {"meta": {"samples": samples, "grid": scene_def.grid, "bounces": 0, "machine": machine(),
                    "blender": bpy.app.version_string, "methods": list(methods), "counts": list(counts)},
           "hdris": {}}
    tmp = tempfile.mkdtemp(prefix="vem-cycles-shadow-")
    for name in hdris:
        t0 = time.perf_counter()
        m = maps[name]
        exr = os.path.join(tmp, f"{name}.exr")
        write_exr(exr, m)
        set_world(sc, exr)
        lamp_pool.clear(sc)
        w1, w2 = render_irradiance(sc, 1), render_irradiance(sc, 2)
        exact = shadow_disk.shadow_exact_fine(m, scene_def)
        nf = compare(w2, w1, w2)
        per = {"noise_floor": nf["rel_rms"], "noise_floor_block": nf["rel_rms_block"],
               "world_vs_exact": metrics.relative_rms(w1, exact),
               "world_vs_exact_block": compare(w1, exact, exact)["rel_rms_block"], "methods": {}}
        log(f"{name}: noise floor {100 * nf['rel_rms']:.2f} % (block {100 * nf['rel_rms_block']:.2f} %), "
            f"world vs exact field {100 * per['world_vs_exact']:.2f} % (block "
            f"{100 * per['world_vs_exact_block']:.2f} %)", flush=True)
        set_world(sc, None)
        for meth, f in methods.items():
            per["methods"][meth] = {}
            for n in counts:
                lights = f(m, n)
                lamp_pool.apply_lights(sc, lights)
                rig = render_irradiance(sc, 1)
                row = compare(rig, w1, w2, render_irradiance(sc, 2))
                row["disk_metric"] = shadow_disk.shadow_disk_error(lights, exact=exact, scene=scene_def)
                row["point_metric"] = metrics.relative_rms(metrics.shadow_lights(lights, scene_def), exact)
                row["lights"] = len(lights)
                per["methods"][meth][str(n)] = row
                log(f"  {meth:13s} N={n:4d}: Cycles {100 * row['rel_rms']:6.2f} % block "
                    f"{100 * row['rel_rms_block']:6.2f} % unbiased {100 * row['rel_rms_unbiased']:6.2f} % | "
                    f"disk metric {100 * row['disk_metric']:6.2f} % point {100 * row['point_metric']:6.2f} %",
                    flush=True)
        lamp_pool.clear(sc)
        per["seconds"] = time.perf_counter() - t0
        res["hdris"][name] = per
        if out_json:   # after every HDRI: a stopped run keeps what it measured
            os.makedirs(os.path.dirname(os.path.abspath(out_json)), exist_ok=True)
            with open(out_json, "w") as fh:
                json.dump(res, fh, indent=1)
    return res


def main():
    from vem_lights.core import paths

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hdri", nargs="+", default=list(paths.BUNDLED_HDRI_NAMES))
    ap.add_argument("--lights", nargs="+", type=int, default=[16, 64, 256])
    ap.add_argument("--methods", nargs="+", default=["ours", "median_cut", "variance_min"])
    ap.add_argument("--samples", type=int, default=128)
    ap.add_argument("--json")
    a = ap.parse_args()
    run(a.hdri, a.lights, a.methods, a.samples, a.json)


if __name__ == "__main__":
    main()
