"""A bake stopped by Ctrl-C or SIGTERM (what ``kill``, a render manager or a closed terminal
sends), at start-up or mid-recording, then run again: nothing done is lost and the resumed
.blend holds exactly the keys of an uninterrupted bake. The first signal only asks to stop; a
signal during Blender's start-up stops cleanly before anything is written (before: a traceback,
or a crash inside ``import bpy``; SIGTERM killed the bake and lost every frame since the last
periodic checkpoint)."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, run_py

pytestmark = pytest.mark.fault

FRAMES = 100

KEYS = """
import json, sys, bpy, numpy as np
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
out = {}
for a in bpy.data.actions:
    for layer in a.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                for fc in bag.fcurves:
                    co = np.zeros(2 * len(fc.keyframe_points), np.float32)
                    fc.keyframe_points.foreach_get("co", co)
                    out[f"{bag.slot.identifier}/{fc.data_path}[{fc.array_index}]"] = co.tolist()
print("KEYS " + json.dumps(out))
"""


def keys(blend):
    r = run_py(["-c", KEYS, str(blend)])
    line = [l for l in r.stdout.splitlines() if l.startswith("KEYS ")]
    assert r.returncode == 0 and line, r.stderr[-2000:]
    return json.loads(line[0][5:])


@pytest.fixture(scope="module")
def recording(tmp_path_factory, bundled_maps):
    import OpenEXR

    from vem_lights.core.envmap import box_downsample

    d = tmp_path_factory.mktemp("interrupt")
    base = box_downsample(bundled_maps["sunset"], 16)
    for n in range(1, FRAMES + 1):
        m = np.roll(base, n, axis=1) * (1.0 + 0.3 * np.sin(n / 7.0))
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"RGB": np.ascontiguousarray(m, np.float32)}).write(str(d / f"shot.{n:04d}.exr"))
    return str(d / "shot.####.exr")


@pytest.fixture(scope="module")
def messy(tmp_path_factory, bundled_maps):
    """A recording as found on a shoot's disk: a slate of another size first, numbers missing,
    a truncated file, a frame with a few NaN pixels, 30 fps; and the same shot as a video."""
    import cv2
    import OpenEXR

    from vem_lights.core.envmap import box_downsample

    d = tmp_path_factory.mktemp("messy")
    base = box_downsample(bundled_maps["courtyard"], 16)
    write = lambda p, m: OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                                      {"RGB": np.ascontiguousarray(m, np.float32)}).write(str(p))
    write(d / "take.0001.exr", base[::2, ::2])
    video = cv2.VideoWriter(str(d / "take.mkv"), cv2.VideoWriter_fourcc(*"FFV1"), 30.0, base.shape[1::-1])
    for n in range(2, FRAMES + 1):
        m = np.roll(base, 2 * n, axis=1) * (1.0 + 0.2 * np.cos(n / 5.0))
        video.write((np.clip(m / 4.0, 0, 1) * 255).astype(np.uint8))
        if n % 17 == 0:
            continue                                     # a gap
        if n == 41:
            m = m.copy()
            m[3, 5] = np.nan
        write(d / f"take.{n:04d}.exr", m)
    video.release()
    data = (d / "take.0060.exr").read_bytes()
    (d / "take.0060.exr").write_bytes(data[: len(data) // 2])
    return {"sequence": str(d / "take.####.exr"), "video": str(d / "take.mkv")}


@pytest.mark.parametrize("kind", ["sequence", "video"])
def test_a_messy_recording_stopped_and_resumed_is_the_uninterrupted_bake(messy, tmp_path, kind):
    src = messy[kind]
    extra = ["--fps", "30"] if kind == "sequence" else []
    whole = tmp_path / "whole.blend"
    r = run_py(bake_args(src, whole) + extra)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "stopped.blend"
    p = start(bake_args(src, out) + extra)
    seen = ""
    while "sampling [" not in seen:
        c = p.stderr.read(1)
        assert c, seen[-2000:]
        seen += c
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=300)
    assert p.returncode == 130 and "checkpoint kept" in seen + err, (seen + err)[-2000:]
    r = run_py(bake_args(src, out) + extra)
    assert r.returncode == 0 and "resuming from checkpoint" in r.stderr, r.stderr
    if kind == "sequence":
        assert "frame 17 missing" in r.stderr and "take.0060.exr" in r.stderr and "take.0001.exr" in r.stderr
    got, want = keys(out), keys(whole)
    assert got.keys() == want.keys() and all(got[k] == want[k] for k in want), kind


def bake_args(seq, out):
    return ["-m", "vem_lights", "bake", seq, "--lights", "8", "--set", "none", "--out", str(out)]


@pytest.fixture(scope="module")
def uninterrupted(recording, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "whole.blend"
    r = run_py(bake_args(recording, out))
    assert r.returncode == 0, r.stderr
    return keys(out)


def start(args):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.Popen([sys.executable] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=ROOT)


def catches_sigterm(pid):
    """Whether the process has installed a SIGTERM handler (the bake's, set before import bpy)."""
    with open(f"/proc/{pid}/status") as f:
        mask = next(int(l.split()[1], 16) for l in f if l.startswith("SigCgt:"))
    return bool(mask & (1 << (signal.SIGTERM - 1)))


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_stopped_mid_bake_then_resumed_is_the_uninterrupted_bake(recording, uninterrupted, tmp_path, sig):
    out = tmp_path / "shot.blend"
    p = start(bake_args(recording, out))
    seen = ""
    while "sampling [" not in seen:                 # the first step (32 frames) is done
        c = p.stderr.read(1)
        assert c, f"the bake ended before its first progress line: {seen[-2000:]}"
        seen += c
    p.send_signal(sig)
    _, err = p.communicate(timeout=300)
    err = seen + err
    assert p.returncode == 128 + sig, err[-2000:]
    assert "Traceback" not in err and "checkpoint kept" in err, err[-2000:]
    done = int(err.split("interrupted at frame ")[1].split()[0])
    assert 32 <= done < FRAMES and not out.exists()
    r = run_py(bake_args(recording, out))
    assert r.returncode == 0, r.stderr
    assert f"resuming from checkpoint: {done} of {FRAMES} frames already done" in r.stderr
    got = keys(out)
    assert got.keys() == uninterrupted.keys()
    for k, v in uninterrupted.items():
        assert got[k] == v, f"{k}: resumed keys differ from the uninterrupted bake"
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".vem-bake.npz")], "checkpoint left behind"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_stopped_while_blender_starts_is_a_clean_stop(recording, tmp_path, sig):
    out = tmp_path / "early.blend"
    p = start(bake_args(recording, out))
    t_end = time.monotonic() + 120
    while not catches_sigterm(p.pid):
        assert p.poll() is None and time.monotonic() < t_end, p.stderr.read()[-2000:]
        time.sleep(0.002)
    p.send_signal(sig)                               # now inside import bpy / scene set-up
    _, err = p.communicate(timeout=300)
    assert p.returncode == 128 + sig, f"rc {p.returncode}: {err[-3000:]}"
    assert "Traceback" not in err and "Error" not in err, err[-3000:]
    assert "stopped before the first frame; nothing was written" in err, err[-2000:]
    assert not out.exists()
