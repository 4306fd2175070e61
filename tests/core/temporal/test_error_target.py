"""The error-targeted light count: its per-frame estimate against the exact disk metric, what
the count settles on for a sunny and an overcast sky, and the reflections option's ray
visibility in Blender. The figures against the oracle N on the eight HDRIs and on sequences are
benchmarks/bench_error_target.py's (docs/benchmarks/error_target.md)."""
import numpy as np
import pytest

from blender_helpers import run_blender
from vem_eval.metrics import shadow_disk
from vem_eval.sequences.map_ops import add_disc
from vem_lights.core.envmap import box_downsample, pixel_solid_angles
from vem_lights.core import paths
from vem_lights.core.acquisition.open_source import read_image
from vem_lights.core.lights import Lights
from vem_lights.core.temporal.light_count import AutoLightCount
from vem_lights.core.temporal.render_error import RenderErrorEstimate
from vem_lights.core.temporal.temporal_sampler import TemporalSampler


def _settled(m, n):
    tp = TemporalSampler.from_options(n)
    for _ in range(7):
        out = tp.step(m)
    return out


@pytest.mark.parametrize("name,seed", [("courtyard", 0), ("interior", 1), ("sunset", 2)])
def test_estimate_tracks_the_exact_disk_metric(name, seed):
    """On a bundled map, seeded random counts: the cheap estimate of the raw lights' rendered
    error is within [0.8, 2] × the exact metric's (measured 0.9–1.8: it errs high, so a count
    that meets the target by the estimate meets it by the truth)."""
    m = box_downsample(read_image(paths.bundled_hdri(name)), 4).astype(np.float32)
    m[~np.isfinite(m) | (m < 0)] = 0.0
    exact = shadow_disk.shadow_exact_fine(m)
    est = RenderErrorEstimate()
    for n in np.random.default_rng(seed).integers(12, 160, 2):
        raw = _settled(m, int(n)).meta["raw"]
        e, t = est.estimate(m, raw), shadow_disk.shadow_disk_error(raw, exact=exact)
        print(f"{name} N={n}: estimate {100 * e:.3f} %, exact {100 * t:.3f} %")
        assert 0.8 * t <= e <= 2.0 * t, f"seed {seed}, {name}, N={n}: estimate {e}, exact {t}"


def test_sunny_sky_gets_a_sharp_sun_and_fewer_lights_than_overcast():
    h, w = 64, 128
    u = np.linspace(0, 1, h)[:, None, None]
    sky = np.broadcast_to((1.0 + 0.5 * np.cos(np.pi * u)).astype(np.float32), (h, w, 3)).copy()
    power = float((sky[..., 1] * pixel_solid_angles("latlong", w, h)[:, None]).sum())
    sunny = add_disc(sky, (0.5, 0.2, 0.6), 1.0, [9 * power] * 3)
    out = {}
    for label, m in (("overcast", sky), ("sunny", sunny)):
        p = TemporalSampler.from_options("auto")
        trace = []
        for _ in range(60):
            o = p.step(m)
            trace.append(o.meta["n"])
        out[label] = o
        raw = o.meta["raw"]
        print(f"{label}: N = {o.meta['n']}, estimated error {100 * raw.meta['render_error']:.2f} %, "
              f"sources {raw.meta['sources']}, counts {trace[::3]}")
        assert o.meta["n_next"] == o.meta["n"], label                   # settled
        assert raw.meta["render_error"] <= p.count.target, label
    sun = out["sunny"].meta["raw"]
    assert sun.meta["sources"] >= 1 and np.degrees(sun.angle[-1]) < 3.0      # the sun: sharp
    assert out["sunny"].meta["n"] <= out["overcast"].meta["n"] / 4


def test_reflections_option_sets_ray_visibility():
    res = run_blender("""
    from vem_lights.blender import lamp_pool, world_reflections
    from vem_lights.core.lights import Lights
    import numpy as np
    sc = bpy.context.scene
    world_reflections.set_world_image(sc, bpy.data.images.new("env", 8, 4, float_buffer=True))
    lamp_pool.apply_lights(sc, Lights(np.arange(2), np.eye(3)[1:], np.ones((2, 3)), np.full(2, 0.01)))
    sc.vem_lights.world_reflections = True
    on = [sc.world.cycles_visibility.diffuse, sc.world.cycles_visibility.glossy,
          [(o.visible_glossy, o.visible_diffuse, o.data.specular_factor) for o in lamp_pool.lamps(sc).values()]]
    lamp_pool.apply_lights(sc, Lights(np.arange(3), np.eye(3), np.ones((3, 3)), np.full(3, 0.01)))
    new = lamp_pool.lamps(sc)[2].visible_glossy
    sc.vem_lights.world_reflections = False
    off = [sc.world.cycles_visibility.diffuse,
           [(o.visible_glossy, o.data.specular_factor) for o in lamp_pool.lamps(sc).values()]]
    done({"on": on, "new": new, "off": off,
          "chosen": sc.vem_lights.chosen_lights, "err": sc.vem_lights.estimated_error_pct})
    """)
    assert res["on"][0] is False and res["on"][1] is True
    # EEVEE's specular stays: its world gives no glossy light with the option (eevee_gate)
    assert all(v == [False, True, 1.0] for v in res["on"][2])
    assert res["new"] is False                       # a lamp added while on gets the option too
    assert res["off"][0] is True and all(v == [True, 1.0] for v in res["off"][1])
    assert res["chosen"] == 3 and res["err"] == -1.0  # no estimate without the error target


