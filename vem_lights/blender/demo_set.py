"""A small set to light when no template .blend is given: a diffuse and a glossy sphere on a
plane, and a camera looking at them (the scene of benchmarks/cycles_accuracy.py)."""
import math

import bpy


def _material(name, base, metallic=0.0, rough=0.5):
    m = bpy.data.materials.new(name)
    p = m.node_tree.nodes.get("Principled BSDF") if m.node_tree else None
    if p is None:
        m.use_nodes = True
        p = m.node_tree.nodes["Principled BSDF"]
    p.inputs["Base Color"].default_value = (*base, 1.0)
    p.inputs["Metallic"].default_value = metallic
    p.inputs["Roughness"].default_value = rough
    return m


def _link(scene, name, mesh, loc, mat):
    obj = bpy.data.objects.new(name, mesh)
    obj.location = loc
    mesh.materials.append(mat)
    scene.collection.objects.link(obj)
    return obj


def build(scene):
    """Add the set's objects to ``scene`` (a black world: the lamps light it)."""
    import bmesh

    def sphere(name):
        me = bpy.data.meshes.new(name)
        bm = bmesh.new()
        bmesh.ops.create_uvsphere(bm, u_segments=48, v_segments=24, radius=0.6)
        bm.to_mesh(me)
        bm.free()
        for poly in me.polygons:
            poly.use_smooth = True
        return me

    plane = bpy.data.meshes.new("VEM Set Plane")
    plane.from_pydata([(-4, -4, 0), (4, -4, 0), (4, 4, 0), (-4, 4, 0)], [], [(0, 1, 2, 3)])
    _link(scene, "VEM Set Plane", plane, (0, 0, 0), _material("VEM Set Plane", (0.5, 0.5, 0.5), rough=1.0))
    _link(scene, "VEM Set Diffuse", sphere("VEM Set Diffuse"), (-0.75, 0, 0.6),
          _material("VEM Set Diffuse", (0.8, 0.8, 0.8), rough=1.0))
    _link(scene, "VEM Set Glossy", sphere("VEM Set Glossy"), (0.75, 0, 0.6),
          _material("VEM Set Glossy", (0.9, 0.9, 0.9), metallic=1.0, rough=0.3))
    cam = bpy.data.objects.new("VEM Set Camera", bpy.data.cameras.new("VEM Set Camera"))
    cam.location = (0.0, -4.2, 2.6)
    cam.rotation_euler = (math.radians(60), 0.0, 0.0)
    cam.data.lens = 40
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.world = black_world()
    return cam


def black_world(name="VEM Black"):
    """A world that emits nothing. A new world in Blender 5 is a node world whose Background
    emits 0.05 grey, which would light the set beside the lamps: its colour and strength go to 0."""
    w = bpy.data.worlds.get(name) or bpy.data.worlds.new(name)
    w.color = (0.0, 0.0, 0.0)
    if w.node_tree is not None:
        for n in w.node_tree.nodes:
            if n.type == "BACKGROUND":
                for link in list(n.inputs["Color"].links):
                    w.node_tree.links.remove(link)
                n.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
                n.inputs["Strength"].default_value = 0.0
    return w
