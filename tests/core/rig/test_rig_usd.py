"""Rig ↔ USD: the pxr writer/reader round trip without Blender, and interchange with
Blender's own USD importer and exporter (UsdLux DistantLight, animated transform,
intensity, colour, angle)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from blender_helpers import run_blender
from conftest import ROOT


def _arrays(F=6, ids=(0, 3, 7), seed=4):
    from vem_lights.core.rig import arrays as rig_arrays
    from vem_lights.core.lights import Lights

    rng = np.random.default_rng(seed)
    frames = []
    for i in range(F):
        d = rng.normal(size=(len(ids), 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        frames.append((i, i / 25, Lights(np.array(ids), d, rng.uniform(0.05, 3, (len(ids), 3)),
                                         rng.uniform(1e-3, 0.2, len(ids)))))
    return rig_arrays.from_frames(frames, 25.0, 1.0)


def test_usd_round_trip_without_bpy(tmp_path):
    from vem_lights.core.rig import usd as rig_io_usd

    arr = _arrays()
    p = str(tmp_path / "rig.usda")
    rig_io_usd.write_usd(p, arr, np.arange(len(arr)) + 1.0, 25.0)
    back, tc, tcps = rig_io_usd.read_usd(p)
    assert tcps == 25.0 and tc.tolist() == [1, 2, 3, 4, 5, 6]
    assert back.ids.tolist() == [0, 3, 7] and back.fps == 25.0 and back.delay_frames == 1.0
    assert np.abs(back.directions - arr.directions).max() < 1e-5
    assert np.abs(back.rgb - arr.rgb).max() < 1e-5
    assert np.abs(back.solid_angle / arr.solid_angle - 1).max() < 1e-4
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.usda"]
    # The USD module used is Blender's bundled pxr, and the core never imported bpy for it.
    code = (f"import sys; sys.path.insert(0, {ROOT!r}); import numpy as np\n"
            "from vem_lights.core.rig import usd as rig_io_usd\n"
            f"rig_io_usd.read_usd({p!r}); print('bpy' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "False", r.stderr


def test_usdlux_convention_round_trip_and_values(tmp_path):
    from vem_lights.core.rig import usd as rig_io_usd

    rig_io_usd._pxr()   # puts Blender's bundled pxr on the path
    from pxr import Usd, UsdLux

    arr = _arrays(F=2)
    p = str(tmp_path / "spec.usdc")
    rig_io_usd.write_usd(p, arr, [10.0, 11.0], 24.0, convention="usdlux")
    stage = Usd.Stage.Open(p)
    light = UsdLux.DistantLight(stage.GetPrimAtPath("/VEMLights/VEM_Sun_0003"))
    diam = np.degrees(2 * np.arccos(1 - arr.solid_angle[0, 1] / (2 * np.pi)))
    # The Sun's Strength (= USD intensity here): the light's power spread over its cone.
    peak = arr.rgb[0, 1].max() * (1 + np.cos(np.radians(diam) / 2)) / 2
    assert light.GetIntensityAttr().Get(10.0) == pytest.approx(peak, rel=1e-6)
    assert light.GetAngleAttr().Get(10.0) == pytest.approx(diam, rel=1e-5)
    back, tc, tcps = rig_io_usd.read_usd(p)
    assert tcps == 24.0 and np.abs(back.rgb - arr.rgb).max() < 1e-5
    with pytest.raises(ValueError, match="convention"):
        rig_io_usd.write_usd(str(tmp_path / "x.usda"), arr, [1, 2], 24.0, convention="nits")


def test_usd_errors(tmp_path):
    from vem_lights.core.rig import usd as rig_io_usd

    with pytest.raises(ValueError, match="no such file"):
        rig_io_usd.read_usd(str(tmp_path / "missing.usda"))
    empty = tmp_path / "empty.usda"
    empty.write_text('#usda 1.0\ndef Xform "A" {}\n')
    with pytest.raises(ValueError, match="no UsdLux DistantLight"):
        rig_io_usd.read_usd(str(empty))


def test_blender_imports_our_usd_and_exports_what_we_read(tmp_path):
    """Our file through bpy.ops.wm.usd_import gives Suns with our directions (every frame: the
    importer animates transforms with a Transform Cache constraint) and our strength, colour
    and angle (first frame: Blender 5.0.1's importer brings light parameters in static); our
    baked rig through bpy.ops.wm.usd_export reads back with our reader, every frame."""
    from vem_lights.core.rig import usd as rig_io_usd

    arr = _arrays(F=4)
    ours = str(tmp_path / "ours.usda")
    rig_io_usd.write_usd(ours, arr, np.arange(4) + 1.0, 25.0)
    theirs = str(tmp_path / "blender.usda")
    res = run_blender(f"""
    from vem_lights.blender import rig_io, lamp_pool
    from vem_lights.core.pipeline.settings import Settings
    from vem_lights.core.rig import sun_params as sp
    sc = bpy.context.scene
    sc.render.fps, sc.render.fps_base = 25, 1.0
    # 1. Blender's importer on our file.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene; sc.render.fps = 25
    bpy.ops.wm.usd_import(filepath={ours!r})
    suns = sorted((o for o in bpy.data.objects if o.type == "LIGHT"), key=lambda o: o.name)
    names = [o.name for o in suns]
    imported = {{}}
    for f in (1, 3):
        sc.frame_set(f)
        dg = bpy.context.evaluated_depsgraph_get()
        imported[f] = [[list(o.evaluated_get(dg).matrix_world.col[2][:3]),
                        (o.evaluated_get(dg).data.energy * np.array(o.evaluated_get(dg).data.color)).tolist(),
                        o.evaluated_get(dg).data.angle] for o in suns]
    # 2. Our importer bakes it; Blender's exporter writes the baked rig.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene; sc.render.fps = 25
    n = rig_io.import_file(sc, {ours!r}, Settings())
    bpy.ops.wm.usd_export(filepath={theirs!r}, export_animation=True, selected_objects_only=False)
    done({{"names": names, "imported": imported, "n": n,
          "range": [sc.frame_start, sc.frame_end]}})
    """)
    assert len(res["names"]) == 3 and res["n"] == 4 and res["range"] == [1, 4]
    for f, rows in res["imported"].items():
        k = int(f) - 1
        for j, (z, rgb, angle) in enumerate(rows):
            assert np.allclose(z, arr.directions[k, j], atol=1e-4), "direction after Blender's USD import"
            if k > 0:
                continue
            want = 2 * np.arccos(1 - arr.solid_angle[k, j] / (2 * np.pi))
            # Strength = the light's power spread over its cone (sun_params.sun_strength)
            assert np.allclose(rgb, arr.rgb[k, j] * (1 + np.cos(want / 2)) / 2, rtol=1e-4, atol=1e-5), \
                "strength × colour after Blender's USD import"
            assert angle == pytest.approx(want, rel=1e-4)
    back, tc, _ = rig_io_usd.read_usd(theirs)
    assert len(back.ids) == 3 and tc[0] == 1 and tc[-1] == 4
    assert np.abs(back.directions - arr.directions).max() < 1e-4
    assert np.abs(back.rgb - arr.rgb).max() < 1e-4
