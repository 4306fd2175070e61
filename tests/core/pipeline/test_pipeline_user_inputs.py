"""The pipeline on what users ask of it: the largest light count the panel and CLI offer, a bake
range outside the recording, a damaged checkpoint, and a camera image (a mirror ball) sampled as
one still through its calibration preset, which every entry point must apply the same way."""
import os

import numpy as np
import pytest

from conftest import run_py
from vem_lights.core.pipeline.settings import CONFIGURATIONS, LIMITS, configured

pytestmark = pytest.mark.fault


@pytest.fixture(scope="module")
def small(bundled_maps):
    from vem_lights.core.envmap import box_downsample

    return box_downsample(bundled_maps["sunset"], 8)          # 128×64, a sun in it


@pytest.mark.parametrize("config", sorted(CONFIGURATIONS))
def test_the_largest_light_count_offered_is_sampled_in_every_configuration(config, small):
    """LIMITS['light_count'] (the panel's maximum, the CLI's) is a count every configuration
    samples, ids unique and within the filter's capacity; one more is refused by the CLI as a
    usage error. Before, the offered 4096 failed every frame ('4096 lights exceed the pipeline
    capacity 4096': the tracked estimator keeps 32 ids for source lights, so 4063 was its
    largest), and `rig` then wrote a file of black frames."""
    from vem_lights.core.pipeline.build import make_temporal

    n = LIMITS["light_count"][1]
    tp = make_temporal(configured(config, light_count=n))
    for k in range(2):
        lights = tp.step(np.ascontiguousarray(np.roll(small, k, axis=1)))
    assert len(lights) >= n and len(np.unique(lights.ids)) == len(lights)
    assert lights.ids.max() < 4096 and len(lights) <= 4096
    with pytest.raises(ValueError, match=f"{n + 40} lights: at most"):
        tp.step(small, n + 40)


def test_a_bake_range_outside_the_recording_is_named(small):
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.light_stream import MapLightStream

    pipe = MapLightStream([small] * 5, 4)
    with pytest.raises(ValueError, match=r"start 9: the recording has 5 frames \(0 … 4\)"):
        BakeJob(pipe, start=9)
    with pytest.raises(ValueError, match=r"start -1: the recording has 5 frames"):
        BakeJob(pipe, start=-1)
    with pytest.raises(ValueError, match="frame count 0: must be at least 1"):
        BakeJob(pipe, count=0)
    assert BakeJob(pipe, start=4, count=10).total == 1


def test_a_damaged_checkpoint_is_named_and_restart_recovers(tmp_path, small):
    """A checkpoint cut short (a full disk, a copy) is refused naming it and how to start over,
    never a zipfile traceback; --restart (Resume off) bakes from the start."""
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.light_stream import MapLightStream

    maps = [np.ascontiguousarray(np.roll(small, 3 * k, axis=1)) for k in range(8)]
    ck = str(tmp_path / ".shot.vem-bake.npz")
    job = BakeJob(MapLightStream(maps, 4), checkpoint=ck, step_frames=3)
    steps = job.steps()
    next(steps)
    steps.close()                                   # abandoned after 3 frames: checkpoint kept
    data = open(ck, "rb").read()
    open(ck, "wb").write(data[: len(data) // 2])
    with pytest.raises(ValueError, match=r"vem-bake.npz: unreadable bake checkpoint .*--restart"):
        BakeJob(MapLightStream(maps, 4), checkpoint=ck).resume()
    again = BakeJob(MapLightStream(maps, 4), checkpoint=ck)
    again.discard_checkpoint()
    ref = BakeJob(MapLightStream(maps, 4)).run()
    assert np.array_equal(again.run().rgb, ref.rgb)


@pytest.fixture(scope="module")
def mirror_ball(tmp_path_factory, bundled_maps):
    """A chrome-ball photo of the interior as the shipped mirror_ball_1024 preset's camera sees
    it (level, 1024×1024, radius 500 px), written as an EXR whose name ends in a number."""
    import OpenEXR

    from vem_eval import synthetic
    from vem_lights.core.calibration.camera_preset import load_preset
    from vem_lights.core.envmap import box_downsample

    preset = load_preset("mirror_ball_1024")
    g = preset.model
    rays, ok = synthetic.rays_mirror_ball(g.width, g.height, 511.5, 511.5, 500.0, 1)
    probe = synthetic.render_probe(box_downsample(bundled_maps["interior"], 2), rays, ok, ss=1,
                                   orientation=preset.orientation)
    p = tmp_path_factory.mktemp("ball") / "IMG_0042.exr"
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"RGB": np.ascontiguousarray(probe, np.float32)}).write(str(p))
    return str(p)


