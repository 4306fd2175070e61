"""A live-like source that paces a file at real time and then disappears
mid-stream; the capture thread counts drops, survives the loss and reconnects."""
import os
import threading
import time

import numpy as np
import pytest

from vem_lights.core import envmap
from vem_lights.core.acquisition.drop_queue import DropOldestQueue
from vem_lights.core.acquisition.live_capture import LiveCapture
from vem_lights.core.acquisition.paced_source import PacedSource
from vem_lights.core.acquisition.video_source import VideoSource

pytestmark = pytest.mark.fault

FPS, N = 30.0, 15


@pytest.fixture(scope="module")
def video(bundled_maps, tmp_path_factory):
    """0.5 s of lossless 30 fps video made from the bundled HDRIs, tone-mapped to 8-bit."""
    import cv2

    path = str(tmp_path_factory.mktemp("live") / "probe.mkv")
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"FFV1"), FPS, (128, 64))
    names = sorted(bundled_maps)
    for i in range(N):
        m = envmap.box_downsample(bundled_maps[names[i % len(names)]], 8)
        w.write((np.clip(m / (1 + m), 0, 1) * 255).astype(np.uint8))
    w.release()
    return path


def test_drop_oldest_queue_counts():
    q = DropOldestQueue(2)
    for i in range(5):
        q.put(i)
    assert q.dropped == 3 and q.get() == 3 and q.get() == 4 and q.get(timeout=0.01) is None
    for i in range(3):
        q.put(i)
    assert q.get_latest() == 2 and q.dropped == 5
    with pytest.raises(ValueError):
        DropOldestQueue(0)


def test_paced_file_plays_at_real_time(video):
    arrivals, stamps = [], []
    for f in PacedSource(VideoSource(video), watch_path=video):
        arrivals.append(time.monotonic())
        stamps.append(f.timestamp)
    assert len(stamps) == N
    # Released on the frames' own clock: never early, and the whole take lasts its length.
    late = (np.array(arrivals) - arrivals[0]) - (np.array(stamps) - stamps[0])
    assert late.min() > -0.005
    assert arrivals[-1] - arrivals[0] >= (N - 1) / FPS - 0.005


def test_live_capture_survives_the_device_disappearing_and_reconnects(video):
    gone = video + ".unplugged"
    live = LiveCapture(lambda: PacedSource(VideoSource(video), watch_path=video), queue_size=4,
                       reconnect_delay=0.02, max_delay=0.05)
    got = []
    unplugged = threading.Event()
    with live:
        deadline = time.monotonic() + 6.0
        while time.monotonic() < deadline:
            f = live.get(timeout=0.05)
            if f is not None:
                got.append(f)
            if len(got) == 5 and not unplugged.is_set():
                os.rename(video, gone)                             # pulled out mid-stream
                unplugged.set()
                t_unplug = time.monotonic()
            if unplugged.is_set() and os.path.exists(gone) and time.monotonic() - t_unplug > 0.3:
                assert live.stats()["open_failures"] >= 1 and live.stats()["state"] == "reconnecting"
                os.rename(gone, video)                             # plugged back in
            if any(f.meta["connection"] == 2 for f in got) and len(got) >= 5 + 3:
                break
    s = live.stats()
    if os.path.exists(gone):
        os.rename(gone, video)
    assert s["device_lost"] >= 1 and s["reconnects"] >= 1 and s["open_failures"] >= 1
    assert any(r == "device_lost" and "device lost" in m and video in m for r, m in live.skips.events)
    first = [f for f in got if f.meta["connection"] == 1]
    second = [f for f in got if f.meta["connection"] == 2]
    assert 5 <= len(first) < N and len(second) >= 3
    # The second connection starts the recording again, later on the capture clock.
    assert second[0].meta["source_timestamp"] == 0.0
    ts = [f.timestamp for f in got]
    assert all(b > a for a, b in zip(ts, ts[1:]))
    assert not live.is_alive()


def test_late_consumer_drops_oldest_and_counts(video):
    live = LiveCapture(lambda: PacedSource(VideoSource(video)), queue_size=2, reconnect=False)
    got = []
    with live:
        while live.is_alive() or len(live.queue):
            f = live.get(timeout=0.05)
            if f is not None:
                got.append(f)
                time.sleep(0.12)                                   # a consumer at ~8 fps
    assert live.state in ("ended", "stopped")
    assert live.frames_captured == N
    assert live.dropped > 0 and len(got) + live.dropped == N
    # What was kept is in order, and ends with the last frame captured.
    idx = [f.index for f in got]
    assert idx == sorted(idx) and idx[-1] == N - 1


def test_transform_runs_in_the_capture_thread(video):
    """A remap in the capture thread: the consumer gets sampler maps, never touching bpy."""
    from vem_lights.core.acquisition.camera_models import EquidistantFisheye
    from vem_lights.core.acquisition.remap_table import RemapTable

    table = RemapTable(EquidistantFisheye(128, 64, 20.0, fov_deg=180), "polar_hemi", 36, 9)
    threads = set()

    def to_polar(frame):
        threads.add(threading.current_thread().name)
        frame.rgb = table.apply(frame.rgb)
        return frame

    with LiveCapture(lambda: VideoSource(video), transform=to_polar, reconnect=False, queue_size=N) as live:
        while live.is_alive():
            time.sleep(0.01)
    frames = [live.get(timeout=0.01) for _ in range(N)]
    assert all(f.rgb.shape == (9, 36, 3) for f in frames)
    assert threads == {"vem-live"}
