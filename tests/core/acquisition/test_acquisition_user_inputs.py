"""Sequences as users deliver them: an odd first file (a slate, a thumbnail), a file deleted
while the sequence is read, frame rates of 24/30/50/60 in EXR sequences and video files,
multi-layer renders, PNG/JPEG sequences; each frame that cannot be used is named and skipped,
the rest keep their place in time."""
import os

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.acquisition.exr_reader import read_exr
from vem_lights.core.acquisition.file_sequence import FileSequence
from vem_lights.core.errors import SourceError

pytestmark = pytest.mark.fault


@pytest.fixture(scope="module")
def frame(bundled_maps):
    return envmap.box_downsample(bundled_maps["interior"], 8)        # 128×64


def write(path, channels):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {k: np.ascontiguousarray(v, np.float32) for k, v in channels.items()}).write(str(path))


def test_an_odd_first_file_is_the_one_skipped(tmp_path, frame):
    """The sequence's size is the one most of its first headers have: a 64×32 slate at frame 1
    is skipped and named, frames 2… are used (before: the slate set the size and every other
    frame was skipped as a size change). The rule does not depend on where reading starts, so a
    resumed bake checks sizes as the uninterrupted one did."""
    write(tmp_path / "shot.0001.exr", {"RGB": frame[::2, ::2]})
    for n in range(2, 7):
        write(tmp_path / f"shot.{n:04d}.exr", {"RGB": np.roll(frame, n, axis=1)})
    seq = FileSequence(str(tmp_path / "shot.####.exr"), fps=25, prefetch=0)
    got = list(seq.frames())
    assert [f.skip[0] if f.skip else None for f in got] == ["size_change"] + [None] * 5
    assert "frame 1" in got[0].skip[1] and "64×32, but the sequence is 128×64" in got[0].skip[1]
    late = FileSequence(str(tmp_path / "shot.####.exr"), fps=25, prefetch=0)
    assert late.frame(0).skip[0] == "size_change" and late.frame(3).skip is None
    # a PNG sequence the same way (OpenImageIO headers)
    import cv2

    png = tmp_path / "png"
    png.mkdir()
    code = (np.clip(frame / frame.max(), 0, 1) * 255).astype(np.uint8)
    cv2.imwrite(str(png / "f_001.png"), code[::2, ::2])
    for n in range(2, 5):
        cv2.imwrite(str(png / f"f_{n:03d}.png"), code)
    got = list(FileSequence(str(png), fps=24, prefetch=0).frames())
    assert [f.skip[0] if f.skip else None for f in got] == ["size_change", None, None, None]


@pytest.mark.parametrize("prefetch", [0, 2])
def test_a_file_deleted_while_the_sequence_is_read(tmp_path, frame, prefetch):
    """Deleted after the sequence was opened (a cleanup job, a sync): that frame is skipped with
    a message naming its number, the file and the cause; every other frame is delivered at its
    own time."""
    for n in range(1, 11):
        write(tmp_path / f"cap.{n:04d}.exr", {"RGB": frame * n})
    seq = FileSequence(str(tmp_path / "cap.####.exr"), fps=30, prefetch=prefetch)
    got = []
    for f in seq.frames():
        got.append(f)
        if f.index == 2:
            os.remove(tmp_path / "cap.0008.exr")
    skipped = [f for f in got if f.skip]
    assert [f.index for f in got] == list(range(1, 11)) and [f.index for f in skipped] == [8]
    assert skipped[0].skip[0] == "unreadable" and "frame 8" in skipped[0].skip[1]
    assert "cap.0008.exr" in skipped[0].skip[1] and "no such file" in skipped[0].skip[1]
    assert skipped[0].timestamp == pytest.approx(7 / 30)
    assert seq.skips.counts["unreadable"] == 1


def test_a_file_deleted_while_a_bake_runs_is_held_and_listed(tmp_path, frame):
    """The same through the bake's pipeline: the bake finishes, the frame is in its errors."""
    from vem_lights.core.pipeline.bake_job import BakeJob
    from vem_lights.core.pipeline.build import make_pipeline
    from vem_lights.core.pipeline.settings import configured

    for n in range(1, 13):
        write(tmp_path / f"cap.{n:04d}.exr", {"RGB": np.roll(frame, 2 * n, axis=1)})
    s = configured(source_kind="SEQUENCE", source_path=str(tmp_path / "cap.####.exr"), light_count=8)
    job = BakeJob(make_pipeline(s), step_frames=3)
    steps = job.steps()
    next(steps)                                  # 3 frames done
    os.remove(tmp_path / "cap.0009.exr")
    for _ in steps:
        pass
    arr = job.result()
    assert job.done == 12 and sorted(job.errors) == [8]        # position 8 = file number 9
    assert "cap.0009.exr" in job.errors[8] and "no such file" in job.errors[8]
    assert arr.rgb.shape[0] == 12 and np.isfinite(arr.rgb).all()


