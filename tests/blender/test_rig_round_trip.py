"""JSON and USD export → import round trips are exact within float precision: key times,
directions, power and colour, for any scene/VEM frame-rate pair and any start frame."""
import numpy as np
import pytest

from blender_helpers import run_blender

pytestmark = pytest.mark.fault

CASES = [(24.0, 25.0, 1), (25.0, 25.0, 0), (30.0, 24.0, 101), (23.976, 30.0, -5), (50.0, 12.5, 7)]


@pytest.mark.parametrize("fmt", ["json", "usda"])
def test_export_import_round_trip(tmp_path, fmt):
    res = run_blender(f"""
    from vem_lights.blender import keyframes, rig_io, settings, lamp_pool
    from vem_lights.core.rig import arrays as rig_arrays
    from vem_lights.blender.rig_io import scene_arrays
    out = []
    for k, (sfps, vfps, start) in enumerate({CASES!r}):
        bpy.ops.wm.read_factory_settings(use_empty=True)
        sc = bpy.context.scene
        sc.render.fps, sc.render.fps_base = int(round(sfps)), round(sfps) / sfps
        sc.frame_start = start
        rng = np.random.default_rng(k)
        F, L = 12, 5
        d = rng.normal(size=(F, L, 3)); d /= np.linalg.norm(d, axis=2, keepdims=True)
        rgb = rng.uniform(0.1, 5.0, (F, L, 3))
        solid = rng.uniform(1e-4, 1e-2, (F, L))
        arr = rig_arrays.RigArrays(np.arange(L) * 3, d, rgb, solid, np.ones((F, L), bool), np.arange(F),
                                   np.arange(F) / vfps, np.zeros(F, bool), vfps, 0.0)
        keyframes.bake_arrays(sc, arr, frame_start=start, compensate_delay=False)
        a0, x0, _ = scene_arrays(sc)
        fs0, fe0 = sc.frame_start, sc.frame_end
        path = os.path.join({str(tmp_path)!r}, f"rig{{k}}.{fmt}")
        (rig_io.export_json if "{fmt}" == "json" else rig_io.export_usd)(sc, path)
        lamp_pool.clear_animation(sc)
        keyframes.remove_rig_action(sc)
        s = settings.from_scene(sc)
        rig_io.import_file(sc, path, s)
        a1, x1, _ = scene_arrays(sc)
        out.append({{"case": [sfps, vfps, start], "keys": float(np.abs(x1 - x0).max()) if len(x1) == len(x0) else 1e9,
                    "n": [len(x0), len(x1)], "dir": float(np.abs(a1.directions - a0.directions).max()),
                    "rgb": float((np.abs(a1.rgb - a0.rgb) / np.maximum(a0.rgb, 1e-6)).max()),
                    "range": [fs0, fe0, sc.frame_start, sc.frame_end], "x0": float(x0[0]),
                    "step": float(x0[1] - x0[0])}})
    done(out)
    """)
    for r in res:
        assert r["n"][0] == r["n"][1] == 12, r
        sfps, vfps, start = r["case"]
        assert r["x0"] == pytest.approx(start) and r["step"] == pytest.approx(sfps / vfps, rel=1e-6), r
        assert r["keys"] < 1e-3, r
        assert r["dir"] < 1e-5 and r["rgb"] < 1e-5, r
        assert r["range"][:2] == r["range"][2:], r
