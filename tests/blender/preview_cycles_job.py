"""Subprocess job of test_preview_cycles: one small scene rendered by Cycles (direct light only,
max_bounces 0) and by the VEM Preview engine under the same lamps, for rigs sampled from bundled
HDRIs and for single suns; dumps both images per case and the pixel masks to OUT.npz.

Scene: a diffuse plane (albedo 0.5), a diffuse sphere (0.8) and a glossy sphere (dielectric,
roughness 0.3, the project's preview test material) standing on it, seen from above at an angle.
Film transparent; no world (the lamps alone light it). Cycles: SAMPLES per pixel, no denoising,
a 0.01 px pixel filter (so its edges are the rasteriser's), fixed seed; case "noise" renders the
first rig again with another seed (the noise floor, in the same run).
Case "background": film opaque, the world an Environment Texture of `courtyard` (strength 1):
the background pixels of both engines (Cycles sees the map along camera rays).

Usage: python preview_cycles_job.py OUT.npz [WIDTH] [SAMPLES] [HDRI,HDRI,...] [N,N,...]
"""
import math
import os
import sys
import time

import bpy
import mathutils
import numpy as np

import vem_lights
from vem_lights.blender import lamp_pool
from vem_lights.blender.preview import extract
from vem_lights.core import paths
from vem_lights.core.acquisition.open_source import read_image
from vem_lights.core.envmap import LUMINANCE_REC709
from vem_lights.core.preview.regions import cap_cosine
from vem_eval.preview_oracle.raster import rasterize
from vem_lights.core.sampling.sampler import sample_lights

WIDTH, SAMPLES = 80, 32
PLANE_ALBEDO = 0.5
HDRIS = ("sunrise", "courtyard", "forest", "city")
COUNTS = (16, 64, 256)
# (elevation°, azimuth°, angle°) of the single suns.
SUNS = ((12.0, 30.0, 1.0), (35.0, -60.0, 5.0), (60.0, 120.0, 12.0), (85.0, 0.0, 2.0))
# The shadow-map study: rig, and the K tried against every light shadowed (|H| = K = N).
STUDY = ("sunrise", 256, (8, 16, 72))


def material(name, base, rough, metallic=0.0, specular=0.5):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*base, 1.0)
    p.inputs["Roughness"].default_value = rough
    p.inputs["Metallic"].default_value = metallic
    p.inputs["Specular IOR Level"].default_value = specular
    return m


