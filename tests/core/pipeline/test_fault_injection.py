"""Fault injection: each case a user or a broken machine produces, and what must happen
(docs/fault-injection.md lists every case of the suite — `bash scripts/test.sh -m fault` — and
its behaviour; the last test here checks that table against the suite)."""
import json
import os
import re

import numpy as np
import pytest

from conftest import ROOT, run_py
from vem_lights.core.errors import SourceError
from vem_lights.core.temporal.temporal_sampler import TemporalSampler

pytestmark = pytest.mark.fault


def write_exr(path, rgb):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"RGB": np.ascontiguousarray(rgb, np.float32)}).write(str(path))


@pytest.fixture(scope="module")
def small(bundled_maps):
    from vem_lights.core.envmap import box_downsample

    return box_downsample(bundled_maps["courtyard"], 16)     # 64×32


def make_seq(folder, small, numbers, name="shot", pad=4):
    folder.mkdir(parents=True, exist_ok=True)
    for n in numbers:
        write_exr(folder / f"{name}.{n:0{pad}d}.exr", np.roll(small, 3 * n, axis=1) * (1 + 0.05 * n))
    return str(folder / f"{name}.{'#' * pad}.exr")


# --- core cases ------------------------------------------------------------------------------

def test_missing_number_keeps_its_place_in_time(tmp_path, small):
    from vem_lights.core.acquisition.open_source import open_source
    from vem_lights.core.pipeline import light_stream
    from vem_lights.core.pipeline.bake_job import BakeJob

    spec = make_seq(tmp_path, small, [n for n in range(1, 25) if n != 5])
    arr = BakeJob(light_stream.SourceLightStream(open_source(spec, fps=25), TemporalSampler.from_options(8))).run()
    assert len(arr) == 24 and np.allclose(np.diff(arr.time), 1 / 25)
    assert list(arr.errors) == [4] and "frame 5 missing (shot.0005.exr)" in arr.errors[4]
    # Held like a bad frame: the same bake as with frame 4's map in frame 5's place.
    import shutil

    shutil.copy(tmp_path / "shot.0004.exr", tmp_path / "shot.0005.exr")
    held = BakeJob(light_stream.SourceLightStream(open_source(spec, fps=25), TemporalSampler.from_options(8))).run()
    assert np.array_equal(arr.rgb, held.rgb) and np.array_equal(arr.directions, held.directions)


def test_all_frames_failed_is_a_failed_bake(tmp_path, small):
    """A mirror-ball camera preset on a lat-long sequence: every frame is refused by the remap."""
    from vem_lights.core.pipeline.build import make_pipeline
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.settings import Settings

    spec = make_seq(tmp_path, small, range(1, 5))
    s = Settings(source_kind="SEQUENCE", source_path=spec, calibration="mirror_ball_1024")
    with pytest.raises(SourceError, match=r"every one of the 4 frames failed.*frame 1"):
        BakeJob(make_pipeline(s)).run()


def test_black_and_repaired_frames_are_reported(tmp_path, small):
    from vem_lights.core.acquisition.open_source import open_source
    from vem_lights.core.pipeline import light_stream
    from vem_lights.core.pipeline.bake_job import BakeJob

    spec = make_seq(tmp_path, small, range(1, 5))
    write_exr(tmp_path / "shot.0002.exr", np.zeros_like(small))
    few = small.copy()
    few[1, 1] = np.nan
    few[2, 2, 0] = -1.0
    write_exr(tmp_path / "shot.0003.exr", few)
    job = BakeJob(light_stream.SourceLightStream(open_source(spec, fps=25), TemporalSampler.from_options(8)))
    arr = job.run()
    assert not arr.errors
    assert job.notes[1] == "frame 2: all black"
    assert job.notes[2] == "frame 3: repaired 1 nan, 1 negative pixels"


