"""A resumed bake is bit-identical to an uninterrupted one: the checkpoint holds the whole
temporal state (filter histories, tracked cells, source records), saved at several points of a
bake (as a kill -9 right after that save would leave it) and, once, by killing a real bake
process with SIGKILL. Sequences: a pan of a seeded random base map with a moving sun disc, a
second source that appears and vanishes, a bad frame, and an adaptive light count (N changes)."""
import json
import os
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest

from vem_lights.core.errors import SourceError
from vem_lights.core.pipeline import light_stream
from vem_lights.core.pipeline.bake_job import BakeJob
from vem_lights.core.temporal import snapshot
from vem_lights.core.temporal.temporal_sampler import TemporalSampler
from vem_eval.sequences.map_ops import add_disc, rotate_azimuth

pytestmark = pytest.mark.fault

FIELDS = ("ids", "directions", "rgb", "solid_angle", "present", "index", "time", "black")


def make_maps(bundled_maps, seed, frames=18):
    """A seeded family: base map, pan rate, sun path, a second source's life, one bad frame."""
    from vem_lights.core.envmap import box_downsample

    rng = np.random.default_rng(seed)
    names = sorted(bundled_maps)
    base = box_downsample(bundled_maps[names[rng.integers(len(names))]], 16)     # 64×32
    pan = rng.uniform(0.4, 2.0)
    az0, el = rng.uniform(0, 2 * np.pi), rng.uniform(0.2, 0.9)
    on, off = int(rng.integers(3, 8)), int(rng.integers(10, 15))
    bad = int(rng.integers(1, frames - 1))
    out = []
    for t in range(frames):
        m = rotate_azimuth(base, pan * t).astype(np.float32)
        a = az0 + 0.05 * t
        m = add_disc(m, (np.cos(a) * np.cos(el), np.sin(a) * np.cos(el), np.sin(el)), 4.0,
                     [30.0 * float(m.mean()) + 1.0] * 3)
        if on <= t < off:
            m = add_disc(m, (-0.4, 0.3, 0.8), 3.0, [50.0 * float(m.mean()) + 1.0] * 3)
        out.append(SourceError(f"frame {t}: unreadable (injected)") if t == bad else m.astype(np.float32))
    return out


CONFIGS = {
    "tracked-sources-auto-n": lambda: TemporalSampler.from_options("auto", filter="fir_25fps", n_range=(4, 24),
                                                       tracked_options={"sources": True}, sanitize=True),
    "tracked-fixed-n": lambda: TemporalSampler.from_options(16, filter="fir_25fps", tracked_options={"sources": True},
                                                sanitize=True),
    "native-frame-clustered": lambda: TemporalSampler.from_options(16, filter="fir_25fps", estimator="cell",
                                                       cluster_q=6, sanitize=True),
}


def pipe(maps, config):
    return light_stream.MapLightStream(maps, 16, temporal=CONFIGS[config]())


def assert_same(a, b, what):
    for f in FIELDS:
        assert np.array_equal(getattr(a, f), getattr(b, f)), f"{what}: {f} differs"
    assert a.errors == b.errors, what


@pytest.mark.parametrize("config", sorted(CONFIGS))
@pytest.mark.parametrize("seed", [0, 1])
def test_resume_from_every_checkpoint_is_bit_identical(bundled_maps, tmp_path, config, seed):
    maps = make_maps(bundled_maps, seed)
    full = BakeJob(pipe(maps, config), step_frames=4).run()
    ns = {len(l) for _, _, l in full.frames()} if config.endswith("auto-n") else None
    ck = str(tmp_path / "ck.npz")
    saved = []
    job = BakeJob(pipe(maps, config), checkpoint=ck, step_frames=4, checkpoint_every_s=-1)
    for done, _ in job.steps():
        if done < job.total:
            saved.append((done, str(tmp_path / f"ck{done}.npz")))
            shutil.copy(ck, saved[-1][1])
    assert [d for d, _ in saved] == [4, 8, 12, 16]
    for done, path in saved:
        again = BakeJob(pipe(maps, config), checkpoint=path, step_frames=4)
        assert again.resume() == done
        assert_same(again.run(), full, f"seed {seed} {config}, resumed at {done}")
    if ns is not None:
        assert len(ns) > 1, f"seed {seed}: the light count never changed ({ns}); the case tests nothing"


