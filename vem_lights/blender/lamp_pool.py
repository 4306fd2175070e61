"""The "VEM Lights" collection of Sun lamps, one per light id, updated in bulk.

Lamp ``VEM Sun 0007`` (object and its Sun data, same name, custom property ``vem_light_id``)
is light 7 of the fixed point sequence for its whole life. ``apply_params`` grows and shrinks
the pool to the frame's ids (reusing lamps; removing an object removes its light data, so no
orphans are left) and writes every lamp's rotation, strength, colour, angle and shadow flag:

* rotation through ``collection.objects.foreach_set`` (one call for all lamps),
* energy/colour/angle/shadow through ``bpy.data.lights.foreach_get/foreach_set`` (the whole
  collection; rows of other lights are read back unchanged),
  except ``angle`` when the file holds lights other than Suns (set per lamp then),
* then one ``update_tag`` per lamp object and light, because foreach_set does not tag the
  depsgraph. The object↔row mapping is cached and checked by ``session_uid`` every call.

Values are those of core.sun_params (W/m², radians).
"""
import bpy
import numpy as np

from ..core.rig import sun_params as sp

COLLECTION = "VEM Lights"
ID_PROP = "vem_light_id"


def lamp_name(light_id):
    return f"VEM Sun {int(light_id):04d}"


def collection(scene, create=True):
    coll = bpy.data.collections.get(COLLECTION)
    if coll is None:
        if not create:
            return None
        coll = bpy.data.collections.new(COLLECTION)
    if create and coll.name not in scene.collection.children:
        scene.collection.children.link(coll)
    return coll


def lamps(scene):
    """{light id: lamp object} of the pool."""
    coll = collection(scene, create=False)
    if coll is None:
        return {}
    out = {}
    for obj in coll.objects:
        if obj.type == "LIGHT" and ID_PROP in obj:
            out[int(obj[ID_PROP])] = obj
    return out


def _remove(obj):
    data = obj.data
    bpy.data.objects.remove(obj, do_unlink=True)
    if data is not None and data.users == 0:
        bpy.data.lights.remove(data)


def ensure(scene, ids):
    """Make the pool hold exactly lamps for ``ids``; returns {id: object}."""
    coll = collection(scene)
    have = lamps(scene)
    want = {int(i) for i in ids}
    for lid in set(have) - want:
        _remove(have.pop(lid))
    for lid in sorted(want - set(have)):
        name = lamp_name(lid)
        old = bpy.data.objects.get(name)
        if old is not None and (old.type != "LIGHT" or ID_PROP not in old):
            old.name = name + ".user"   # a foreign object holds the name: keep it, renamed
        elif old is not None:
            _remove(old)                 # a stale lamp outside the collection
        data = bpy.data.lights.new(name, type="SUN")
        obj = bpy.data.objects.new(name, data)
        obj[ID_PROP] = lid
        obj.rotation_mode = "XYZ"
        if getattr(getattr(scene, "vem_lights", None), "world_reflections", False):
            from . import world_reflections
            world_reflections.lamp(obj, True)
        coll.objects.link(obj)
        have[lid] = obj
    _CACHE.clear()
    return have


def clear(scene):
    """Remove every lamp of the pool and the collection itself (no orphan data left)."""
    coll = collection(scene, create=False)
    if coll is None:
        return
    for obj in list(coll.objects):
        if ID_PROP in obj:
            _remove(obj)
    if len(coll.objects) == 0 and len(coll.children) == 0:
        bpy.data.collections.remove(coll)
    _CACHE.clear()


def clear_animation(scene):
    """Drop baked animation from the lamps (live and linked playback write values directly);
    the rig action goes too once nothing uses it (no orphan left)."""
    n = 0
    for obj in lamps(scene).values():
        for idb in (obj, obj.data):
            if idb.animation_data is not None:
                idb.animation_data_clear()
                n += 1
    act = bpy.data.actions.get("VEM Rig")
    if act is not None and act.users == 0:
        bpy.data.actions.remove(act)
    return n


_CACHE = {}
_OBJECT = {"OBJECT"}


def _uids(coll_prop):
    n = len(coll_prop)
    a = np.empty(n, dtype=np.int32)   # RNA ints: a raw copy, no per-element conversion
    if n:
        coll_prop.foreach_get("session_uid", a)
    return a