def test_unwritable_checkpoint_or_output_fails_before_the_first_frame(tmp_path, small):
    """(Tests run as root here, so 'unwritable' is a folder that cannot exist: inside a file.)"""
    from vem_lights.core.acquisition.open_source import open_source
    from vem_lights.core.pipeline import light_stream
    from vem_lights.core.pipeline.bake_job import BakeJob, bake_checkpoint_path

    spec = make_seq(tmp_path / "footage", small, range(1, 4))
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    sampled = []

    class Watch(light_stream.SourceLightStream):
        def _step(self, rgb):
            sampled.append(1)
            return super()._step(rgb)

    job = BakeJob(Watch(open_source(spec), TemporalSampler.from_options(8)), checkpoint=str(blocker / "sub" / "ck.npz"))
    with pytest.raises(OSError, match=r"a_file/sub: not writable .*bake checkpoint"):
        job.preflight()
    assert not sampled
    # Without an output file the checkpoint goes into the cache, never beside the footage.
    ck = bake_checkpoint_path("", spec, str(tmp_path / "cache"))
    assert ck.startswith(str(tmp_path / "cache")) and "footage" not in os.path.dirname(ck)
    assert bake_checkpoint_path(str(tmp_path / "out" / "x.blend"), spec, "c") == str(tmp_path / "out" / ".x.vem-bake.npz")


MALFORMED = {
    "fps_zero": ({"fps": 0}, r"fps: 0 must be above 0"),
    "fps_negative": ({"fps": -25}, r"fps: -25 must be above 0"),
    "frames_string": ({"frames": "str"}, r"frames: str is not a list"),
    "id_huge": ({"id": 1e30}, r"frames\[0\]\.lights\[0\]\.id: 1e\+30 must be 0"),
    "id_negative": ({"id": -3}, r"frames\[0\]\.lights\[0\]\.id: -3 must be 0"),
    "id_duplicate": ({"dup": True}, r"frames\[0\]\.lights\[1\]\.id: 0 appears twice"),
    "delay_huge": ({"delay_frames": 1e12}, r"delay_frames: 1000000000000.0 must be at least 0 and at most 10000"),
    "too_many_lights": ({"lights": 4097}, r"frames\[0\]\.lights: 4097 lights, more than the 4096"),
    "direction_not_unit": ({"direction": [0, 0, 2]}, r"direction: length 2, not a unit vector"),
    "rgb_nan": ({"rgb": [float("nan"), 0, 0]}, r"rgb\[0\]: nan is not a finite number"),
}


def rig_doc(change):
    light = {"id": change.get("id", 0), "direction": change.get("direction", [0, 0, 1.0]),
             "rgb": change.get("rgb", [1.0, 1.0, 1.0]), "solid_angle": 0.01}
    lights = [light] + ([dict(light)] if change.get("dup") else [])
    if "lights" in change:
        lights = [dict(light, id=k) for k in range(change["lights"])]
    doc = {"format": "vem-lights-rig", "version": 1, "fps": change.get("fps", 25.0),
           "delay_frames": change.get("delay_frames", 0),
           "frames": change.get("frames", [{"index": 0, "time": 0.0, "lights": lights}])}
    return doc


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_rig_is_one_clear_error(tmp_path, case):
    from vem_lights.core.rig import format as rig_format

    change, msg = MALFORMED[case]
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(rig_doc(change)))
    with pytest.raises(ValueError, match=msg) as exc:
        rig_format.read_rig(str(p))
    assert str(exc.value).startswith(f"{p}: ")


def test_malformed_rig_top_level_and_usd(tmp_path):
    from vem_lights.core.rig import format as rig_format
    from vem_lights.core.rig.usd import read_usd

    p = tmp_path / "list.json"
    p.write_text("[1, 2]")
    with pytest.raises(ValueError, match="the document is a list"):
        rig_format.read_rig(str(p))
    (tmp_path / "x.json").write_text("{not json")
    with pytest.raises(ValueError, match="not a JSON rig file"):
        rig_format.read_rig(str(tmp_path / "x.json"))
    (tmp_path / "a.usda").write_text("this is not usd\n")
    with pytest.raises(ValueError, match="a.usda: not a readable USD file"):
        read_usd(str(tmp_path / "a.usda"))
    (tmp_path / "e.usdc").write_bytes(b"")
    with pytest.raises(ValueError, match="e.usdc: empty file"):
        read_usd(str(tmp_path / "e.usdc"))


def test_rig_files_get_the_mode_of_every_other_output(tmp_path):
    from vem_lights.core.rig import format as rig_format
    from vem_lights.core.lights import Lights

    p = tmp_path / "r.json"
    rig_format.write_rig(str(p), [(0, 0.0, Lights(np.array([0]), np.array([[0, 0, 1.0]]), np.ones((1, 3)),
                                                  np.array([0.01])))])
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(p).st_mode & 0o777 == 0o666 & ~umask


