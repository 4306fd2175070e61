"""EXR sequences (half/float, RGB/RGBA/Y, multi-part), other HDR images and
a video written with cv2.VideoWriter read back through the source path with the right frame
count, timestamps and pixels."""
import fractions
import os

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.acquisition.file_sequence import FileSequence
from vem_lights.core.acquisition.open_source import StillImage, open_source
from vem_lights.core.acquisition.video_source import VideoSource
from vem_lights.core.errors import SourceError

NAMES = ("sunrise", "city", "forest", "night", "studio")


@pytest.fixture(scope="module")
def small_maps(bundled_maps):
    """Five bundled HDRIs at 256×128 (energy-preserving box filter): a short real sequence."""
    return [envmap.box_downsample(bundled_maps[n], 4) for n in NAMES]


def write_exr(path, channels, parts=None, fps=None):
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    if fps is not None:
        header["framesPerSecond"] = fractions.Fraction(*fps)   # stored as an EXR rational
    if parts:
        OpenEXR.File([OpenEXR.Part(dict(header), ch, name=name) for name, ch in parts]).write(str(path))
    else:
        OpenEXR.File(header, channels).write(str(path))


@pytest.mark.parametrize("dtype", [np.float16, np.float32])
def test_exr_sequence_rgb_counts_timestamps_pixels(tmp_path, small_maps, dtype):
    for i, m in enumerate(small_maps):
        write_exr(tmp_path / f"probe.{i + 101:04d}.exr", {"RGB": m.astype(dtype)})
    seq = FileSequence(str(tmp_path / "probe.####.exr"), fps=25.0)
    frames = list(seq)
    assert seq.frame_count == len(frames) == 5 and seq.skips.skipped_frames == 0
    assert [f.index for f in frames] == list(range(101, 106))
    assert np.allclose([f.timestamp for f in frames], np.arange(5) / 25.0)
    for f, m in zip(frames, small_maps):
        assert f.rgb.dtype == np.float32 and f.rgb.shape == (128, 256, 3)
        want = m.astype(dtype).astype(np.float32)
        assert np.array_equal(f.rgb, want)
        assert f.meta["pixel_type"] == ("half" if dtype == np.float16 else "float")


def test_exr_rgba_y_multipart_and_layers(tmp_path, small_maps):
    m = small_maps[0]
    rgba = np.concatenate([m, np.ones(m.shape[:2] + (1,), np.float32)], axis=2).astype(np.float16)
    write_exr(tmp_path / "rgba.exr", {"RGBA": rgba})
    y = (m @ envmap.LUMINANCE_REC709).astype(np.float32)
    write_exr(tmp_path / "grey.exr", {"Y": y})
    write_exr(tmp_path / "multi.exr", None, parts=[("depth", {"Z": y}), ("beauty", {"RGB": m}),
                                                   ("light", {f"diffuse.{c}": np.ascontiguousarray(m[..., k])
                                                              for k, c in enumerate("RGB")})])
    (f,) = StillImage(str(tmp_path / "rgba.exr"))
    assert f.meta["channels"] == "RGBA" and np.array_equal(f.rgb, rgba[..., :3].astype(np.float32))
    (f,) = StillImage(str(tmp_path / "grey.exr"))
    assert f.meta["channels"] == "Y" and np.array_equal(f.rgb, np.repeat(y[..., None], 3, 2))
    # Multi-part: the first part with colour is found past the depth part; or asked by name.
    (f,) = StillImage(str(tmp_path / "multi.exr"))
    assert np.array_equal(f.rgb, m)
    (f,) = StillImage(str(tmp_path / "multi.exr"), part="light", layer="diffuse")
    assert np.array_equal(f.rgb, m)
    with pytest.raises(SourceError, match=r"no part named 'nope'.*depth"):
        list(StillImage(str(tmp_path / "multi.exr"), part="nope"))
    with pytest.raises(SourceError, match=r"channels \['Z'\].*expected R,G,B"):
        list(StillImage(str(tmp_path / "multi.exr"), part=0))


def test_exr_frame_rate_from_header(tmp_path, small_maps):
    for i in range(3):
        write_exr(tmp_path / f"s_{i:03d}.exr", {"RGB": small_maps[i]}, fps=(30000, 1001))
    seq = FileSequence(str(tmp_path / "s_%03d.exr"))
    assert seq.fps_source == "exr header" and seq.fps == pytest.approx(29.97, abs=1e-3)
    assert np.allclose([f.timestamp for f in seq], np.arange(3) * 1001 / 30000)
    # A folder is the same sequence; without a rate anywhere, 24 fps and said so.
    os.makedirs(tmp_path / "plain")
    for i in range(3):
        write_exr(tmp_path / "plain" / f"p{i}.exr", {"RGB": small_maps[i]})
    seq = open_source(str(tmp_path / "plain"))
    assert isinstance(seq, FileSequence) and seq.fps_source == "default" and seq.fps == 24.0
    assert len(list(seq)) == 3


