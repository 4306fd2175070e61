"""The Dask farm with the real engine: a ``dask scheduler`` and two ``dask worker``
processes on loopback (started here, stopped by pid) render a small baked rig with Cycles;
the frames must equal, pixel for pixel, the same frames rendered in one process by the
``render`` verb (fixed seed). Also: a worker killed by pid in the middle of a chunk, a rerun
that skips whole frames, and the errors (bad .blend, frames outside the scene, unreachable
scheduler, full output disk)."""
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from conftest import ROOT, run_py
from vem_eval.farm_rig import make_rig_blend

FRAMES, RES, SAMPLES = 24, "64x48", 4
DASK = os.path.join(os.path.dirname(sys.executable), "dask")


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    return make_rig_blend(str(tmp_path_factory.mktemp("farmrig")), frames=FRAMES)


@pytest.fixture(scope="module")
def reference(rig, tmp_path_factory):
    """The frames rendered one after another in one process (``render`` verb)."""
    out = str(tmp_path_factory.mktemp("farmref"))
    r = run_py(["-m", "vem_lights", "render", rig, "--out", out, "--res", RES, "--samples", str(SAMPLES)])
    assert r.returncode == 0, r.stderr[-3000:]
    return {f: _pixels(os.path.join(out, f"frame_{f:05d}.png")) for f in range(1, FRAMES + 1)}


class Farm:
    """A scheduler and workers as separate processes on 127.0.0.1."""

    def __init__(self, tmp):
        self.tmp, self.procs, self.workers = tmp, [], {}
        self.env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
        sched_file = os.path.join(tmp, "scheduler.json")
        self.log = open(os.path.join(tmp, "dask.log"), "w")
        self._start([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                     "--scheduler-file", sched_file])
        for _ in range(300):
            if os.path.exists(sched_file) and os.path.getsize(sched_file):
                break
            time.sleep(0.1)
        with open(sched_file) as f:
            self.address = json.load(f)["address"]

    def _start(self, cmd):
        p = subprocess.Popen(cmd, env=self.env, cwd=self.tmp, stdout=self.log, stderr=subprocess.STDOUT)
        self.procs.append(p)
        return p

    def add_worker(self, name):
        self.workers[name] = self._start([DASK, "worker", self.address, "--name", name, "--nthreads", "1",
                                          "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"])

    def client(self):
        from distributed import Client

        return Client(self.address, timeout=30)

    def stop(self):
        for p in reversed(self.procs):
            if p.poll() is None:
                os.kill(p.pid, signal.SIGTERM)
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.kill(p.pid, signal.SIGKILL)
                p.wait()
        self.log.close()


@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    f = Farm(str(tmp_path_factory.mktemp("dask")))
    try:
        f.add_worker("w1")
        f.add_worker("w2")
        with f.client() as c:
            c.wait_for_workers(2, timeout=120)
        yield f
    finally:
        f.stop()


