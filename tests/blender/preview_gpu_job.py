"""Subprocess job of test_preview_gpu / bench: builds a small Blender scene lit by VEM lamps,
renders it with the VEM Preview engine under several settings, dumps images and the extracted
inputs to OUT.npz. Usage: python preview_gpu_job.py OUT.npz"""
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
from vem_lights.core.sampling.sampler import sample_lights

RES = 128


def build_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    vem_lights.register()
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1, location=(0, 0, 1))
    bpy.ops.object.shade_smooth()
    mat = bpy.data.materials.new("glossy")
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.7, 0.3, 0.2, 1)
    bsdf.inputs["Roughness"].default_value = 0.3
    bpy.context.object.data.materials.append(mat)
    bpy.ops.mesh.primitive_plane_add(size=8)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location = (5.5, -4.5, 4.0)
    cam.rotation_euler = (mathutils.Vector((0, 0, 0.6)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    lights = sample_lights(read_image(paths.bundled_hdri("sunrise")), 144, sanitize=True)
    lamp_pool.apply_lights(sc, lights)
    extra = bpy.data.objects.new("Extra Sun", bpy.data.lights.new("Extra Sun", type="SUN"))
    extra.data.energy = 3.0
    extra.rotation_euler = (0.3, 0.2, 0.0)
    sc.collection.objects.link(extra)
    sc.render.engine = "VEM_PREVIEW"
    sc.render.resolution_x = sc.render.resolution_y = RES
    sc.render.resolution_percentage = 100
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    p = sc.vem_preview
    p.shadow_count, p.shadow_resolution = 16, 128
    return sc, lights


def render(sc, name, out):
    sc.render.filepath = f"{out}_{name}.exr"
    t = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    dt = time.perf_counter() - t
    img = read_image(sc.render.filepath)[::-1]        # file top row first -> GL bottom first
    return img, dt


def alpha(sc):
    """Alpha of the last render (Film Transparent: 1 on the geometry, 0 behind it)."""
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(sc.render.filepath)
    spec = inp.spec()
    px = np.asarray(inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)).reshape(spec.height, spec.width, -1)
    inp.close()
    return px[::-1, :, 3].copy()


def main(out):
    sc, lights = build_scene()
    res = {}
    p = sc.vem_preview
    p.light_source = "VEM"
    sc.render.film_transparent = True
    res["img_culled"], _ = render(sc, "culled", out)
    res["alpha_culled"] = alpha(sc)
    p.use_culling = False
    res["img_brute"], _ = render(sc, "brute", out)
    p.use_culling = True
    p.tonemap, p.tonemap_final = True, True
    res["img_tonemapped"], _ = render(sc, "tone", out)
    p.tonemap_final = False
    p.light_source = "ALL"
    res["img_all"], _ = render(sc, "all", out)
    dg = bpy.context.evaluated_depsgraph_get()
    ps = extract.preview_scene(dg, extract.camera_from_object(dg, sc.camera, RES, RES), RES, RES)
    for k in ps.__dataclass_fields__:
        res["scene_" + k] = np.asarray(getattr(ps, k))
    for src in ("VEM", "ALL"):
        lm = extract.sun_lights(dg, src)
        res[f"{src}_ids"], res[f"{src}_dirs"], res[f"{src}_rgb"] = lm.ids, lm.directions, lm.rgb
        res[f"{src}_angle"], res[f"{src}_casts"] = lm.angle, lm.casts
    res["pool_ids"], res["pool_dirs"], res["pool_rgb"] = lights.ids, lights.directions, lights.rgb
    res["pool_angle"], res["pool_solid"] = lights.angle, lights.solid_angle
    np.savez(out, **res)
    vem_lights.unregister()
    print("JOB OK")


if __name__ == "__main__":
    main(sys.argv[1])