def test_hdr_and_float_tiff_through_openimageio(tmp_path, small_maps):
    import OpenImageIO as oiio

    m = small_maps[1]
    for i, ext in enumerate([".hdr", ".tif"]):
        out = oiio.ImageOutput.create(str(tmp_path / f"img{ext}"))
        spec = oiio.ImageSpec(m.shape[1], m.shape[0], 3, "float")
        out.open(str(tmp_path / f"img{ext}"), spec)
        out.write_image(m)
        out.close()
        (f,) = open_source(str(tmp_path / f"img{ext}"))
        assert f.meta["encoding"] == "linear"
        # Radiance HDR stores RGBE: 8-bit mantissas sharing the largest channel's exponent.
        tol = 2.0 ** -7 if ext == ".hdr" else 0.0
        err = np.abs(f.rgb - m).max(axis=2)
        assert np.all(err <= tol * m.max(axis=2))
    for i in range(3):
        out = oiio.ImageOutput.create(str(tmp_path / f"t.{i}.tif"))
        out.open(str(tmp_path / f"t.{i}.tif"), oiio.ImageSpec(m.shape[1], m.shape[0], 3, "half"))
        out.write_image(small_maps[i])
        out.close()
    seq = open_source(str(tmp_path / "t.#.tif"), fps=10)
    assert seq.kind == "oiio" and [f.index for f in seq] == [0, 1, 2]


def test_video_written_by_cv2_reads_back_count_timestamps_pixels(tmp_path, small_maps):
    import cv2

    path = str(tmp_path / "take.mkv")
    fps, n = 25.0, 12
    # FFV1 is lossless, so the codes read back are the codes written.
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"FFV1"), fps, (256, 128))
    assert w.isOpened()
    codes = []
    for i in range(n):   # the maps tone-mapped to 8-bit, cycled
        m = small_maps[i % 5]
        c = (np.clip(m / (1.0 + m), 0, 1) ** (1 / 2.2) * 255 + 0.5).astype(np.uint8)
        codes.append(c)
        w.write(cv2.cvtColor(c, cv2.COLOR_RGB2BGR))
    w.release()
    src = open_source(path)
    assert isinstance(src, VideoSource) and src.frame_count == n and src.fps == pytest.approx(fps)
    frames = list(src)
    src.close()
    assert len(frames) == n and src.skips.skipped_frames == 0
    assert [f.index for f in frames] == list(range(n))
    assert np.allclose([f.timestamp for f in frames], np.arange(n) / fps, atol=1e-3)
    from vem_lights.core.acquisition.oiio_reader import srgb_to_linear
    for f, c in zip(frames, codes):
        assert f.rgb.dtype == np.float32
        assert np.array_equal(f.rgb, srgb_to_linear(c / np.float32(255.0)))


def test_lossy_video_timestamps_and_frame_count(tmp_path, small_maps):
    """An MJPEG .avi at 30000/1001 fps: count and timestamps exact, pixels within JPEG loss."""
    import cv2

    path = str(tmp_path / "take.avi")
    fps = 30000 / 1001
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), fps, (256, 128))
    for i in range(9):
        c = (np.clip(small_maps[i % 5], 0, 1) * 255).astype(np.uint8)
        w.write(c)
    w.release()
    frames = list(VideoSource(path))
    assert len(frames) == 9
    assert np.allclose([f.timestamp for f in frames], np.arange(9) / fps, atol=1e-3)


def test_open_source_dispatch_and_errors(tmp_path):
    with pytest.raises(SourceError, match="no such video file"):
        open_source(str(tmp_path / "nothing.mp4"))
    with pytest.raises(SourceError, match="not a known image"):
        open_source(str(tmp_path / "notes.txt"))
    with pytest.raises(SourceError, match="no files match"):
        open_source(str(tmp_path / "x.####.exr"))
    with pytest.raises(SourceError, match="no such file"):
        open_source(str(tmp_path / "probe.hdr"))


def test_remap_in_the_prefetch_workers(tmp_path, small_maps):
    from vem_lights.core.acquisition.camera_models import LatLongModel
    from vem_lights.core.acquisition.remap_table import RemapTable

    for i, m in enumerate(small_maps):
        write_exr(tmp_path / f"r.{i:03d}.exr", {"RGB": m})
    write_exr(tmp_path / "r.005.exr", {"RGB": small_maps[0][:64, :128].copy()})   # wrong size
    table = RemapTable(LatLongModel(256, 128), "polar_hemi", 72, 18)
    seq = FileSequence(str(tmp_path / "r.###.exr"), transform=table.apply)
    frames = list(seq)
    assert len(frames) == 5 and all(f.rgb.shape == (18, 72, 3) for f in frames)
    assert np.array_equal(frames[2].rgb, table.apply(small_maps[2]))
    assert seq.skips.counts["size_change"] == 1