def build_scene(width):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    vem_lights.register()
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=8.0)
    bpy.context.object.data.materials.append(material("plane", (PLANE_ALBEDO,) * 3, 1.0, specular=0.0))
    for name, loc, mat in (("diffuse", (-0.8, 0.2, 0.6), material("diffuse", (0.8, 0.8, 0.8), 1.0, specular=0.0)),
                           ("glossy", (0.8, -0.2, 0.6), material("glossy", (0.7, 0.3, 0.2), 0.3))):
        bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=0.6, location=loc)
        bpy.ops.object.shade_smooth()
        bpy.context.object.data.materials.append(mat)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location = (0.0, -4.6, 3.4)
    cam.rotation_euler = (mathutils.Vector((0, 0, 0.3)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    cam.data.lens = 40
    r = sc.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = width, width * 3 // 4, 100
    r.film_transparent = True
    r.image_settings.file_format = "OPEN_EXR"
    r.image_settings.color_depth = "32"
    r.use_compositing = False
    sc.view_settings.view_transform = "Standard"
    c = sc.cycles
    c.device, c.use_adaptive_sampling, c.use_denoising = "CPU", False, False
    c.max_bounces, c.filter_width, c.seed = 0, 0.01, 1
    c.sample_clamp_direct = c.sample_clamp_indirect = 0.0
    return sc


def render(sc, engine, out, name):
    sc.render.engine = engine
    sc.render.filepath = f"{out}_{name}.exr"
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    dt = time.perf_counter() - t
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(sc.render.filepath)
    spec = inp.spec()
    px = np.asarray(inp.read_image(0, 0, 0, 4, oiio.FLOAT)).reshape(spec.height, spec.width, 4)
    inp.close()
    os.remove(sc.render.filepath)
    return px[::-1].copy(), dt          # row 0 = bottom, as the preview's arrays


def material_masks(sc):
    """(H, W) int: −1 background, else the material index (0 plane, 1 diffuse, 2 glossy) of the
    triangle the preview's rasteriser puts there (GL's sampling rule)."""
    w, h = sc.render.resolution_x, sc.render.resolution_y
    dg = bpy.context.evaluated_depsgraph_get()
    ps = extract.preview_scene(dg, extract.camera_from_object(dg, sc.camera, w, h), w, h)
    hom = np.concatenate([ps.positions, np.ones(ps.positions.shape[:2] + (1,))], -1)
    tri, _, _ = rasterize(hom @ ps.view_proj.T, w, h)
    return np.where(tri >= 0, ps.material[np.maximum(tri, 0)], -1)


def set_sun(sc, elevation, azimuth, angle):
    data = bpy.data.lights.new("Sun", type="SUN")
    data.energy, data.angle = 4.0, math.radians(angle)
    ob = bpy.data.objects.new("Sun", data)
    sc.collection.objects.link(ob)
    el, az = math.radians(elevation), math.radians(azimuth)
    d = mathutils.Vector((math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)))
    ob.rotation_euler = d.to_track_quat("Z", "Y").to_euler()
    return ob


def unshadowed_plane(sc):
    """Luminance radiance of the plane (albedo PLANE_ALBEDO, normal +Z) with no shadows, from
    the lamps as the render has them: Σ E · (the Sun disc's clipped cosine) · albedo/π."""
    lamps = extract.sun_lights(bpy.context.evaluated_depsgraph_get(), "ALL")
    e = lamps.rgb @ LUMINANCE_REC709
    return float(PLANE_ALBEDO / np.pi * (e * cap_cosine(lamps.directions[:, 2], np.sin(lamps.angle / 2) ** 2)).sum())


def both(sc, out, name, res, times):
    res[f"unshadowed_{name}"] = unshadowed_plane(sc)
    res[f"cycles_{name}"], tc = render(sc, "CYCLES", out, name + "_c")
    res[f"preview_{name}"], tp = render(sc, "VEM_PREVIEW", out, name + "_p")
    times.append((name, tc, tp))


def main(out, width=WIDTH, samples=SAMPLES, hdris=HDRIS, counts=COUNTS):
    sc = build_scene(width)
    sc.cycles.samples = samples
    res, times = {"masks": material_masks(sc)}, []
    cases = []
    for h in hdris:
        rgb = read_image(paths.bundled_hdri(h))
        for n in counts:
            lamp_pool.apply_lights(sc, sample_lights(rgb, n, sanitize=True))
            name = f"{h}_{n}"
            both(sc, out, name, res, times)
            cases.append(name)
            if not len(cases) == 1:
                continue
            sc.cycles.seed = 2
            res["cycles_noise"], _ = render(sc, "CYCLES", out, "noise")
            sc.cycles.seed = 1
            res["noise_of"] = name
        lamp_pool.clear(sc)
    for el, az, ang in SUNS:
        ob = set_sun(sc, el, az, ang)
        name = f"sun_{int(el)}"
        both(sc, out, name, res, times)
        cases.append(name)
        # The same sun with Exposure, Temperature and a colour: Cycles' emission, taken in.
        if el == SUNS[1][0]:
            ob.data.exposure, ob.data.color = 0.5, (1.0, 0.8, 0.6)
            ob.data.use_temperature, ob.data.temperature = True, 4000.0
            both(sc, out, name + "_tint", res, times)
            cases.append(name + "_tint")
        bpy.data.objects.remove(ob)
    # Shadow maps: K of them against every light shadowed, with and without the nearest-map fallback.
    h, n, ks = STUDY
    if h in hdris:
        lamp_pool.apply_lights(sc, sample_lights(read_image(paths.bundled_hdri(h)), n, sanitize=True))
        p = sc.vem_preview
        p.high_count = n
        for k in (n,) + tuple(ks):
            p.shadow_count = k
            for fb in ((True, False) if k < n else (True,)):
                p.shadow_fallback = fb
                res[f"study_{k}_{int(fb)}"], _ = render(sc, "VEM_PREVIEW", out, f"study_{k}_{int(fb)}")
        p.property_unset("high_count")
        p.property_unset("shadow_count")
        p.property_unset("shadow_fallback")
        res["cycles_study"] = res.get(f"cycles_{h}_{n}")
        lamp_pool.clear(sc)
    # The background: the world's map, as Cycles shows it.
    sc.render.film_transparent = False
    world = bpy.data.worlds.new("env")
    world.use_nodes = True
    nt = world.node_tree
    env = nt.nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(paths.bundled_hdri("courtyard"))
    nt.links.new(env.outputs["Color"], nt.nodes["Background"].inputs["Color"])
    sc.world = world
    set_sun(sc, 40.0, 10.0, 1.0)
    sc.cycles.samples = 4
    both(sc, out, "background", res, times)
    res["cases"] = np.array(cases)
    res["times"] = np.array([(t[1], t[2]) for t in times])
    res["time_names"] = np.array([t[0] for t in times])
    np.savez(out, **{k: v for k, v in res.items() if v is not None})
    vem_lights.unregister()
    print("JOB OK")


if __name__ == "__main__":
    a = sys.argv[1:]
    main(a[0], int(a[1]) if len(a) > 1 else WIDTH, int(a[2]) if len(a) > 2 else SAMPLES,
         tuple(a[3].split(",")) if len(a) > 3 else HDRIS,
         tuple(int(x) for x in a[4].split(",")) if len(a) > 4 else COUNTS)