@pytest.mark.parametrize("fps", [24, 30, 50, 60])
def test_frame_rates_reach_timestamps_and_the_filter(tmp_path, frame, fps):
    """An EXR sequence at --fps r and a video file at r: timestamps (n − first)/r, and the
    default filter is the FIR designed for r (the video's own rate wins over the default 25)."""
    import cv2

    from vem_lights.core.pipeline.build import make_pipeline
    from vem_lights.core.pipeline.settings import configured

    for n in (3, 4, 6):                               # numbers from 3, a gap at 5
        write(tmp_path / f"s.{n:04d}.exr", {"RGB": np.roll(frame, n, axis=1)})
    pipe = make_pipeline(configured(source_kind="SEQUENCE", source_path=str(tmp_path / "s.####.exr"),
                                    source_fps=float(fps), light_count=4))
    got = list(pipe.frames())
    assert [round(t * fps, 6) for _, t, _ in got] == [0, 1, 2, 3]
    assert pipe.temporal.config["filter"] == f"fir_{fps}fps" and "error" in got[2][2].meta
    video = str(tmp_path / f"v{fps}.mkv")
    w = cv2.VideoWriter(video, cv2.VideoWriter_fourcc(*"FFV1"), float(fps), (128, 64))
    for i in range(6):
        w.write((np.clip(np.roll(frame, 3 * i, axis=1) / frame.max(), 0, 1) * 255).astype(np.uint8))
    w.release()
    pipe = make_pipeline(configured(source_kind="SEQUENCE", source_path=video, light_count=4))
    got = list(pipe.frames())
    assert len(got) == 6 and pipe.fps == pytest.approx(fps)
    assert pipe.temporal.config["filter"] == f"fir_{fps}fps"
    assert np.allclose([t for _, t, _ in got], np.arange(6) / fps, atol=1e-3)


def test_multilayer_renders_pick_the_layer_that_is_the_image(tmp_path, frame):
    """No plain R,G,B: one colour layer is the image; among several, Blender's Combined; two
    others are refused naming both; a layer asked for by name is read whatever else is there."""
    a = np.ones(frame.shape[:2])
    layered = {f"ViewLayer.Combined.{c}": frame[..., i] for i, c in enumerate("RGB")}
    layered.update({"ViewLayer.Combined.A": a, "ViewLayer.Depth.Z": a * 3})
    layered.update({f"ViewLayer.Diffuse.{c}": frame[..., i] * 0.5 for i, c in enumerate("RGB")})
    write(tmp_path / "render.exr", layered)
    rgb, info = read_exr(str(tmp_path / "render.exr"))
    assert info["channels"] == "ViewLayer.Combined.RGBA" and np.array_equal(rgb, frame)
    rgb, info = read_exr(str(tmp_path / "render.exr"), layer="ViewLayer.Diffuse")
    assert np.allclose(rgb, frame * 0.5)
    write(tmp_path / "one.exr", {f"env.{c}": frame[..., i] for i, c in enumerate("RGB")})
    assert np.array_equal(read_exr(str(tmp_path / "one.exr"))[0], frame)
    write(tmp_path / "two.exr", {f"{l}.{c}": frame[..., i] for l in ("left", "right") for i, c in enumerate("RGB")})
    with pytest.raises(SourceError, match=r"two.exr: 2 colour layers \(left, right\)"):
        read_exr(str(tmp_path / "two.exr"))
    write(tmp_path / "names.exr", {"red": frame[..., 0], "green": frame[..., 1], "blue": frame[..., 2]})
    with pytest.raises(SourceError, match=r"names.exr: channels \['blue', 'green', 'red'\] .*expected R,G,B"):
        read_exr(str(tmp_path / "names.exr"))


def test_tiled_exrs_read_and_a_damaged_window_is_named(tmp_path, frame):
    """A tiled EXR reads like a scanline one; a header whose display window claims 200001×100001
    pixels around a 128×64 image is refused naming the file and both windows (before: numpy
    tried to allocate 224 GiB and the CLI failed with a MemoryError)."""
    import struct

    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.tiledimage,
                  "tiles": OpenEXR.TileDescription()}, {"RGB": frame}).write(str(tmp_path / "tiled.exr"))
    assert np.array_equal(read_exr(str(tmp_path / "tiled.exr"))[0], frame)
    write(tmp_path / "ok.exr", {"RGB": frame})
    data = bytearray((tmp_path / "ok.exr").read_bytes())
    key = b"displayWindow\0box2i\0"
    at = data.find(key) + len(key) + 4                    # after the attribute's size
    data[at:at + 16] = struct.pack("<4i", 0, 0, 200000, 100000)
    (tmp_path / "damaged.exr").write_bytes(bytes(data))
    with pytest.raises(SourceError, match=r"damaged.exr: display window 200001×100001 around a 128×64"):
        read_exr(str(tmp_path / "damaged.exr"))