def test_the_comparison_catches_state_left_out(bundled_maps, tmp_path):
    """Restoring all but one stateful part (the tracked cells) gives another bake: the test above
    would fail for a state the checkpoint does not hold."""
    maps = make_maps(bundled_maps, 3)
    full = BakeJob(pipe(maps, "tracked-fixed-n"), step_frames=4).run()
    ck = str(tmp_path / "ck.npz")
    job = BakeJob(pipe(maps, "tracked-fixed-n"), checkpoint=ck, step_frames=4, checkpoint_every_s=-1)
    steps = job.steps()
    next(steps), next(steps)
    steps.close()
    again = BakeJob(pipe(maps, "tracked-fixed-n"), checkpoint=ck, step_frames=4)
    again.resume()
    again.pipeline.temporal.tracker.reset()          # the tracked cells forgotten
    with pytest.raises(AssertionError, match="differs"):
        assert_same(again.run(), full, "tracker left out")


def test_an_attribute_that_cannot_be_saved_is_named():
    tp = CONFIGS["tracked-fixed-n"]()
    tp.filter.on_step = lambda lights: lights       # e.g. a callback someone adds later
    with pytest.raises(snapshot.SnapshotError, match=r"TemporalSampler\.filter\.on_step"):
        snapshot.capture(tp)


def test_checkpoint_is_small_and_does_not_reread_done_frames(bundled_maps, tmp_path):
    maps = make_maps(bundled_maps, 4)
    ck = str(tmp_path / "ck.npz")
    job = BakeJob(pipe(maps, "tracked-sources-auto-n"), checkpoint=ck, step_frames=6)
    steps = job.steps()
    next(steps)
    steps.close()
    assert os.path.getsize(ck) < 2_000_000
    read = []

    class Counting(light_stream.MapSource):
        def frames(self, start=0):
            read.append(start)
            return super().frames(start)

    p = pipe(maps, "tracked-sources-auto-n")
    p.source = Counting(maps)
    again = BakeJob(p, checkpoint=ck, step_frames=6)
    assert again.resume() == 6
    again.run()
    assert read == [6]                                # straight to the first new frame


CHILD = r"""
import sys
sys.path.insert(0, sys.argv[1])
from vem_lights.core.acquisition.open_source import open_source
from vem_lights.core.pipeline import light_stream
from vem_lights.core.pipeline.bake_job import BakeJob
from vem_lights.core.temporal.temporal_sampler import TemporalSampler
tp = TemporalSampler.from_options(16, filter="fir_25fps", tracked_options={"sources": True}, sanitize=True)
p = light_stream.SourceLightStream(open_source(sys.argv[2], fps=25), tp)
job = BakeJob(p, checkpoint=sys.argv[3], step_frames=1, checkpoint_every_s=-1)
if job.resume():
    print("resumed", job.resumed_from, flush=True)
for done, total in job.steps():
    print(done, flush=True)
    if done == int(sys.argv[4]):
        import time
        time.sleep(60)        # stands still here until the parent kills it
"""


def write_exr_sequence(folder, maps):
    import OpenEXR

    for k, m in enumerate(maps):
        if isinstance(m, Exception):
            (folder / f"shot.{k + 1:04d}.exr").write_bytes(b"not an exr")
            continue
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"RGB": np.ascontiguousarray(m, np.float32)}).write(str(folder / f"shot.{k + 1:04d}.exr"))


@pytest.mark.parametrize("kill_at", [3, 11])
def test_kill_9_then_resume_is_bit_identical(bundled_maps, tmp_path, root, kill_at):
    """A real bake process on an EXR sequence (with a bad file), SIGKILLed mid-run."""
    from vem_lights.core.acquisition.open_source import open_source

    maps = make_maps(bundled_maps, 5, frames=14)
    write_exr_sequence(tmp_path, maps)
    spec = str(tmp_path / "shot.####.exr")
    ck = str(tmp_path / "ck.npz")

    def fresh():
        tp = CONFIGS["tracked-fixed-n"]()
        return light_stream.SourceLightStream(open_source(spec, fps=25), tp)

    full = BakeJob(fresh()).run()
    child = subprocess.Popen([sys.executable, "-c", CHILD, root, spec, ck, str(kill_at)],
                             stdout=subprocess.PIPE, text=True)
    for line in child.stdout:
        if line.strip() == str(kill_at):
            break
    os.kill(child.pid, signal.SIGKILL)
    child.wait(30)
    again = BakeJob(fresh(), checkpoint=ck)
    assert again.resume() == kill_at
    assert_same(again.run(), full, f"killed at {kill_at}")
    assert len(full.errors) == 1 and "not a readable OpenEXR file" in next(iter(full.errors.values()))
