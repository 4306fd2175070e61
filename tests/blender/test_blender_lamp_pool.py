"""The lamp pool in Blender: grow/shrink by id with no orphans, the bulk path writes what the
naive path writes, and the depsgraph (what renders) sees the values."""
from blender_helpers import run_blender


def test_pool_grow_shrink_bulk_and_evaluated():
    res = run_blender("""
    from vem_lights.blender import lamp_pool
    from vem_lights.core.lights import Lights
    from vem_lights.core.rig import sun_params as sp
    sc = bpy.context.scene
    rng = np.random.default_rng(0)
    def lights(ids):
        d = rng.normal(size=(len(ids), 3)); d /= np.linalg.norm(d, axis=1, keepdims=True)
        return Lights(np.array(ids), d, rng.uniform(0, 3, (len(ids), 3)), rng.uniform(1e-3, 0.2, len(ids)))
    out = {}
    # A foreign object in the collection and a foreign Sun elsewhere must be left alone.
    l0 = lights(range(40))
    lamp_pool.apply_lights(sc, l0)
    coll = lamp_pool.collection(sc)
    cube = bpy.data.objects["Cube"]; coll.objects.link(cube)
    user_sun = bpy.data.objects.new("User Sun", bpy.data.lights.new("User Sun", "SUN"))
    sc.collection.objects.link(user_sun); user_sun.data.energy = 7.0
    l1 = lights([0, 1, 2, 5, 8, 41])
    lamp_pool.apply_lights(sc, l1, intensity_scale=2.0, rotation_offset=0.3)
    out["names"] = sorted(o.name for o in coll.objects)
    out["orphans"] = sum(1 for l in bpy.data.lights if l.users == 0)
    out["user_sun_energy"] = user_sun.data.energy
    p = lamp_pool.read_params(sc)
    want = sp.sun_params(l1, 2.0, 0.3)
    order = np.argsort(want.ids)
    out["bulk_vs_params"] = max(float(np.abs(getattr(p, k) - getattr(want, k)[order]).max())
                                for k in ("euler", "energy", "color", "angle"))
    # Evaluated copies (what Cycles/EEVEE get) carry the new values.
    dg = bpy.context.evaluated_depsgraph_get(); dg.update()
    ev = [lamp_pool.lamps(sc)[int(i)].evaluated_get(dg) for i in want.ids[order]]
    z = np.array([tuple(o.matrix_world.col[2][:3]) for o in ev])
    dirs = l1.directions[order]
    c, s = np.cos(0.3), np.sin(0.3)
    rot = np.stack([c*dirs[:,0]-s*dirs[:,1], s*dirs[:,0]+c*dirs[:,1], dirs[:,2]], 1)
    out["eval_dir_err"] = float(np.abs(z - rot).max())
    # Strength × colour is the power × intensity × the cone factor (1 + cos a)/2 of the Sun's angle
    e = np.array([o.data.energy * np.array(o.data.color) / sp.cone_factor(o.data.angle) for o in ev])
    out["eval_rgb_err"] = float(np.abs(e - 2.0 * l1.rgb[order]).max())
    # Shadow budget: only the 2 strongest.
    lamp_pool.apply_lights(sc, l1, shadow_count=2)
    p = lamp_pool.read_params(sc)
    out["shadows"] = int(p.shadow.sum())
    # Naive path gives the same values as the bulk path.
    l2 = lights([0, 1, 2, 5, 8, 41])
    lamp_pool.apply_lights(sc, l2); pb = lamp_pool.read_params(sc)
    lamp_pool.apply_lights_naive(sc, l2); pn = lamp_pool.read_params(sc)
    out["bulk_vs_naive"] = max(float(np.abs(getattr(pb, k) - getattr(pn, k)).max()) for k in ("euler", "energy", "color", "angle"))
    lamp_pool.clear(sc)
    out["after_clear"] = [len(bpy.data.lights), bpy.data.collections.get("VEM Lights") is None, "Cube" in bpy.data.objects]
    done(out)
    """)
    assert res["names"] == ["Cube"] + [f"VEM Sun {i:04d}" for i in (0, 1, 2, 5, 8, 41)]
    assert res["orphans"] == 0 and res["user_sun_energy"] == 7.0
    assert res["bulk_vs_params"] < 1e-5 and res["bulk_vs_naive"] < 1e-5
    assert res["eval_dir_err"] < 1e-5 and res["eval_rgb_err"] < 1e-4
    assert res["shadows"] == 2
    # The Cube was linked into the collection too, so the collection stays; only lamps go.
    assert res["after_clear"][0] == 2 and res["after_clear"][2]
