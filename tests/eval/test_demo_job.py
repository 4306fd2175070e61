"""The README main job (vem_eval/demo_job.py): its sequence's floor follows the map, its flicker
per step adds up to the sequence's irradiance flicker, its render measures are what they say,
and end to end (tiny renders) it writes the folder its summary names, with the defaults."""
import json
import os

import numpy as np
import pytest

from conftest import run_py


@pytest.fixture(scope="module")
def seq():
    from vem_eval.demo import sequence

    return sequence.make("courtyard", frames=12)


def test_floor_sun_is_where_the_map_has_it(seq):
    """The floor's sun light (id −1) points at the map's brightest pixel (its sun), turned by the
    pan, within a pixel, at the sun's irradiance at the steady level, in every frame where the
    sun is up; once it has set there is none."""
    from vem_eval.demo.sequence import floor_stream
    from vem_lights.core.envmap import direction_to_uv, pixel_solid_angles
    from vem_lights.core.lights import Lights

    def no_sky(m, n):   # a stand-in estimator: the floor's sky lights are not under test here
        return Lights(np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    floor = floor_stream(seq, no_sky, 64)
    h, w = seq.maps[0].shape[:2]
    om = pixel_solid_angles("latlong", w, h)[:, None]
    up = np.flatnonzero(seq.sun_irradiance > 0)
    assert len(up) >= 8
    for t in up:
        power = seq.maps[t].astype(np.float64).mean(axis=2) * om        # W/m² per pixel
        k = int(np.flatnonzero(floor[t].ids == -1)[0])
        u, f = direction_to_uv(floor[t].directions[k], "latlong")
        col, row = int(u * w) % w, min(int(f * h), h - 1)
        window = power[max(row - 1, 0):row + 2][:, [(col + j) % w for j in (-1, 0, 1)]]
        assert window.max() == power.max(), (t, (row, col), np.unravel_index(np.argmax(power), power.shape))
        assert floor[t].rgb[k, 0] == pytest.approx(seq.sun_irradiance[t] * np.mean(seq.gain))
    for t in np.flatnonzero(seq.sun_irradiance == 0):
        assert -1 not in floor[t].ids


def test_flicker_per_step_adds_up_to_the_irradiance_flicker(seq):
    """RMS over steps of excess_per_step is stability_metrics.irradiance_flicker, for random
    streams of seeded light sets and delays 0…3."""
    from vem_eval import stability_metrics as sm
    from vem_eval.demo import flicker
    from vem_eval.metrics.normals import fibonacci_sphere
    from vem_lights.core.lights import Lights

    nrm = fibonacci_sphere(64)
    exact = flicker.steady_exact(seq, nrm)
    for seed in range(4):
        rng = np.random.default_rng(seed)
        stream = []
        for _ in range(len(seq)):
            d = rng.normal(size=(16, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            stream.append(Lights(np.arange(16), d, rng.uniform(0, 2, (16, 3)), np.full(16, 1e-3)))
        frames, ex = flicker.excess_per_step(stream, exact, nrm, seed)
        assert len(frames) == len(seq) - seed - 1, seed
        assert np.sqrt(np.mean(ex ** 2)) == pytest.approx(sm.irradiance_flicker(stream, exact, nrm, seed), rel=1e-12)


def test_steady_truth_removes_the_capture_gain(seq):
    """The truth is the capture without its flicker gain: the steady frames' mean irradiance
    changes only with the sun, not with the gain."""
    from vem_eval.demo import flicker
    from vem_eval.metrics.normals import fibonacci_sphere

    nrm = fibonacci_sphere(64)
    ex = np.array([e.mean() for e in flicker.steady_exact(seq, nrm)])
    cap = np.array([e.mean() / s for e, s in zip(flicker.steady_exact(seq, nrm), seq.steady_scale())])
    assert np.std(np.diff(cap)) > 5 * np.std(np.diff(ex[:6]))   # the sun sets slowly; the gain jumps


def test_render_measures():
    """rel_rms of a 2 % brighter rig is 2 % over every region; the floor is world2 against world;
    background pixels (alpha 0) do not count."""
    from vem_eval.demo.compare import measures

    rng = np.random.default_rng(3)
    h, w = 20, 30
    world = np.concatenate([rng.uniform(0.5, 1.5, (h, w, 3)), np.ones((h, w, 1))], axis=2)
    world[:4, :, 3] = 0.0                       # sky: transparent
    world2 = world.copy()
    world2[..., :3] *= 1.0 + 0.01 * rng.choice([-1.0, 1.0], (h, w, 1))
    rig = world.copy()
    rig[..., :3] *= 1.02
    rig[:4, :, :3] = 100.0                      # background differences are ignored
    index = np.ones((h, w), int)
    index[10:, :15] = 2
    index[10:, 15:] = 3
    m = measures(rig, world, world2, index)
    assert set(m) == {"set", "floor plane (diffuse, shadows)", "diffuse sphere", "glossy metal sphere"}
    for v in m.values():
        assert v["rig_vs_world"] == pytest.approx(0.02, rel=1e-9)
        assert v["brightness_ratio"] == pytest.approx(1.02, rel=1e-9)
        assert v["floor"] == pytest.approx(0.01, rel=1e-9)
    assert m["set"]["pixels"] == (h - 4) * w


def test_main_job_end_to_end(tmp_path):
    """Tiny renders: the folder holds the .blend, the side by side with its measures, the
    flicker and light charts, the rig frames, and index.html / summary.md / summary.json naming
    them; the settings are DEFAULTS; the last line is the folder."""
    from dataclasses import replace

    from vem_lights.core.pipeline.settings import DEFAULTS

    out = str(tmp_path / "job")
    r = run_py(["-m", "vem_eval.demo_job", "--frames", "12", "--res", "48x27", "--samples", "2",
                "--render-frames", "2", "--strip-res", "32x18", "--strip-samples", "1", "--out", out])
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().splitlines()[-1] == f"output folder: {out}"
    names = set(os.listdir(out))
    s = json.load(open(os.path.join(out, "summary.json")))
    f = s["compare"]["map_frame"]
    for n in ("rig.blend", "compare.png", "flicker.png", "lights.png", "strip.png", "index.html", "summary.md",
              f"frame{f:03d}_world.png", f"frame{f:03d}_world_seed2.png", f"frame{f:03d}_rig.png"):
        assert n in names, n
    assert len([n for n in names if n.startswith("rig_frame")]) == 2
    for k in ("light_count_mode", "light_count", "estimator", "warp", "fir_preset", "sun_extraction"):
        assert s["settings"][k] == getattr(DEFAULTS, k), k
    assert s["delay_frames"] > 0 and s["filter"] == replace(DEFAULTS, source_fps=25.0).filter_name()
    m = s["compare"]["measures"]["set"]
    assert 0 < m["rig_vs_world"] < 1 and 0 < m["floor"] < 1 and m["pixels"] > 48 * 27 // 2
    assert {"glossy metal sphere", "diffuse sphere", "floor plane (diffuse, shadows)"} <= set(s["compare"]["measures"])
    for k in ("default", "paper", "floor"):
        assert s["flicker"][k]["flicker_pct"] > 0 and s["flicker"][k]["capture_flicker_pct"] > 0
    assert len(s["time_per_frame"]["default_cpu_ms"]) == 12 and len(s["lights"]["n_per_frame"]) == 12
    page = open(os.path.join(out, "index.html"), encoding="utf-8").read()
    md = open(os.path.join(out, "summary.md"), encoding="utf-8").read()
    for png in ("compare.png", "flicker.png", "lights.png", "strip.png"):
        assert f"src='{png}'" in page and f"({png})" in md, png
    for figure in ("chosen N", "time per frame", "rig against world", "Cycles noise floor", "irradiance flicker, paper"):
        assert figure in page and figure in md, figure


def test_demo_set_world_is_black():
    """The set lit by lamps alone: its world emits nothing (a Blender 5 node world's Background
    is 0.05 grey unless set), in an empty scene and over a scene that had a grey world."""
    code = ("import bpy\n"
            "from vem_lights.blender import demo_set\n"
            "for empty in (True, False):\n"
            "    bpy.ops.wm.read_factory_settings(use_empty=empty)\n"
            "    sc = bpy.context.scene\n"
            "    demo_set.build(sc)\n"
            "    w = sc.world\n"
            "    bg = [n for n in w.node_tree.nodes if n.type == 'BACKGROUND']\n"
            "    assert bg and all(n.inputs['Strength'].default_value == 0.0 or\n"
            "                      max(n.inputs['Color'].default_value[:3]) == 0.0 for n in bg), w.name\n"
            "    assert not any(n.inputs['Color'].links for n in bg)\n"
            "print('black')\n")
    r = run_py(["-c", code])
    assert r.returncode == 0 and "black" in r.stdout, r.stderr[-2000:]


def test_floor_against_the_capture_carries_the_gain(seq):
    """Against the captured map the floor's lights carry each frame's gain: scored as 'floor',
    the steady floor scores what the same lights times gain / steady level score as any stream,
    and far less than the steady lights do against the capture."""
    from vem_eval.demo import flicker
    from vem_eval.demo.sequence import floor_stream
    from vem_eval.metrics.normals import fibonacci_sphere
    from vem_lights.core.lights import Lights
    from vem_lights.core.sampling import sampler

    nrm = fibonacci_sphere(64)
    floor = floor_stream(seq, lambda m, n: sampler.sample_lights(m, n), 32)
    following = [Lights(l.ids, l.directions, l.rgb / s, l.solid_angle) for l, s in zip(floor, seq.steady_scale())]
    res = flicker.score({"floor": (floor, 0), "following": (following, 0), "steady": (floor, 0)}, seq, nrm)
    assert res["floor"]["capture_flicker_pct"] == pytest.approx(res["following"]["capture_flicker_pct"], rel=1e-12)
    assert res["floor"]["flicker_pct"] == pytest.approx(res["steady"]["flicker_pct"], rel=1e-12)
    assert res["steady"]["capture_flicker_pct"] > 3 * res["floor"]["capture_flicker_pct"]
