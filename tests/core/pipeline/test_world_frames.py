"""The map that goes with the lamps, without Blender: the live ring hands each frame's lights the
map of the input the filter's delay back (a real TemporalSampler: its meta['frame'] agrees);
the bake's world positions follow the lamps' key times, holding bad frames; the pixel buffer is
Blender's row order and is not re-allocated."""
import numpy as np
import pytest

from vem_lights.core.pipeline.map_ring import MAX_DEPTH, MapMatchedStep, MapRing, depth_for
from vem_lights.core.rig import timing
from vem_lights.core.rig.world_frames import WorldPixels, world_positions


def _marker_maps(n, h=16, w=32, seed=0):
    rng = np.random.default_rng(seed)
    maps = []
    for k in range(n):
        m = rng.uniform(0.05, 0.2, (h, w, 3)).astype(np.float32)
        m[h // 3, k % w] = 40.0          # the marker's column says which frame this is
        maps.append(m)
    return maps


def test_ring_is_bounded_and_clamps():
    r = MapRing(3)
    for k in range(10):
        r.put(k, np.full(1, k))
    assert len(r) == 3
    assert r.get(8)[0] == 8 and r.get(2)[0] == 7 and r.get(42)[0] == 9
    with pytest.raises(KeyError):
        MapRing(1).get(0)
    with pytest.raises(ValueError, match="delay"):
        depth_for(float("nan"))
    with pytest.raises(ValueError, match="more than"):
        depth_for(MAX_DEPTH + 5)


@pytest.mark.parametrize("fir", ["fir_25fps", "fir_60fps", "iir_lowdelay_30fps", None])
def test_live_lights_carry_the_map_they_describe(fir):
    """Each step's lights carry the map of input k − round(delay) (the first while priming), the
    input the TemporalSampler itself says they describe (meta['frame']); a refused frame does
    not advance either clock, and the ring holds no more than the delay needs."""
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler

    tp = TemporalSampler.from_options(8, filter=fir, sanitize=False)
    step = MapMatchedStep(tp.step, tp.delay_frames)
    maps = _marker_maps(24, seed=hash(str(fir)) % 1000)
    d = int(round(tp.delay_frames))
    fed = []
    for k, m in enumerate(maps):
        if k in (7, 13):                 # a corrupt frame the sampler refuses
            with pytest.raises(ValueError):
                step(np.full_like(m, np.nan))
        lights = step(m)
        fed.append(m)
        j = len(fed) - 1
        want = max(j - d, 0)
        assert lights.meta["map_frame"] == want == max(lights.meta["frame"], 0), (fir, k)
        assert lights.meta["map"] is fed[want]
        assert len(step.ring) <= d + 1
    print(f"{fir}: delay {tp.delay_frames:g}, ring depth {step.ring.depth}")


def test_world_positions_follow_the_key_times_and_hold_bad_frames():
    """At the scene frame where the bake keys output step k (keyframes.key_frames), the world
    shows capture k − delay; seeded random rates, offsets and delays, compensation on and off."""
    rng = np.random.default_rng(5)
    for trial in range(40):
        count = int(rng.integers(5, 40))
        vem_fps = float(rng.choice([24, 25, 30, 50]))
        scene_fps = float(rng.choice([24, 25, 30, 48, 60]))
        delay = float(rng.choice([0.0, 4.0, 9.0, 0.850837]))
        comp = bool(rng.integers(2))
        t_off = float(rng.choice([0.0, 0.2]))
        bad = set(int(b) for b in rng.choice(count, size=min(3, count - 1), replace=False))
        used = delay if comp else 0.0
        ks = np.arange(count)
        x = np.array([timing.scene_frame_of(k, scene_fps, vem_fps, 1, t_off, used) for k in ks])
        got = world_positions(x, scene_fps, vem_fps, count, 1, t_off, delay, comp, "nearest", bad)
        for k, g in zip(ks, got):
            want = min(max(int(np.floor(k - delay + 0.5)), 0), count - 1)
            while want in bad and want > 0:
                want -= 1
            if want in bad:                      # bad up to the start: the first good one
                want = min(set(range(count)) - bad)
            assert g == want, f"trial {trial} (seed 5): step {k} shows {g}, expected {want}"


def test_world_positions_bad_input():
    with pytest.raises(ValueError, match="no frames"):
        world_positions([1], 25, 25, 0)
    from vem_lights.core.errors import SourceError
    with pytest.raises(SourceError, match="every one"):
        world_positions([1], 25, 25, 3, bad={0, 1, 2})


@pytest.mark.parametrize("use_cv2", [True, False])
def test_world_pixels_layout_and_reuse(use_cv2):
    """Bottom row first, alpha 1, the buffer kept; OpenCV's path equals the numpy one (odd
    sizes, float64 and non-contiguous input too)."""
    px, ref = WorldPixels(), WorldPixels()
    for h, w in ((8, 16), (7, 13)):
        m = _marker_maps(1, h, w)[0]
        a = px.fill(m, use_cv2=use_cv2).reshape(h, w, 4)
        assert np.array_equal(a[::-1, :, :3], m) and np.all(a[..., 3] == 1.0)
        buf = px.buf
        px.fill(m * 2, use_cv2=use_cv2)
        assert px.buf is buf, "the buffer is kept from frame to frame"
        odd = np.asfortranarray(m.astype(np.float64) * 3)
        assert np.array_equal(px.fill(odd, use_cv2=use_cv2), ref.fill(odd, use_cv2=False))
        hemi = px.fill(m, "polar_hemi", use_cv2=use_cv2).reshape(2 * h, w, 4)
        assert np.array_equal(hemi[h:][::-1, :, :3], m) and not hemi[:h, :, :3].any()
        assert np.all(hemi[..., 3] == 1.0)
    with pytest.raises(ValueError, match="map is"):
        px.fill(np.zeros(3))