def test_panel_shows_the_chosen_count_and_its_estimated_error():
    """The Lights panel's count line after frames of the error-targeted pipeline: the count it
    drew (not the lamps of a change still fading out) and the estimate it steered by."""
    res = run_blender("""
    from vem_lights.blender import lamp_pool, panel
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    import numpy as np
    sc = bpy.context.scene
    h, w = 32, 64
    v = np.linspace(0, 1, h)[:, None, None]
    sky = np.broadcast_to((1.0 + 0.5 * np.cos(np.pi * v)).astype(np.float32), (h, w, 3)).copy()
    tp = TemporalSampler.from_options("auto")
    rows = []
    for t in range(14):
        out = tp.step(sky)
        lamp_pool.apply_lights(sc, out)
        rows.append([int(out.meta["n"]), len(out), float(out.meta["raw"].meta["render_error"]),
                     sc.vem_lights.chosen_lights, panel.count_label(sc.vem_lights)])
    done(rows)
    """)
    assert any(r[1] != r[0] for r in res)            # a change's fade was drawn too
    for n, drawn, err, chosen, label in res:
        print(n, drawn, label)
        assert chosen == n
        assert label == f"Chosen N {n}, estimated error {100 * err:.2f} %"


def _lights(e, fading_cells=0):
    return Lights(np.arange(2), np.eye(3)[:2], np.ones((2, 3)), np.ones(2),
                  meta={"render_error": e, "fading_cells": fading_cells})


def test_count_holds_through_its_own_fade_unless_the_error_rises_past_it():
    """A change of N cross-fades the cells: the mixed set's error is at most the larger of the
    two counts', so within max(goal, the error when the change was decided) the count holds;
    a rise beyond that (the scene got worse: a sun reaching the horizon) is answered at once."""
    c = AutoLightCount(target=0.01, n_min=4, n_max=256, margin=1.0)
    n = c.next_n(8, _lights(0.02))                  # twice the target at 8: grow (at most doubles)
    assert n == 16
    assert c.next_n(n, _lights(0.018, 1)) == n       # fading, error within the decided 2 %: hold
    assert c.next_n(n, _lights(0.009, 1)) == n       # fading, under the target: hold, judge later
    grown = c.next_n(n, _lights(0.035, 1))           # fading, and over the decided 2 %: answer
    assert grown > n
    # a source fading in or out (no cell set fading) does not hold the count
    c = AutoLightCount(target=0.01, n_min=4, n_max=256, margin=1.0)
    lights = _lights(0.03)
    lights.meta["fading_sets"] = 1
    assert c.next_n(8, lights) > 8


def test_count_never_shrinks_below_the_sources_lights():
    """A lowered N takes lights from a source for good (its count is fixed while it lives), so
    the count keeps N − 1 at or above the sources' lights however low the error is."""
    c = AutoLightCount(target=0.01, n_min=4, n_max=256, margin=1.0)
    lights = Lights(np.arange(8), np.tile(np.eye(3)[2], (8, 1)), np.ones((8, 3)), np.ones(8),
                    meta={"render_error": 1e-4, "source_group": np.array([-1, -1, -1, -1, 0, 0, 0, 0])})
    assert c.next_n(64, lights) == 5                  # the prediction is far below 5: floor 4 + 1
    plain = AutoLightCount(target=0.01, n_min=4, n_max=256, margin=1.0)
    lights.meta["source_group"] = np.full(8, -1)
    assert plain.next_n(64, lights) == 4              # no source: down to n_min


def test_oracle_is_the_first_count_meeting_the_target_by_a_full_scan(monkeypatch):
    """The settled error is not monotonic in N (sources' lights are a share of N): the oracle
    scans up from n_min and takes the first count meeting the target, where a bisection that
    assumes a falling error reports a later one."""
    from vem_eval import error_target as et

    table = {n: (0.008 if n == 5 else 0.02 if n < 12 else 0.009 if n >= 20 else 0.012) for n in range(4, 65)}
    monkeypatch.setattr(et, "settled", lambda rgb, n, **kw: n)
    monkeypatch.setattr(et, "true_error", lambda n, exact: table[n])
    n, seen = et.oracle_n(None, 0.01, None, 4, 64)
    assert n == 5 and sorted(seen) == [4, 5]
    assert et.bisection_n({}, 0.01, 4, 64, lambda m: table[m]) == 20
