"""Bad input gives a clear error naming the file/frame and the cause, or a
counted per-frame skip, and the sequence goes on; never a silent wrong frame."""
import os

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.acquisition.file_sequence import FileSequence
from vem_lights.core.acquisition.live_capture import LiveCapture
from vem_lights.core.acquisition.pixel_check import check_pixels
from vem_lights.core.acquisition.video_source import VideoSource
from vem_lights.core.errors import SourceError

pytestmark = pytest.mark.fault


@pytest.fixture(scope="module")
def frame(bundled_maps):
    return envmap.box_downsample(bundled_maps["sunset"], 4)        # 256×128, real radiance


def write(path, rgb, key="RGB"):
    import OpenEXR

    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {key: rgb}).write(str(path))


def make_sequence(folder, frame, n=8):
    for i in range(1, n + 1):
        write(folder / f"cap.{i:04d}.exr", (frame * (1 + 0.1 * i)).astype(np.float32))
    return [folder / f"cap.{i:04d}.exr" for i in range(1, n + 1)]


def test_every_kind_of_bad_frame_is_counted_and_the_sequence_goes_on(tmp_path, frame):
    files = make_sequence(tmp_path, frame, 10)
    data = files[1].read_bytes()
    files[1].write_bytes(data[: len(data) // 2])                   # 2: truncated
    corrupt = bytearray(files[2].read_bytes())
    corrupt[len(corrupt) // 2: len(corrupt) // 2 + 200] = b"\xff" * 200
    files[2].write_bytes(bytes(corrupt))                           # 3: corrupt chunk data
    files[3].write_bytes(b"this is not an exr file" * 10)          # 4: not an EXR at all
    import OpenEXR
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"Z": frame[..., 0].copy()}).write(str(files[4]))  # 5: depth only
    write(files[5], frame[:64, :128].copy())                       # 6: size change
    many_nan = frame.copy()
    many_nan[:40] = np.nan
    write(files[6], many_nan)                                      # 7: a third NaN: refused
    few_bad = frame.copy()
    few_bad[5, 5] = np.nan
    few_bad[6, 6] = -3.0
    few_bad[7, 7, 1] = np.inf
    write(files[7], few_bad)                                       # 8: 3 bad pixels: repaired
    os.remove(files[8])                                            # 9: missing (a gap)

    seq = FileSequence(str(tmp_path / "cap.####.exr"), fps=30)
    got = list(seq)
    assert [f.index for f in got] == [1, 8, 10]
    c = seq.skips.counts
    assert c["unreadable"] == 3 and c["channels"] == 1 and c["size_change"] == 1
    assert c["bad_pixels"] == 1 and c["gap"] == 1 and c["repaired_pixels"] == 1
    msgs = "\n".join(m for _, m in seq.skips.events)
    assert "frame 2:" in msgs and "cap.0002.exr" in msgs and "truncated or corrupt" in msgs
    assert "cap.0004.exr: not a readable OpenEXR file" in msgs
    assert "frame 5:" in msgs and "channels ['Z']" in msgs
    assert "frame 6 (" in msgs and "128×64, but the sequence is 256×128" in msgs
    assert "frame 7 (" in msgs and "pixels are bad" in msgs and "nan" in msgs
    assert "frame 9 missing" in msgs
    # The repaired frame: NaN and negative → 0, +Inf → the frame's largest finite value.
    f8 = got[1]
    assert f8.meta["repaired_pixels"] == {"nan": 1, "posinf": 1, "negative": 1}
    assert f8.rgb[5, 5].tolist() == [0, 0, 0] and f8.rgb[6, 6, 0] == 0
    assert f8.rgb[7, 7, 1] == np.nanmax(np.where(np.isfinite(few_bad), few_bad, np.nan))
    assert np.isfinite(f8.rgb).all() and f8.rgb.min() >= 0
    # Timestamps stay on the frame numbers across the skips and the gap.
    assert [f.timestamp for f in got] == pytest.approx([0.0, 7 / 30, 9 / 30])
    assert "unreadable: 3" in seq.skips.summary()


def test_strict_pixel_policy_refuses_any_bad_pixel(frame):
    bad = frame.copy()
    bad[0, 0, 0] = -1e-3
    with pytest.raises(SourceError, match=r"frame 12: 1 bad pixels \(1 negative; first at row 0, column 0: "):
        check_pixels(bad, "frame 12", policy="raise")
    rgb, counts = check_pixels(frame.copy(), "ok")
    assert counts == {}


def test_wrong_channel_types_and_layout(tmp_path, frame):
    import OpenEXR

    from vem_lights.core.acquisition.exr_reader import read_exr

    h = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(h, {"R": frame[..., 0].copy(), "G": frame[..., 1].copy()}).write(str(tmp_path / "rg.exr"))
    with pytest.raises(SourceError, match=r"rg.exr: channels \['G', 'R'\]"):
        read_exr(str(tmp_path / "rg.exr"))
    ids = np.arange(128 * 256, dtype=np.uint32).reshape(128, 256)
    OpenEXR.File(h, {"Y": ids}).write(str(tmp_path / "id.exr"))
    with pytest.raises(SourceError, match=r"id.exr: channels Y are uint32 integers"):
        read_exr(str(tmp_path / "id.exr"))
    with pytest.raises(SourceError, match="no such file"):
        read_exr(str(tmp_path / "gone.exr"))


def test_sequence_errors_name_the_pattern(tmp_path, frame):
    make_sequence(tmp_path, frame, 2)
    (tmp_path / "other").mkdir()
    write(tmp_path / "other" / "a.001.exr", frame)
    write(tmp_path / "other" / "b.001.exr", frame)
    with pytest.raises(SourceError, match=r"holds 2 sequences \(a\.#\.exr, b\.#\.exr\)"):
        FileSequence(str(tmp_path / "other"))
    with pytest.raises(SourceError, match="frame rate must be positive"):
        FileSequence(str(tmp_path / "cap.####.exr"), fps=-5)


def test_unplugged_camera_is_a_clear_error_and_live_capture_keeps_trying():
    import time

    # No /dev/video* on a build machine; index 63 is never a real device here.
    with pytest.raises(SourceError, match=r"camera 63: could not be opened \(no such device, unplugged or busy\)"):
        VideoSource(63)
    with LiveCapture(lambda: VideoSource(63), reconnect_delay=0.02, max_delay=0.05) as live:
        deadline = time.monotonic() + 3.0
        while live.stats()["open_failures"] < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        s = live.stats()
        assert s["open_failures"] >= 3 and s["state"] == "reconnecting" and live.is_alive()
        assert "camera 63" in s["last_error"] and live.get(timeout=0.01) is None
    assert not live.is_alive()
