"""core.bake_job: bad frames held and listed, cancel keeps a checkpoint, resume continues it
and gives the same result as an uninterrupted run."""
import numpy as np
import pytest

from vem_lights.core.pipeline import light_stream as pipeline
from vem_lights.core.pipeline.bake_job import BakeJob
from vem_lights.core.errors import SourceError


@pytest.fixture(scope="module")
def maps(bundled_maps):
    from vem_lights.core.envmap import box_downsample

    base = box_downsample(bundled_maps["courtyard"], 16)   # 32×64
    return [np.roll(base, 2 * i, axis=1) * (1 + 0.1 * i) for i in range(12)]


def test_bad_frame_is_held_and_reported(maps):
    seq = list(maps)
    seq[4] = SourceError("frame 4: truncated EXR")
    seq[7] = maps[7].copy()
    seq[7][0, 0, 0] = np.nan           # refused by the sampler unless sanitized
    job = BakeJob(pipeline.MapLightStream(seq, 8, sanitize=False), step_frames=5)
    arr = job.run()
    assert len(arr) == 12 and sorted(arr.errors) == [4, 7]
    assert "truncated EXR" in arr.errors[4] and "frame 7" in arr.errors[7]
    # a bad frame holds the map: the temporal pipeline sees the previous good map again, so its
    # clock runs on and the result is the run where that map was captured twice
    held = list(maps)
    held[4], held[7] = maps[3], maps[6]
    ref = BakeJob(pipeline.MapLightStream(held, 8, sanitize=False), step_frames=5).run()
    assert np.array_equal(arr.rgb, ref.rgb) and np.array_equal(arr.directions, ref.directions)
    assert not np.allclose(arr.rgb[5], arr.rgb[4])


def test_first_frame_bad_gives_black_not_nan(maps):
    seq = [SourceError("frame 0: gone")] + list(maps[:3])
    arr = BakeJob(pipeline.MapLightStream(seq, 4)).run()
    assert arr.black[0] and np.all(arr.rgb[0] == 0) and np.isfinite(arr.directions).all()


def test_cancel_then_resume_equals_uninterrupted(maps, tmp_path):
    ck = str(tmp_path / "shot.npz")
    full = BakeJob(pipeline.MapLightStream(maps, 8), step_frames=3).run()
    job = BakeJob(pipeline.MapLightStream(maps, 8), checkpoint=ck, step_frames=3)
    steps = job.steps()
    next(steps)
    next(steps)
    job.cancel()
    with pytest.raises(StopIteration):
        next(steps)
    assert job.done == 6 and (tmp_path / "shot.npz").exists()
    again = BakeJob(pipeline.MapLightStream(maps, 8), checkpoint=ck, step_frames=3)
    assert again.resume() == 6
    arr = again.run()
    assert len(arr) == 12 and np.allclose(arr.rgb, full.rgb) and np.allclose(arr.directions, full.directions)
    assert arr.index.tolist() == list(range(12))
    again.discard_checkpoint()
    assert not (tmp_path / "shot.npz").exists()


def test_resume_refuses_another_bakes_checkpoint(maps, tmp_path):
    ck = str(tmp_path / "c.npz")
    job = BakeJob(pipeline.MapLightStream(maps, 8), checkpoint=ck, step_frames=2)
    steps = job.steps()
    next(steps)
    steps.close()                      # abandoned: the finally block writes the checkpoint
    other = BakeJob(pipeline.MapLightStream(maps, 16), checkpoint=ck)
    with pytest.raises(ValueError, match="different bake"):
        other.resume()


def test_sequence_patterns_hash_folder_and_glob(tmp_path):
    from vem_lights.core.acquisition.numbering import find_sequence

    for i in (3, 1, 2):
        (tmp_path / f"shot.{i:04d}.exr").write_bytes(b"x")
    (tmp_path / "notes.txt").write_text("x")
    by_hash = find_sequence(str(tmp_path / "shot.####.exr"))
    assert [p[-13:] for _, p in by_hash] == ["shot.0001.exr", "shot.0002.exr", "shot.0003.exr"]
    assert find_sequence(str(tmp_path)) == by_hash
    assert find_sequence(str(tmp_path / "shot.*.exr")) == by_hash
    assert find_sequence(str(tmp_path / "*.exr")) == by_hash
    with pytest.raises(SourceError, match="no files match"):
        find_sequence(str(tmp_path / "none.####.exr"))
    with pytest.raises(SourceError, match="no numbered .exr files match"):
        find_sequence(str(tmp_path / "none.*.exr"))


def test_temporal_sampler_plugs_in_with_its_delay(maps):
    """core/temporal's TemporalSampler as the pipeline's temporal stage: its delay reaches
    the bake, a bad frame feeds the previous map again (the filter's clock keeps running)."""
    from vem_lights.core.temporal.filter_design import load_preset
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler

    seq = list(maps)
    seq[5] = SourceError("frame 5: unreadable")
    tp = TemporalSampler.from_options(8, filter="fir_25fps", sanitize=True)
    arr = BakeJob(pipeline.MapLightStream(seq, 8, temporal=tp)).run()
    assert arr.delay_frames == pytest.approx(load_preset("fir_25fps").delay_frames) and arr.delay_frames > 0
    assert len(arr) == 12 and sorted(arr.errors) == [5]
    assert np.isfinite(arr.rgb).all() and (arr.rgb.sum(axis=(1, 2)) > 0).all()
