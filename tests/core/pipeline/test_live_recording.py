"""A recording used as the live probe plays at its own timestamps (a video file at its container
rate, a sequence at the source fps), loops when asked without ever showing a lost device, and
ends with one clear state when not; a stream URL is refused while online access is off."""
import time

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.errors import SourceError
from vem_lights.core.pipeline import live_worker
from vem_lights.core.pipeline.settings import Settings

pytestmark = pytest.mark.fault

FPS, N = 25.0, 10


@pytest.fixture(scope="module")
def video(bundled_maps, tmp_path_factory):
    import cv2

    path = str(tmp_path_factory.mktemp("probe") / "probe.mkv")
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"FFV1"), FPS, (64, 32))
    for i in range(N):
        m = envmap.box_downsample(bundled_maps["sunset"], 16) * (1 + 0.2 * i)
        w.write((np.clip(m / (1 + m), 0, 1) * 255).astype(np.uint8))
    w.release()
    return path


def play(s, seconds):
    cap = live_worker.open_live(s, lambda rgb: float(rgb.mean()))
    got, states = [], set()
    with cap:
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:
            f = cap.get(timeout=0.01)
            states.add(cap.status())
            if f is not None:
                got.append(f)
    return cap, got, states


def test_video_probe_plays_at_its_rate_and_loops(video):
    cap, got, states = play(Settings(source_path=video, live_loop=True), 1.2)
    assert states == {"running"} or states == {"connecting", "running"}, states
    assert cap.loops >= 1 and cap.stats()["device_lost"] == 0
    host = np.array([f.meta["host_time"] for f in got])
    stamps = np.array([f.timestamp for f in got])
    # Released on the recording's clock: the host intervals follow the timestamps.
    assert np.all(np.diff(stamps) > 0)
    # Lateness against the schedule anchored at the frame released most on time: a reader that
    # goes as fast as it can drifts ever earlier (lateness growing to the whole take); a paced one
    # stays within a few ms, a rare frame delayed by a loaded machine excepted.
    signed = (host - host[0]) - (stamps - stamps[0])
    late = signed - signed.min()
    assert np.median(late) < 0.005 and np.percentile(late, 90) < 1 / FPS, late
    rate = (len(got) - 1) / (host[-1] - host[0])
    assert 0.85 * FPS < rate < 1.1 * FPS, rate
    assert all(isinstance(f.meta["result"], float) for f in got)


def test_video_probe_without_loop_ends_once(video):
    cap, got, states = play(Settings(source_path=video, live_loop=False), 0.8)
    assert len(got) == N and cap.state == "stopped"
    assert "ended: probe: the recording ended (loop is off)" in states
    assert not any(s.startswith("reconnecting") for s in states)


def test_sequence_probe_plays_at_the_source_fps(tmp_path, bundled_maps):
    import OpenEXR

    m = envmap.box_downsample(bundled_maps["courtyard"], 16)
    for i in range(1, 7):
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"RGB": np.ascontiguousarray(m * i, np.float32)}).write(str(tmp_path / f"p.{i:03d}.exr"))
    (tmp_path / "p.004.exr").unlink()                      # a gap keeps its time
    cap, got, states = play(Settings(source_path=str(tmp_path / "p.###.exr"), source_fps=20.0,
                                     live_loop=False), 0.6)
    assert [f.index for f in got] == [1, 2, 3, 5, 6] and cap.bad_frames == 1
    host = np.array([f.meta["host_time"] for f in got])
    assert abs((host[-1] - host[0]) - 5 / 20.0) < 0.03


def test_stream_needs_online_access():
    with pytest.raises(SourceError, match="online access is off"):
        live_worker.live_source(Settings(source_path="rtsp://192.0.2.1/probe"), allow_network=False)
    opener, recording = live_worker.live_source(Settings(source_path="rtsp://192.0.2.1/probe"),
                                                allow_network=True)
    assert recording is False


def test_manifest_declares_the_stream_connection(root):
    import os
    import tomllib

    with open(os.path.join(root, "blender_manifest.toml"), "rb") as f:
        perms = tomllib.load(f)["permissions"]
    assert "stream" in perms["network"]
    assert len(perms["network"]) <= 64, "Blender refuses a permission reason longer than 64 characters"
