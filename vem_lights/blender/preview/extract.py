"""From an evaluated depsgraph to the preview's plain arrays: meshes, materials, camera, suns.

Lights: every Sun lamp the render sees (source "ALL", the default: what Cycles renders), or
only those of the "VEM Lights" collection (lamp_pool.py; source "VEM"). A Sun's direction
towards the light is its local +Z in world space; its rgb irradiance is what Cycles emits:
Strength × 2^Exposure × Color, × the blackbody colour when Use Temperature is on (W/m²); its
angle and Cast Shadow come along. Ids: a "VEM Sun NNNN" lamp keeps NNNN (its place in the
progressive sequence); other suns get FOREIGN_ID_BASE + k, ordered by name (light_sets keeps
them ahead of the sequence at their own power).
"""
import re

import numpy as np

from ...core.preview.light_sets import FOREIGN_ID_BASE, Lamps
from ...core.preview.scene import PreviewScene, dielectric_f0, material_params
from ..lamp_pool import COLLECTION

_VEM_NAME = re.compile(r"^VEM Sun (\d+)")


def lamp_rgb(light):
    """(3,) W/m² a Sun emits in Cycles: energy × 2^exposure × colour (× temperature colour)."""
    rgb = float(light.energy) * 2.0 ** float(getattr(light, "exposure", 0.0)) * np.array(light.color, np.float64)
    if getattr(light, "use_temperature", False):
        rgb = rgb * np.array(light.temperature_color, np.float64)
    return rgb