def test_a_camera_still_is_sampled_through_its_preset_by_every_entry_point(mirror_ball, tmp_path):
    """read_still (the panel's Sample Lights) and `sample --calibration` remap the ball into
    the map as a bake's frames are, and give the same lights; without the preset the ball is
    sampled as if it were a lat-long map (before: Sample Lights did that whatever Calibration
    said, and the CLI had no way to name a preset). A preset for another size is named."""
    import json

    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.pipeline.build import calibration, read_still, sample_image

    s = configured(source_path=mirror_ball, calibration="mirror_ball_1024", light_count=16)
    rgb, _ = read_still(s)
    table, _ = calibration(s)
    assert rgb.shape == (256, 512, 3)
    assert np.array_equal(rgb, table.apply(read_image(mirror_ball)))
    ref = sample_image(rgb, s)
    out = tmp_path / "ball.json"
    r = run_py(["-m", "vem_lights", "sample", mirror_ball, "--lights", "16", "--calibration",
                "mirror_ball_1024", "--json", str(out)])
    assert r.returncode == 0, r.stderr
    doc = json.load(open(out))
    assert doc["source"]["calibration"] == "mirror_ball_1024"
    ls = doc["frames"][0]["lights"]
    assert [l["id"] for l in ls] == ref.ids.tolist()
    assert np.allclose([l["rgb"] for l in ls], ref.rgb, rtol=1e-9, atol=1e-12)
    assert np.allclose([l["direction"] for l in ls], ref.directions, atol=1e-9)
    raw = sample_image(read_image(mirror_ball), configured(light_count=16))
    assert not np.allclose(raw.directions[np.argsort(raw.ids)][:len(ref)],
                           ref.directions[np.argsort(ref.ids)], atol=0.05)
    r = run_py(["-m", "vem_lights", "sample", mirror_ball, "--calibration", "generic_fisheye_185_1920x1080",
                "--json", str(tmp_path / "x.json")])
    assert r.returncode == 1 and "IMG_0042.exr: shape (1024, 1024, 3) does not match" in r.stderr, r.stderr
    assert "1920×1080" in r.stderr and "Traceback" not in r.stderr and not os.path.exists(tmp_path / "x.json")
    r = run_py(["-m", "vem_lights", "sample", mirror_ball, "--calibration", "no_such_camera",
                "--json", str(tmp_path / "x.json")])
    assert r.returncode == 1 and "camera preset 'no_such_camera' not found" in r.stderr, r.stderr


def test_a_live_recording_that_cannot_be_opened_is_refused_at_start(tmp_path):
    """Live mode on a recording (a video file, a sequence) that is missing, no video, or a rig
    file: Start refuses it naming the path and why (before: it started and showed
    'reconnecting: … no such video file' for ever, retrying as if a camera were unplugged). A
    recording that opens still starts."""
    import time

    import OpenEXR

    from vem_lights.core.errors import SourceError
    from vem_lights.core.pipeline import live_worker

    (tmp_path / "garbage.mkv").write_bytes(b"\0" * 4096)
    (tmp_path / "rig.json").write_text("{}")
    cases = {str(tmp_path / "missing.mp4"): "missing.mp4: no such video file",
             str(tmp_path / "none.####.exr"): "none.####.exr: no files match",
             str(tmp_path / "garbage.mkv"): "garbage.mkv: could not be opened",
             str(tmp_path / "rig.json"): "rig.json: not a known image, sequence or video"}
    for path, named in cases.items():
        s = configured(source_kind="LIVE", source_path=path, light_count=4)
        with pytest.raises(SourceError, match=named.replace("(", r"\(").replace(")", r"\)")):
            live_worker.open_live(s, lambda rgb: 0.0)
    for n in range(1, 4):
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"RGB": np.full((8, 16, 3), float(n), np.float32)}).write(str(tmp_path / f"ok.{n:04d}.exr"))
    cap = live_worker.open_live(configured(source_kind="LIVE", source_path=str(tmp_path / "ok.####.exr")),
                                lambda rgb: float(rgb.mean()))
    cap.start()
    t_end = time.monotonic() + 30
    while cap.stats()["captured"] < 2 and time.monotonic() < t_end:
        time.sleep(0.02)
    assert cap.stats()["captured"] >= 2 and not cap.status().startswith("reconnecting"), cap.status()
    cap.stop()
