"""EEVEE: the world that shows the map lights nothing (world_reflections.eevee_gate), read back
from real EEVEE renders.

A diffuse plane (albedo 0.8) under one Sun, rendered 32×24 with one sample, shadows, ray tracing
and fast GI off (they change nothing here and cost minutes on a software GL). Lamps with a black
world are the reference; the world showing a noisy map (mean radiance ~1.5) with the lamps must
light the plane the same, with and without Reflections from the World, while the sky pixels are
the map: the same pixels as the ungated world, which in the same run lights the plane far more
(the control: the world's share, ≈ albedo × mean radiance ≈ 1.2 per pixel against the lamps'
~0.7, so the 1 % tolerance is two orders below what the gate must remove). The Cycles output is
untouched: Cycles' own renders are in test_blender_world_map.py.
"""
from blender_helpers import run_blender


def test_eevee_world_map_lights_nothing_and_the_camera_sees_it(tmp_path):
    res = run_blender(f"""
    import math
    import OpenImageIO as oiio
    from vem_lights.blender import compat, world_map, world_reflections as wr
    sc = bpy.context.scene
    sc.render.engine = compat.EEVEE
    ee = sc.eevee
    ee.taa_render_samples = 1
    ee.use_shadows = ee.use_raytracing = ee.use_fast_gi = False
    for o in [o for o in sc.objects if o.type in ("MESH", "LIGHT")]:
        bpy.data.objects.remove(o)
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 32, 24, 100
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.render.film_transparent = False
    me = bpy.data.meshes.new("plane")
    me.from_pydata([(-2, -2, 0), (2, -2, 0), (2, 2, 0), (-2, 2, 0)], [], [(0, 1, 2, 3)])
    plane = bpy.data.objects.new("plane", me); sc.collection.objects.link(plane)
    mat = bpy.data.materials.new("diffuse"); mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    me.materials.append(mat)
    sc.camera.location = (0.0, -3.0, 1.2)
    sc.camera.rotation_euler = (math.radians(70), 0.0, 0.0)     # plane below, sky in the top rows
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN")); sc.collection.objects.link(sun)
    sun.data.energy = 3.0
    sun.rotation_euler = (0.3, 0.2, 0.0)
    def render(name):
        sc.render.filepath = os.path.join({str(tmp_path)!r}, name + ".exr")
        bpy.ops.render.render(write_still=True)
        i = oiio.ImageInput.open(sc.render.filepath)
        r = np.asarray(i.read_image(0, 0, 0, 3, oiio.FLOAT)).reshape(24, 32, 3); i.close()
        return r
    black = bpy.data.worlds.new("black")
    black.use_nodes = True
    next(n for n in black.node_tree.nodes if n.type == "BACKGROUND").inputs["Color"].default_value = (0, 0, 0, 1)
    sc.world = black
    out = {{"lamps": render("lamps")}}
    rng = np.random.default_rng(7)
    m = rng.uniform(1.0, 2.0, (16, 32, 3)).astype(np.float32)
    world_map.LiveWorld().show(sc, m)           # what live mode and bakes do to the world
    sc.world.node_tree.nodes[wr.NODE].interpolation = "Closest"
    nt = sc.world.node_tree
    targets = sorted(n.target for n in nt.nodes if n.type == "OUTPUT_WORLD")
    out["gated"] = render("gated")
    sc.vem_lights.world_reflections = True
    out["reflections"] = render("reflections")
    spec = [o.data.specular_factor for o in sc.objects if o.type == "LIGHT"]
    sc.vem_lights.world_reflections = False
    wr.eevee_gate(sc.world, False)              # the control: the world as EEVEE saw it before
    out["ungated"] = render("ungated")
    off_targets = sorted(n.target for n in nt.nodes if n.type == "OUTPUT_WORLD")
    done({{"targets": targets, "off_targets": off_targets, "map_mean": float(m.mean()),
          "r": {{k: v.tolist() for k, v in out.items()}}}})
    """, timeout=900)
    import numpy as np

    assert res["targets"] == ["CYCLES", "EEVEE"] and res["off_targets"] == ["ALL"]
    r = {k: np.asarray(v) for k, v in res["r"].items()}
    plane, sky = (slice(14, 24), slice(None)), (slice(0, 3), slice(None))
    lamps = r["lamps"][plane]
    assert lamps.mean() > 0.3 and np.abs(r["lamps"][sky]).max() == 0.0
    world_share = r["ungated"][plane].mean() - lamps.mean()
    print(f"plane mean: lamps {lamps.mean():.4f}, ungated world + lamps {r['ungated'][plane].mean():.4f}")
    assert world_share > 0.5, "the control: an ungated world lights the plane"
    for k in ("gated", "reflections"):
        d = np.abs(r[k][plane] - lamps).max() / lamps.mean()
        print(f"{k}: plane max |world on − lamps only| / lamps mean = {d:.2e}")
        assert d <= 0.01, f"{k}: the world lights the plane in EEVEE ({d:.3f} of the lamps' light)"
        assert np.abs(r[k][sky] - r["ungated"][sky]).max() <= 1e-5, f"{k}: the sky shows the map"
    assert abs(r["gated"][sky].mean() - res["map_mean"]) < 0.2