def sun_lights(depsgraph, source="ALL"):
    """Lamps (light_sets.Lamps) of the suns the preview lights the scene with."""
    found = []
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type != "LIGHT" or ob.data.type != "SUN":
            continue
        orig = ob.original
        in_pool = any(c.name == COLLECTION for c in orig.users_collection)
        m = np.array(inst.matrix_world, dtype=np.float64)
        d = m[:3, :3] @ np.array([0.0, 0.0, 1.0])
        nd = np.linalg.norm(d)
        if nd == 0:
            continue
        found.append((in_pool, orig.name, d / nd, lamp_rgb(ob.data), float(ob.data.angle),
                      bool(ob.data.use_shadow)))
    if source == "VEM":
        found = [f for f in found if f[0]]
    vem, other = [], []
    for _, name, *rest in found:
        mt = _VEM_NAME.match(name)
        (vem if mt else other).append((int(mt.group(1)) if mt else name, *rest))
    vem.sort(key=lambda t: t[0])
    other.sort(key=lambda t: t[0])
    ids = [t[0] for t in vem] + [FOREIGN_ID_BASE + k for k in range(len(other))]
    rows = vem + other
    if not rows:
        return Lamps.of(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
    return Lamps.of(ids, [t[1] for t in rows], [t[2] for t in rows], [t[3] for t in rows],
                    [t[4] for t in rows])


def _socket(node, name, default):
    s = node.inputs.get(name)
    return s.default_value if s is not None and hasattr(s, "default_value") else default


def material_of(mat):
    """(kd, ks, n) of a Blender material: its Principled BSDF's Base Color / Roughness /
    Metallic / IOR / Specular IOR Level, a Diffuse BSDF as Lambert, else the material's viewport display values."""
    if mat is None:
        return material_params((0.8, 0.8, 0.8), 0.5)
    if mat.use_nodes and mat.node_tree is not None:
        for node in mat.node_tree.nodes:
            if node.type == "BSDF_PRINCIPLED":
                f0 = dielectric_f0(_socket(node, "IOR", 1.5), _socket(node, "Specular IOR Level", 0.5))
                return material_params(tuple(_socket(node, "Base Color", (0.8, 0.8, 0.8, 1)))[:3],
                                       _socket(node, "Roughness", 0.5), _socket(node, "Metallic", 0.0),
                                       f0=f0)
            if node.type == "BSDF_DIFFUSE":
                return material_params(tuple(_socket(node, "Color", (0.8, 0.8, 0.8, 1)))[:3], 1.0,
                                       lambert=True)
    return material_params(tuple(mat.diffuse_color)[:3], mat.roughness, mat.metallic)


def meshes(depsgraph):
    """(positions (T, 3, 3), normals (T, 3, 3), material (T,), kd, ks, gloss) in world space."""
    pos, nrm, mats = [], [], []
    table, index = [], {}
    for inst in depsgraph.object_instances:
        ob = inst.object
        if ob.type not in {"MESH", "CURVE", "SURFACE", "META", "FONT"}:
            continue
        me = ob.to_mesh()
        try:
            me.calc_loop_triangles()
            nt = len(me.loop_triangles)
            if nt == 0:
                continue
            co = np.empty(len(me.vertices) * 3, np.float32)
            me.vertices.foreach_get("co", co)
            tv = np.empty(nt * 3, np.int64)
            me.loop_triangles.foreach_get("vertices", tv)
            tl = np.empty(nt * 3, np.int64)
            me.loop_triangles.foreach_get("loops", tl)
            tm = np.empty(nt, np.int64)
            me.loop_triangles.foreach_get("material_index", tm)
            cn = np.empty(len(me.loops) * 3, np.float32)
            me.corner_normals.foreach_get("vector", cn)
            m = np.array(inst.matrix_world, dtype=np.float64)
            p = co.reshape(-1, 3)[tv].astype(np.float64) @ m[:3, :3].T + m[:3, 3]
            nm = np.linalg.inv(m[:3, :3]).T
            n = cn.reshape(-1, 3)[tl].astype(np.float64) @ nm.T
            n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
            slots = [s.material for s in ob.material_slots] or [None]
            local = []
            for mat in slots:
                key = mat.name if mat is not None else None
                if key not in index:
                    index[key] = len(table)
                    table.append(material_of(mat))
                local.append(index[key])
            pos.append(p.reshape(-1, 3, 3))
            nrm.append(n.reshape(-1, 3, 3))
            mats.append(np.asarray(local)[np.clip(tm, 0, len(local) - 1)])
        finally:
            ob.to_mesh_clear()
    if not pos:
        table = table or [material_params((0.8, 0.8, 0.8), 0.5)]
        return (np.zeros((0, 3, 3)), np.zeros((0, 3, 3)), np.zeros(0, np.int64),
                np.array([t[0] for t in table]), np.array([t[1] for t in table]), np.array([t[2] for t in table]))
    return (np.concatenate(pos), np.concatenate(nrm), np.concatenate(mats),
            np.array([t[0] for t in table]), np.array([t[1] for t in table]), np.array([t[2] for t in table]))


def camera_from_object(depsgraph, cam, width, height):
    """(view_proj, position, forward, ortho) of a camera object for a width×height frame."""
    r = depsgraph.scene.render
    cam = cam.evaluated_get(depsgraph)
    proj = np.array(cam.calc_matrix_camera(depsgraph, x=width, y=height,
                                           scale_x=r.pixel_aspect_x, scale_y=r.pixel_aspect_y))
    mw = np.array(cam.matrix_world, dtype=np.float64)
    view = np.linalg.inv(mw)
    fwd = -mw[:3, 2] / np.linalg.norm(mw[:3, 2])
    return proj @ view, mw[:3, 3].copy(), fwd, cam.data.type == "ORTHO"


def camera_from_view(region_data):
    """(view_proj, position, forward, ortho) of a 3D viewport."""
    view = np.array(region_data.view_matrix, dtype=np.float64)
    win = np.array(region_data.window_matrix, dtype=np.float64)
    inv = np.linalg.inv(view)
    fwd = -inv[:3, 2] / np.linalg.norm(inv[:3, 2])
    return win @ view, inv[:3, 3].copy(), fwd, not region_data.is_perspective


def preview_scene(depsgraph, camera, width, height):
    """PreviewScene of the depsgraph seen by camera = (view_proj, pos, forward, ortho)."""
    p, n, m, kd, ks, ex = meshes(depsgraph)
    vp, pos, fwd, ortho = camera
    return PreviewScene(p, n, m, kd, ks, ex, vp, pos, fwd, bool(ortho), int(width), int(height))


def _background_node(world):
    """The Background node feeding the world's active output, or None."""
    nt = getattr(world, "node_tree", None)
    if nt is None:
        return None
    for node in nt.nodes:
        if node.type == "OUTPUT_WORLD" and node.is_active_output:
            links = node.inputs["Surface"].links
            if links and links[0].from_node.type == "BACKGROUND":
                return links[0].from_node
    return None


def world_background(scene):
    """What the render shows behind the geometry: None with Film Transparent (alpha 0, as Cycles
    writes it), else {"colour": linear rgb, "image": an equirectangular bpy Image or None, "key"}:
    the world's Background node, Color × Strength (an Environment Texture's image linked into
    Color: the map × Strength), or the world's viewport colour without nodes; no world: black."""
    if scene.render.film_transparent:
        return None
    world = scene.world
    if world is None:
        return {"colour": (0.0, 0.0, 0.0), "image": None, "key": None}
    bg = _background_node(world)
    if bg is None:
        return {"colour": tuple(world.color), "image": None, "key": None}
    strength = float(bg.inputs["Strength"].default_value)
    col = bg.inputs["Color"]
    if col.links and col.links[0].from_node.type == "TEX_ENVIRONMENT" and col.links[0].from_node.image:
        img = col.links[0].from_node.image
        # vem_generation: live mode rewrote the pixels (blender/world_map.py), the texture is stale
        return {"colour": (strength,) * 3, "image": img,
                "key": (img.name_full, img.filepath, img.get("vem_generation", 0))}
    return {"colour": tuple(strength * float(c) for c in tuple(col.default_value)[:3]), "image": None,
            "key": None}
