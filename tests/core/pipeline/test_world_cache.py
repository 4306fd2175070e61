"""The remapped maps a bake's world plays (core/pipeline/world_cache.py): half-float EXR files
named by position, the polar hemisphere on a black lower half, a rerun reusing what is there."""
import os
from types import SimpleNamespace

import numpy as np
import pytest

from vem_lights.core.acquisition.frame import Frame
from vem_lights.core.pipeline import world_cache


class Source:
    def __init__(self, maps, bad=()):
        self.maps, self.bad, self.reads = maps, set(bad), 0

    def frames(self, start=0):
        for k in range(start, len(self.maps)):
            self.reads += 1
            if k in self.bad:
                yield Frame(k, 0.04 * k, None, skip=("unreadable", f"frame {k}: broken"))
            else:
                yield Frame(k, 0.04 * k, self.maps[k])


def _read(path):
    import OpenImageIO as oiio

    i = oiio.ImageInput.open(path)
    spec = i.spec()
    a = np.asarray(i.read_image(0, 0, 0, 3, oiio.FLOAT)).reshape(spec.height, spec.width, 3)
    i.close()
    return spec, a


@pytest.mark.parametrize("layout,shape", [("latlong", (16, 32)), ("polar_hemi", (8, 32))])
def test_maps_written_half_by_position_and_reused(tmp_path, layout, shape):
    rng = np.random.default_rng(11)
    maps = [rng.uniform(0.0, 50.0, shape + (3,)).astype(np.float32) for _ in range(6)]
    src = Source(maps, bad=(1,))
    first, written, mb = world_cache.write_maps(src, [4, 2, 2, 3], str(tmp_path), layout)
    assert first == str(tmp_path / "map.0003.exr") and written == 3 and 0 < mb < 0.1
    assert sorted(os.listdir(tmp_path)) == ["map.0003.exr", "map.0004.exr", "map.0005.exr"]
    for k in (2, 3, 4):
        spec, a = _read(str(tmp_path / f"map.{k + 1:04d}.exr"))
        want = maps[k] if layout == "latlong" else np.concatenate([maps[k], 0 * maps[k]])
        assert str(spec.format) == "half" and a.shape == want.shape
        np.testing.assert_allclose(a, want, rtol=1e-3)          # half: 11 bits of mantissa
    again = Source(maps)
    assert world_cache.write_maps(again, [2, 3, 4], str(tmp_path), layout)[1] == 0 and again.reads == 0
    with pytest.raises(ValueError, match="position 1"):
        world_cache.write_maps(Source(maps, bad=(1,)), [1], str(tmp_path / "b"), layout)
    assert not os.listdir(tmp_path / "b")                      # nothing half written


def test_cache_key_follows_what_makes_the_maps(tmp_path):
    f = tmp_path / "shot.0001.exr"
    f.write_bytes(b"x")
    s = SimpleNamespace(source_path=str(tmp_path / "shot.####.exr"), calibration="NONE", projection="polar_hemi")
    k = world_cache.cache_key(s, [str(f)])
    assert k.startswith("shot_") and k == world_cache.cache_key(s, [str(f)])
    assert world_cache.cache_key(SimpleNamespace(**{**vars(s), "calibration": "mirror_ball_1024"}), [str(f)]) != k
    f.write_bytes(b"changed")
    assert world_cache.cache_key(s, [str(f)]) != k


def test_a_new_set_of_maps_replaces_older_sets_of_the_same_recording_only(tmp_path):
    rng = np.random.default_rng(3)
    maps = [rng.uniform(0.0, 5.0, (8, 16, 3)).astype(np.float32) for _ in range(3)]
    shot, other = str(tmp_path / "shot.####.exr"), str(tmp_path / "other.####.exr")
    base = tmp_path / "vem_world_maps"
    world_cache.write_maps(Source(maps), [0, 1], str(base / "shot_old"), source_path=shot)
    world_cache.write_maps(Source(maps), [0], str(base / "other_1"), source_path=other)
    (base / "by_hand").mkdir()                              # no manifest: not ours to remove
    (base / "by_hand" / "keep.txt").write_text("x")
    world_cache.write_maps(Source(maps), [2], str(base / "shot_new"), source_path=shot)
    assert world_cache.prune_stale(str(base / "shot_new"), shot) == ["shot_old"]
    assert sorted(os.listdir(base)) == ["by_hand", "other_1", "shot_new"]
    assert sorted(os.listdir(base / "shot_new")) == ["map.0003.exr", world_cache.MANIFEST]
    assert world_cache.prune_stale(str(base / "shot_new"), shot) == []        # idempotent
