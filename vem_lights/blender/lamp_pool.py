"""The "VEM Lights" collection of Sun lamps, one per light id, reused across updates."""
import math

import bpy
import numpy as np

COLLECTION = "VEM Lights"


def lamp_name(light_id):
    return f"VEM Sun {int(light_id):04d}"


def _collection(scene):
    coll = bpy.data.collections.get(COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(COLLECTION)
    if coll.name not in scene.collection.children:
        scene.collection.children.link(coll)
    return coll


def apply_lights(scene, lights, intensity_scale=1.0, rotation_offset=0.0):
    """Make the pool hold exactly these lights: create/reuse lamps by id, remove extra ones
    (with their light data, so no orphans are left), set rotation, strength, colour, angle."""
    coll = _collection(scene)
    wanted = {lamp_name(i) for i in lights.ids}
    for obj in list(coll.objects):
        if obj.name not in wanted:
            data = obj.data
            bpy.data.objects.remove(obj, do_unlink=True)
            if data is not None and data.users == 0:
                bpy.data.lights.remove(data)
    c, s = math.cos(rotation_offset), math.sin(rotation_offset)
    strength = lights.strength * intensity_scale
    colour = lights.colour
    angle = lights.angle
    for k, lid in enumerate(lights.ids):
        name = lamp_name(lid)
        obj = bpy.data.objects.get(name)
        if obj is None:
            data = bpy.data.lights.new(name, type="SUN")
            obj = bpy.data.objects.new(name, data)
            coll.objects.link(obj)
        d = lights.directions[k]
        d = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1], d[2]])
        # A Sun shines along its local −Z: rotate +Z onto the direction towards the light.
        obj.rotation_mode = "XYZ"
        theta = math.acos(max(-1.0, min(1.0, d[2])))
        phi = math.atan2(d[1], d[0])
        obj.rotation_euler = (0.0, theta, phi)
        # Blender colours stay in [0, 1]: put the channel maximum into the strength.
        obj.data.color = tuple(float(v) for v in np.clip(colour[k] / max(colour[k].max(), 1e-12), 0, None))
        obj.data.energy = float(strength[k] * max(colour[k].max(), 1e-12))
        obj.data.angle = float(min(angle[k], math.pi))
    return coll