def test_stalled_device_does_not_block_stop():
    import time

    from vem_lights.core.acquisition.live_capture import LiveCapture

    class Stalled:
        def __iter__(self):
            while True:
                time.sleep(0.02)
                yield None             # a device's read timeout: no frame, still alive

        def close(self):
            pass

    cap = LiveCapture(Stalled).start()
    time.sleep(0.1)
    t0 = time.monotonic()
    assert cap.stop(timeout=2.0) and time.monotonic() - t0 < 0.5


# --- command-line cases (bpy) ------------------------------------------------------------------

def test_cli_gap_video_glob_limits_and_readonly_footage(tmp_path, small):
    import cv2

    footage = tmp_path / "footage"
    spec = make_seq(footage, small, [1, 2, 4, 5, 6])
    before = sorted(os.listdir(footage))
    out = tmp_path / "out"
    out.mkdir()
    r = run_py(["-m", "vem_lights", "bake", spec, "--lights", "4", "--out", str(out / "gap.blend")])
    assert r.returncode == 0, r.stderr
    assert "baked 6 frames" in r.stdout and "frame 3 missing (shot.0003.exr)" in r.stderr
    assert sorted(os.listdir(footage)) == before, "the footage folder is never written to"
    r = run_py(["-m", "vem_lights", "bake", str(footage / "*.exr"), "--lights", "4", "--out", str(out / "glob.blend")])
    assert r.returncode == 0 and "baked 6 frames" in r.stdout, r.stderr
    # A video file as the bake sequence: its own 30 fps, not the --fps default.
    video = str(tmp_path / "pan.mkv")
    w = cv2.VideoWriter(video, cv2.VideoWriter_fourcc(*"FFV1"), 30.0, (64, 32))
    for i in range(5):
        w.write((np.clip(np.roll(small, 4 * i, axis=1) / 4, 0, 1) * 255).astype(np.uint8))
    w.release()
    r = run_py(["-m", "vem_lights", "bake", video, "--lights", "4", "--out", str(out / "video.blend")])
    assert r.returncode == 0, r.stderr
    assert "baked 5 frames × 4 lights" in r.stdout and "VEM 30 fps" in r.stdout
    # Out-of-range light counts are usage errors and leave no file.
    for n in ("0", "-1", "100000"):
        r = run_py(["-m", "vem_lights", "bake", spec, "--lights", n, "--out", str(tmp_path / "lim" / "x.blend")])
        assert r.returncode == 2 and f"--lights: {n}: must be 1 … 4063" in r.stderr, r.stderr
    assert not (tmp_path / "lim").exists()
    # An output folder that cannot be written: one error naming it, before sampling.
    (tmp_path / "blocker").write_text("x")
    r = run_py(["-m", "vem_lights", "bake", spec, "--lights", "4", "--out", str(tmp_path / "blocker" / "x.blend")])
    assert r.returncode == 1 and "blocker: not writable" in r.stderr and "Traceback" not in r.stderr
    assert "sampling [" not in r.stderr
    # A malformed rig through the CLI: the field, no traceback.
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(rig_doc({"fps": 0})))
    r = run_py(["-m", "vem_lights", "bake", str(bad), "--out", str(out / "rig.blend")])
    assert r.returncode == 1 and "fps: 0 must be above 0" in r.stderr and "Traceback" not in r.stderr


def test_the_docs_table_lists_every_case(root):
    """docs/fault-injection.md names each test of the suite (and only those that exist)."""
    import ast
    import glob

    table = open(os.path.join(root, "docs", "fault-injection.md")).read()
    named = set(re.findall(r"`(tests/(?:\w+/)*test_\w+\.py)::(test_\w+)`", table))
    suite = set()
    for path in glob.glob(os.path.join(root, "tests", "**", "test_*.py"), recursive=True):
        src = open(path).read()
        if "pytest.mark.fault" not in src:
            continue
        tree = ast.parse(src)
        rel = os.path.relpath(path, root)
        suite |= {(rel, n.name) for n in tree.body if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")}
    assert named <= suite, f"the table names tests that are not in the suite: {sorted(named - suite)}"
    assert suite <= named, f"cases of the suite missing from the table: {sorted(suite - named)}"