def _mapping(scene, ids):
    """Rows for the bulk writes: (coll.objects order → param row, bpy.data.lights row → param
    row, objects, lights); rebuilt when the pool, the collection or bpy.data.lights changed."""
    coll = collection(scene)
    obj_uids, light_uids = _uids(coll.objects), _uids(bpy.data.lights)
    key = (scene.name, tuple(ids))
    c = _CACHE.get(key)
    if c is not None and np.array_equal(c["obj_uids"], obj_uids) and np.array_equal(c["light_uids"], light_uids):
        return c
    have = lamps(scene)
    if set(have) != set(int(i) for i in ids):
        have = ensure(scene, ids)
        obj_uids, light_uids = _uids(coll.objects), _uids(bpy.data.lights)
    row_of_id = {int(i): k for k, i in enumerate(ids)}
    uid_row = {have[i].session_uid: row_of_id[i] for i in row_of_id}
    luid_row = {have[i].data.session_uid: row_of_id[i] for i in row_of_id}
    obj_rows = np.array([uid_row.get(int(u), -1) for u in obj_uids], dtype=np.int64)
    light_rows = np.array([luid_row.get(int(u), -1) for u in light_uids], dtype=np.int64)
    objs = [have[int(i)] for i in ids]
    # Sun-only properties (angle) can go through bpy.data.lights only when every light is a Sun.
    all_suns = all(l.type == "SUN" for l in bpy.data.lights)
    c = {"obj_uids": obj_uids, "light_uids": light_uids, "obj_rows": obj_rows, "light_rows": light_rows,
         "coll": coll, "objects": objs, "lights": [o.data for o in objs], "all_suns": all_suns,
         # bound methods, looked up once: the tags are most of the per-frame cost
         "obj_tags": [o.update_tag for o in objs], "light_tags": [o.data.update_tag for o in objs]}
    _CACHE.clear()
    _CACHE[key] = c
    return c


def _bulk(coll_prop, attr, rows, values, width):
    """Write values[rows] into coll_prop's attr for rows ≥ 0, keeping other rows as they are."""
    n = len(rows)
    mine = rows >= 0
    dtype = bool if values.dtype == bool else np.float32
    if mine.all():
        buf = np.ascontiguousarray(values[rows].reshape(n * width), dtype=dtype)
    else:
        buf = np.empty(n * width, dtype=dtype)
        coll_prop.foreach_get(attr, buf)
        buf = buf.reshape(n, width) if width > 1 else buf
        buf[mine] = values[rows[mine]].reshape(-1, width) if width > 1 else values[rows[mine]]
        buf = buf.reshape(-1)
    coll_prop.foreach_set(attr, buf)


def apply_params(scene, params, tag=True):
    """Set the pool to one frame's core.sun_params.SunParams (bulk writes, then tags)."""
    m = _mapping(scene, [int(i) for i in params.ids])
    if len(params) == 0:
        return m["coll"]
    _bulk(m["coll"].objects, "rotation_euler", m["obj_rows"], params.euler, 3)
    lights = bpy.data.lights
    _bulk(lights, "energy", m["light_rows"], params.energy, 1)
    _bulk(lights, "color", m["light_rows"], params.color, 3)
    if m["all_suns"]:
        _bulk(lights, "angle", m["light_rows"], params.angle, 1)
    else:   # other light types present: set the Sun angles one by one
        for d, a in zip(m["lights"], params.angle.tolist()):
            d.angle = a
    _bulk(lights, "use_shadow", m["light_rows"], params.shadow, 1)
    if tag:
        for t in m["obj_tags"]:
            t(refresh=_OBJECT)     # transform only: half the evaluation cost of a full tag
        for t in m["light_tags"]:
            t()
    return m["coll"]


def apply_lights(scene, lights, intensity_scale=1.0, rotation_offset=0.0, shadow_count=-1):
    """Make the pool show one frame of core.lights.Lights (and the panel its count and, when the
    pipeline measured it, its rendered error)."""
    show_count(scene, lights)
    return apply_params(scene, sp.sun_params(lights, intensity_scale, rotation_offset, shadow_count))


def show_count(scene, lights):
    p = getattr(scene, "vem_lights", None)
    if p is None:
        return
    err = lights.meta.get("raw", lights).meta.get("render_error") if lights.meta else None
    # The count the pipeline drew (meta['n']): during a change's cross-fade the pool also holds
    # the old set's fading lamps, which are not part of it.
    p.chosen_lights = int(lights.meta.get("n", len(lights))) if lights.meta else len(lights)
    p.estimated_error_pct = -1.0 if err is None else 100.0 * float(err)


def apply_lights_naive(scene, lights, intensity_scale=1.0, rotation_offset=0.0, shadow_count=-1):
    """Per-property RNA writes (the baseline the benchmark compares the bulk path with)."""
    p = sp.sun_params(lights, intensity_scale, rotation_offset, shadow_count)
    have = lamps(scene)
    if set(have) != set(int(i) for i in p.ids):
        have = ensure(scene, p.ids)
    for k, lid in enumerate(p.ids):
        obj = have[int(lid)]
        obj.rotation_euler = p.euler[k]
        d = obj.data
        d.energy = p.energy[k]
        d.color = p.color[k]
        d.angle = p.angle[k]
        d.use_shadow = bool(p.shadow[k])


def read_params(scene):
    """The pool's current values as SunParams (ids sorted) — for export and tests."""
    have = lamps(scene)
    ids = np.array(sorted(have), dtype=np.int64)
    objs = [have[int(i)] for i in ids]
    return sp.SunParams(ids,
                        np.array([tuple(o.rotation_euler) for o in objs]).reshape(-1, 3),
                        np.array([o.data.energy for o in objs], dtype=np.float64),
                        np.array([tuple(o.data.color) for o in objs]).reshape(-1, 3),
                        np.array([o.data.angle for o in objs], dtype=np.float64),
                        np.array([o.data.use_shadow for o in objs], dtype=bool))