def _pixels(path):
    """The PNG's 8-bit values as written (no conversion)."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(path)
    assert not buf.has_error, f"{path}: {buf.geterror()}"
    return buf.get_pixels(oiio.UINT8)


def _farm_cli(rig, out, *extra, timeout=300):
    return run_py(["-m", "vem_lights", "farm", "render", rig, "--out", out, "--res", RES,
                   "--samples", str(SAMPLES), *extra], timeout=timeout)


def _assert_frames_match(out, reference, frames):
    names = sorted(os.listdir(out))
    assert names == [f"frame_{f:05d}.png" for f in frames], "one whole file per frame, no partials"
    for f in frames:
        got = _pixels(os.path.join(out, f"frame_{f:05d}.png"))
        assert np.array_equal(got, reference[f]), f"frame {f} differs from the one-process render"


def test_two_workers_match_one_process(farm, rig, reference, tmp_path):
    from vem_lights.farm import dask_farm

    out = str(tmp_path / "frames")
    seen = []
    rep = dask_farm.render(rig, out, frames=f"1-{FRAMES}", chunk=5, scheduler=farm.address, res=RES,
                           samples=SAMPLES, progress=lambda d, t: seen.append((d, t)))
    assert rep["missing"] == [] and rep["errors"] == {} and rep["rendered"] == list(range(1, FRAMES + 1))
    chunks = sorted(tuple(c["frames"]) for c in rep["chunks"])
    assert chunks == [tuple(range(a, min(a + 5, FRAMES + 1))) for a in range(1, FRAMES + 1, 5)], \
        "contiguous chunks of at most --chunk frames"
    assert {c["worker"] for c in rep["chunks"]} == {"w1", "w2"}, "both workers rendered"
    assert len({c["bpy_import_s"] for c in rep["chunks"] if c["worker"] == "w1"}) == 1, \
        "bpy imported once per worker process"
    assert seen[-1] == (FRAMES, FRAMES) and len(seen) > len(rep["chunks"]), "per-frame progress"
    _assert_frames_match(out, reference, range(1, FRAMES + 1))


def test_cli_progress_rerun_skips_whole_frames(farm, rig, reference, tmp_path):
    out = str(tmp_path / "frames")
    r = _farm_cli(rig, out, "--scheduler", farm.address, "--frames", "1-12", "--chunk", "4")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "12/12" in r.stderr and "/s ETA" in r.stderr, "a progress bar with rate and ETA"
    assert "12 frames rendered, 0 already done, 0 missing" in r.stdout
    r = _farm_cli(rig, out, "--scheduler", farm.address, "--frames", "1-12", "--chunk", "4")
    assert r.returncode == 0 and "0 frames rendered, 12 already done" in r.stdout, r.stdout + r.stderr[-2000:]
    # A truncated frame (a copy interrupted by someone) and a deleted one are rendered again.
    p5 = os.path.join(out, "frame_00005.png")
    with open(p5, "r+b") as f:
        f.truncate(os.path.getsize(p5) // 2)
    os.remove(os.path.join(out, "frame_00009.png"))
    r = _farm_cli(rig, out, "--scheduler", farm.address, "--frames", "1-12", "--chunk", "4")
    assert r.returncode == 0 and "2 frames rendered, 10 already done" in r.stdout, r.stdout + r.stderr[-2000:]
    _assert_frames_match(out, reference, range(1, 13))


def test_errors_name_what_was_wrong(farm, rig, tmp_path):
    out = str(tmp_path / "o")
    bad = tmp_path / "bad.blend"
    bad.write_bytes(b"not a blend file at all")
    r = _farm_cli(str(bad), out, "--scheduler", farm.address)
    assert r.returncode == 1 and "bad.blend: not a .blend file" in r.stderr, r.stderr[-2000:]
    trunc = tmp_path / "trunc.blend"
    with open(rig, "rb") as f:
        trunc.write_bytes(f.read(4096))
    r = _farm_cli(str(trunc), out, "--scheduler", farm.address)
    assert r.returncode == 1 and "trunc.blend: not a readable .blend" in r.stderr, r.stderr[-2000:]
    r = _farm_cli(rig, out, "--scheduler", farm.address, "--frames", "20-30")
    assert r.returncode == 1 and "frames 25-30 outside scene" in r.stderr and "(frames 1-24)" in r.stderr, \
        r.stderr[-2000:]
    r = _farm_cli(rig, out, "--scheduler", farm.address, "--frames", "3-x")
    assert r.returncode == 1 and "--frames '3-x'" in r.stderr, r.stderr[-2000:]
    import socket

    with socket.socket() as s:   # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        dead = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    r = _farm_cli(rig, out, "--scheduler", dead, "--timeout", "2")
    assert r.returncode == 1 and f"--scheduler {dead}: unreachable" in r.stderr, r.stderr[-2000:]
    assert not os.path.exists(out) or os.listdir(out) == [], "nothing written by a failed start"


def test_full_output_disk_is_a_clear_error(rig, tmp_path):
    """The embedded cluster (no scheduler) writing into a 48 KiB tmpfs: the frames that fit
    are whole, the rest are reported, the error names the full folder."""
    if shutil.which("unshare") is None:
        pytest.skip("needs unshare(1) to mount a private tmpfs")
    out = str(tmp_path / "small")
    os.makedirs(out)
    script = (f'mount -t tmpfs -o size=48k tmpfs "{out}" || exit 77; '
              f'exec "{sys.executable}" -m vem_lights farm render "{rig}" --out "{out}" --res {RES} '
              f'--samples {SAMPLES} --frames 1-12 --chunk 12 --workers 1')
    r = subprocess.run(["unshare", "-rm", "sh", "-c", script + f'; ls -a "{out}" >&2'],
                       capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, PYTHONPATH=ROOT), cwd=ROOT)
    if r.returncode == 77:
        pytest.skip(f"cannot mount a tmpfs in a private namespace: {r.stderr[-300:]}")
    assert r.returncode == 1, r.stdout + r.stderr[-3000:]
    assert f"output folder {out} is full" in r.stderr and "could not be written" in r.stderr, r.stderr[-3000:]
    assert "frames not rendered" in r.stderr


def test_worker_killed_mid_chunk_costs_only_that_chunk(farm, rig, reference, tmp_path):
    """Kill w1 (by pid, SIGKILL) once it has written part of its chunk: the scheduler gives
    the chunk to w2, which skips the frames already whole; every other chunk ran once."""
    from vem_lights.farm import dask_farm

    out = str(tmp_path / "frames")
    os.makedirs(out)
    result, killed = {}, {}

    def run():
        try:
            result["rep"] = dask_farm.render(rig, out, frames=f"1-{FRAMES}", chunk=6, scheduler=farm.address,
                                             res=RES, samples=SAMPLES)
        except Exception as exc:
            result["exc"] = exc

    t = threading.Thread(target=run)
    t.start()
    with farm.client() as mon:
        deadline = time.monotonic() + 300
        while "frames" not in killed and t.is_alive() and time.monotonic() < deadline:
            names = {a: w["name"] for a, w in mon.scheduler_info()["workers"].items()}
            for addr, keys in mon.processing().items():
                if names.get(addr) != "w1":
                    continue
                for key in keys:
                    if not str(key).startswith("vem-chunk-"):
                        continue
                    a, b = (int(v) for v in str(key).split("-")[2:4])
                    have = [f for f in range(a, b + 1) if os.path.exists(os.path.join(out, f"frame_{f:05d}.png"))]
                    if have and b not in have:
                        os.kill(farm.workers["w1"].pid, signal.SIGKILL)
                        killed.update(frames=(a, b), had=have)
                        break
            time.sleep(0.05)
    t.join(timeout=600)
    assert "frames" in killed, "w1 was never caught in the middle of a chunk"
    assert "exc" not in result, result.get("exc")
    rep = result["rep"]
    assert rep["missing"] == [] and rep["errors"] == {}, rep
    a, b = killed["frames"]
    redone = [c for c in rep["chunks"] if c["frames"] == list(range(a, b + 1))]
    assert len(redone) == 1 and redone[0]["worker"] == "w2", "the killed chunk ran again on w2"
    assert set(killed["had"]) <= set(redone[0]["skipped"]), "frames w1 finished were kept"
    assert not set(killed["had"]) & set(redone[0]["rendered"]), "w1's whole frames were not rendered again"
    # Every other chunk rendered its frames once; one that w1 had finished but whose result
    # was lost with w1 is recomputed by the scheduler and then renders nothing (all whole).
    rendered = [f for c in rep["chunks"] for f in c["rendered"]]
    assert len(rendered) == len(set(rendered)), "no frame rendered twice"
    for c in rep["chunks"]:
        if c is not redone[0]:
            assert c["skipped"] == [] or c["rendered"] == [], c
    _assert_frames_match(out, reference, range(1, FRAMES + 1))


def test_panel_render_on_farm(farm, rig, reference, tmp_path):
    """The Bake & Playback panel's Render on Farm: refused without online access, then the
    saved file's range rendered on the scheduler, the same pixels as the one-process render."""
    from blender_helpers import run_blender

    blend, out = str(tmp_path / "shot.blend"), str(tmp_path / "farm_frames")
    res = run_blender(f"""
        out = {{}}
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.context.preferences.system.use_online_access = True
        bpy.context.scene.vem_lights.farm_address = {farm.address!r}
        try:
            bpy.ops.vem.render_farm()
        except RuntimeError as exc:
            out["unsaved"] = str(exc)
        bpy.ops.wm.open_mainfile(filepath={rig!r})
        s = bpy.context.scene
        s.frame_end = 6
        s.render.resolution_x, s.render.resolution_y, s.render.resolution_percentage = 64, 48, 100
        v = s.vem_lights
        v.farm_address, v.farm_output, v.farm_chunk, v.farm_samples = {farm.address!r}, {out!r}, 4, {SAMPLES}
        bpy.ops.wm.save_as_mainfile(filepath={blend!r})
        bpy.context.preferences.system.use_online_access = False
        try:
            bpy.ops.vem.render_farm()
        except RuntimeError as exc:
            out["offline"] = str(exc)
        bpy.context.preferences.system.use_online_access = True
        out["online"] = sorted(bpy.ops.vem.render_farm())
        out["status"] = s.vem_lights.farm_status
        done(out)
    """)
    assert "save the .blend first" in res["unsaved"], res
    assert "allow online access" in res["offline"], res
    assert res["online"] == ["FINISHED"] and res["status"].startswith("Farm done"), res
    _assert_frames_match(out, reference, range(1, 7))
