"""The randomized stability suite, quick subset (benchmarks/bench_stability_suite.py runs it
all): seeded cases on bundled HDRIs, each against its floor from the same run; a failing
case prints its kind, map and seed. And the rig verb: delay-compensated frames with ids."""
import json

import numpy as np
import pytest

from vem_eval import stability_metrics as sm
from vem_eval.sequences.random_motion import random_sequence
from vem_eval.stability_suite import describe, run_case
from vem_lights.core.lights import Lights


def test_largest_step_counts_a_blinking_id():
    d = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    on = Lights(np.array([0, 1]), d, np.ones((2, 3)), np.ones(2))
    off = Lights(np.array([0]), d[:1], np.ones((1, 3)), np.ones(1))
    assert sm.largest_step([on, on, on])[0] == 0.0
    assert sm.largest_step([on, off, on])[0] == 180.0
    # A light fading out (to under a quarter of its peak) before it leaves is no step.
    faded = Lights(np.array([0, 1]), d, np.array([[1.0] * 3, [0.1] * 3]), np.ones(2))
    assert sm.largest_step([on, faded, off])[0] == 0.0


FAST_PAN = pytest.mark.xfail(strict=True, reason="known limit: a pan of ≈3 px/frame reaches 2.3× the floor's "
                              "flicker (0.45 % vs 0.19 %, forest, bicubic): one damped Lloyd step per frame lags")


@pytest.mark.parametrize("kind,name,seed", [pytest.param("pan", "forest", 12, marks=FAST_PAN),
                                            ("sunset", "courtyard", 5), ("pan", "city", 7),
                                            ("exposure", "sunset", 8), ("switch", "studio", 9)])
def test_quick_suite_case_meets_its_floor_bounds(kind, name, seed):
    r = run_case(kind, name, seed, frames=12, shadow_every=4, grid=12, oversample=2)
    print(describe(r))
    assert r["pass"]["flicker"], describe(r)
    assert r["pass"]["blinks"], describe(r)
    assert r["pass"]["motion"], describe(r)


def test_an_n_change_is_bounded_by_the_transport_it_needs():
    """Where N changes the lights must move power between cells: the suite's motion bound
    counts that transport (static answers at the old and new N, spread over the fade); the
    plain ratio to the map's own turn and median cut's are reported beside it."""
    r = run_case("n_change", "forest", 4, frames=12, shadow_every=4, grid=12, oversample=2)
    print(describe(r), r["plain_motion_ratio"], r["median_cut_motion_ratio"], r["change_transport_deg"])
    assert r["change_transport_deg"] > 0
    assert r["motion_ratio"] < r["plain_motion_ratio"]
    assert r["pass"]["motion"], describe(r)
    assert r["median_cut_motion_ratio"] > r["plain_motion_ratio"]


def test_rig_verb_writes_delay_compensated_frames(tmp_path):
    import OpenEXR

    from vem_lights.cli import main

    seq = random_sequence("pan", "forest", 3, frames=8)
    for t, f in enumerate(seq.frames):
        OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                     {"RGB": np.ascontiguousarray(f)}).write(str(tmp_path / f"f.{t:04d}.exr"))
    out = tmp_path / "rig.json"
    assert main(["rig", str(tmp_path / "f.####.exr"), "--lights", "32", "--json", str(out), "--fir", "paper"]) == 0
    doc = json.loads(out.read_text())
    assert len(doc["frames"]) == 8 and doc["delay_frames"] == 0 and doc["source"]["compensated_delay_frames"] == 4
    # Frame k holds what the pipeline's step k + delay describes (capture frame k), the tail
    # flushed with the last map; the same pipeline the shared defaults build.
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import configured
    from vem_lights.core.rig.format import read_rig

    p = make_temporal(configured(light_count=32, fir_preset="paper"))
    steps = [p.step(f) for f in seq.frames] + [p.step(seq.frames[-1]) for _ in range(4)]
    _, frames = read_rig(str(out))
    assert [i for i, _, _ in frames] == list(range(8))
    for k, (_, _, lights) in enumerate(frames):
        want = steps[k + 4]
        np.testing.assert_array_equal(lights.ids, want.ids)
        np.testing.assert_allclose(lights.directions, want.directions, atol=1e-6)
        np.testing.assert_allclose(lights.rgb, want.rgb, rtol=1e-5, atol=1e-9)
    # An image list (a .txt of paths relative to it) gives the same rig.
    (tmp_path / "list.txt").write_text("".join(f"f.{t:04d}.exr\n" for t in range(8)))
    out2 = tmp_path / "rig2.json"
    assert main(["rig", str(tmp_path / "list.txt"), "--lights", "32", "--json", str(out2), "--fir", "paper"]) == 0
    _, frames2 = read_rig(str(out2))
    for (_, _, a), (_, _, b) in zip(frames, frames2):
        np.testing.assert_array_equal(a.ids, b.ids)
        np.testing.assert_array_equal(a.rgb, b.rgb)
    assert main(["rig", str(tmp_path / "none.####.exr"), "--json", str(out)]) == 1
