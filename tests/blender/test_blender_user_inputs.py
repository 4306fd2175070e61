"""The panel's operators on inputs users bring: a mirror-ball photo with a Calibration preset
(Sample Lights must remap it as a bake does, not sample the ball as a lat-long map), a 1-pixel
high map, a multi-layer render, a corrupt EXR, a folder, malformed rig files for Import VEM Rig,
Export VEM Rig onto a folder or under a file, Link Rig to Playback of a missing rig, Start Live
on a recording that is not there, and a sequence whose first file is a slate of another
size for Bake Rig. Valid inputs work; each bad
one is one Blender error naming the file and what is wrong."""
import json

import numpy as np
import pytest

from blender_helpers import run_blender

pytestmark = pytest.mark.fault


def write_exr(path, channels):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {k: np.ascontiguousarray(v, np.float32) for k, v in channels.items()}).write(str(path))


def test_operators_on_user_inputs(tmp_path, bundled_maps):
    from vem_eval import synthetic
    from vem_lights.core.calibration.camera_preset import load_preset
    from vem_lights.core.envmap import box_downsample

    preset = load_preset("mirror_ball_1024")
    rays, ok = synthetic.rays_mirror_ball(1024, 1024, 511.5, 511.5, 500.0, 1)
    ball = synthetic.render_probe(box_downsample(bundled_maps["interior"], 2), rays, ok, ss=1,
                                  orientation=preset.orientation)
    write_exr(tmp_path / "ball.exr", {"RGB": ball})
    small = box_downsample(bundled_maps["courtyard"], 8)
    write_exr(tmp_path / "thin.exr", {"RGB": small[20:21]})
    write_exr(tmp_path / "render.exr", {**{f"ViewLayer.Combined.{c}": small[..., i] for i, c in enumerate("RGB")},
                                        "ViewLayer.Depth.Z": small[..., 0]})
    (tmp_path / "corrupt.exr").write_bytes(b"\x76\x2f\x31\x01" + b"\x02\x00\x00\x00" + b"\xff" * 64)
    seq = tmp_path / "seq"
    seq.mkdir()
    write_exr(seq / "shot.0001.exr", {"RGB": small[::2, ::2]})            # a slate of another size
    for n in range(2, 9):
        write_exr(seq / f"shot.{n:04d}.exr", {"RGB": np.roll(small, 2 * n, axis=1)})
    rig = {"format": "vem-lights-rig", "version": 1, "fps": 25.0, "frames": [
        {"index": 0, "time": 0.0, "lights": [{"id": 0, "direction": [0, 0, 1], "rgb": [1, 1, 1], "solid_angle": 0.1}]}]}
    bad_rig = json.loads(json.dumps(rig))
    bad_rig["frames"][0]["lights"][0]["direction"] = [float("nan"), 0, 1]
    (tmp_path / "nan.json").write_text(json.dumps(bad_rig))
    (tmp_path / "deep.json").write_text("[" * 100000 + "]" * 100000)
    (tmp_path / "bom.json").write_text(json.dumps(rig), encoding="utf-8-sig")

    res = run_blender(f"""
    from vem_lights.blender import lamp_pool
    from vem_lights.blender.settings import from_scene
    from vem_lights.core.pipeline.build import read_still, sample_image
    from vem_lights.core.rig import sun_params as sp

    sc = bpy.context.scene
    p = sc.vem_lights
    out = {{}}

    def run(op, **kw):
        try:
            return sorted(op(**kw)), ""
        except RuntimeError as exc:      # an ERROR report raises in the background
            return ["CANCELLED"], str(exc)

    def lamps():
        q = lamp_pool.read_params(sc)
        order = np.argsort(q.ids)
        return q.ids[order], sp.euler_to_direction(q.euler)[order]

    p.source_kind, p.source_path, p.calibration, p.light_count = "IMAGE", {str(tmp_path / "ball.exr")!r}, "mirror_ball_1024", 16
    out["ball"] = run(bpy.ops.vem.sample_image)
    ids, dirs = lamps()
    ref = sample_image(read_still(from_scene(sc))[0], from_scene(sc))
    k = np.argsort(ref.ids)
    out["ball_same"] = bool(np.array_equal(ids, ref.ids[k]) and np.abs(dirs - ref.directions[k]).max() < 1e-5)
    p.calibration = "NONE"
    for name in ("thin", "render", "corrupt"):
        p.source_path = {str(tmp_path)!r} + f"/{{name}}.exr"
        out[name] = run(bpy.ops.vem.sample_image)
    for name in ("nan", "deep", "bom"):
        out[name] = run(bpy.ops.vem.import_rig, filepath={str(tmp_path)!r} + f"/{{name}}.json")
    p.source_path = {str(seq)!r}
    out["sample_folder"] = run(bpy.ops.vem.sample_image)
    out["export_folder"] = run(bpy.ops.vem.export_rig, filepath={str(tmp_path)!r})
    out["export_under_file"] = run(bpy.ops.vem.export_rig, filepath={str(tmp_path / "thin.exr" / "rig.json")!r})
    p.source_kind, p.source_path = "RIG", {str(tmp_path / "gone.json")!r}
    out["link_missing"] = run(bpy.ops.vem.link_playback, enable=True)
    p.source_kind, p.source_path = "LIVE", {str(tmp_path / "missing.mp4")!r}
    out["live"] = run(bpy.ops.vem.live_start)
    out["live_status"] = p.live_status
    p.source_kind, p.source_path, p.light_count = "SEQUENCE", {str(seq / "shot.####.exr")!r}, 8
    p.bake_blend_path = {str(tmp_path / "baked.blend")!r}
    out["bake"] = run(bpy.ops.vem.bake)
    out["bake_report"] = p.last_report
    done(out)
    """, timeout=600)
    assert res["ball"] == [["FINISHED"], ""] and res["ball_same"], res
    assert res["thin"][0] == ["FINISHED"] and res["render"][0] == ["FINISHED"], res
    assert res["corrupt"][0] == ["CANCELLED"] and "corrupt.exr" in res["corrupt"][1], res["corrupt"]
    assert res["nan"][0] == ["CANCELLED"] and "frames[0].lights[0].direction[0]: nan" in res["nan"][1], res["nan"]
    assert res["deep"][0] == ["CANCELLED"] and "nested too deeply" in res["deep"][1], res["deep"]
    assert res["bom"][0] == ["FINISHED"], res["bom"]
    assert res["deep"][1].count("deep.json") == 1, res["deep"]           # the file named once
    assert "seq: a folder, not one image" in res["sample_folder"][1], res["sample_folder"]
    assert f"{tmp_path}: is a folder; the rig file needs a file name" in res["export_folder"][1], res["export_folder"]
    assert "thin.exr is a file, not a folder" in res["export_under_file"][1], res["export_under_file"]
    assert ".tmp" not in res["export_folder"][1] + res["export_under_file"][1]
    assert "gone.json: no such rig file" in res["link_missing"][1], res["link_missing"]
    assert res["live"][0] == ["CANCELLED"] and "missing.mp4: no such video file" in res["live"][1], res["live"]
    assert not res["live_status"].startswith("reconnecting"), res["live_status"]
    assert res["bake"][0] == ["FINISHED"], res["bake"]
    assert "baked 8 frames" in res["bake_report"] and (tmp_path / "baked.blend").exists(), res["bake_report"]
