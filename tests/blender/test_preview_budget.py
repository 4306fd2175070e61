"""The preview's frame budget. light_count.FrameBudget on synthetic cost models (linear,
noisy, a cost step, a stalled frame); the prefix cut keeps total power; the TemporalSampler's N
follows the preview's limit together with the sampling-time budget; and the real engine on
llvmpipe (tests/blender/preview_budget_job.py, a bpy subprocess) cuts its lights to meet a target the
full count cannot, with nothing changed when the budget is off."""
import os

import numpy as np
import pytest

from conftest import ROOT, run_py
from test_preview_gpu import _check_bound
from vem_lights.core import envmap, paths
from vem_lights.core.acquisition.open_source import read_image
from vem_eval.preview_oracle import render as rr
from vem_lights.core.preview.frame_budget import (SOURCE_ID_FIRST, PreviewFrameStats, draw_prefix,
                                                  prefix_cells, prefix_index)
from vem_lights.core.preview.light_sets import LUM, build_light_sets, cell_sun
from vem_lights.core.preview.scene import PreviewScene
from vem_lights.core.preview.settings import PreviewSettings
from vem_lights.core.temporal.light_count import HYSTERESIS, FrameBudget, TimeBudget
from vem_lights.core.temporal.temporal_sampler import TemporalSampler


def cost(n, a=0.010, b=0.001, c=0.0005, cap=16):
    """Synthetic frame time: fixed part, per light, per shadow map (k = min(n, cap))."""
    return a + b * n + c * min(n, cap)


def largest(budget, f=cost, hi=256):
    return max(n for n in range(1, hi + 1) if f(n) <= budget)


def run(fb, frames, n=256, f=cost, noise=0.0, seed=0, n_max=256):
    rng = np.random.default_rng(seed)
    ns = []
    for t in range(frames):
        ns.append(n)
        n = fb.next_n(n, f(n, t) * (1 + noise * rng.normal()), n_max=n_max)
    return ns


def test_converges_on_a_linear_cost_into_the_hysteresis_band():
    budget = 0.08
    fb = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    ns = run(fb, 30, f=lambda n, t: cost(n))
    settled = ns[5:]
    assert len(set(settled)) == 1, ns                      # holds: no oscillation
    n = settled[0]
    assert cost(n) <= budget                               # within the budget
    assert cost(n) >= budget / HYSTERESIS - 0.002          # and uses it (band edge, one light)
    assert n >= largest(budget / HYSTERESIS) - 1
    # The fitted model is the true one (it saw two counts).
    np.testing.assert_allclose(fb.predict(100), cost(100), rtol=1e-3)


def test_grows_from_few_lights_by_max_step():
    budget = 0.08
    fb = FrameBudget(budget, n_min=4, n_max=256, max_step=8, shadow_cap=16)
    ns = run(fb, 40, n=4, f=lambda n, t: cost(n))
    assert all(b - a <= 8 for a, b in zip(ns, ns[1:]))
    assert budget / HYSTERESIS - 0.002 <= cost(ns[-1]) <= budget
    assert len(set(ns[-10:])) == 1


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_noisy_cost_never_exceeds_the_budget_and_holds_steady(seed):
    budget = 0.08
    fb = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    ns = run(fb, 80, f=lambda n, t: cost(n), noise=0.05, seed=seed)
    after = ns[10:]
    assert max(cost(n) for n in after) <= budget, ns
    # No oscillation: after a noisy frame's correction (a cut into the band) it only creeps up
    # as its fit sharpens, at most one reversal of direction, and the last 30 frames hold.
    steps = [np.sign(b - a) for a, b in zip(after, after[1:]) if b != a]
    assert sum(x != y for x, y in zip(steps, steps[1:])) <= 1, ns
    assert len(set(ns[-30:])) <= 2, ns


def test_reacts_to_a_cost_step_within_a_few_frames():
    budget = 0.08
    fb = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    heavy = lambda n, t: cost(n) * (2.0 if t >= 30 else 1.0)
    ns = run(fb, 60, f=heavy)
    assert cost(ns[29]) <= budget < 2 * cost(ns[29])      # the step breaks the budget
    assert all(2 * cost(n) <= budget for n in ns[33:]), ns[28:40]   # fixed ≤ 3 frames later
    assert len(set(ns[40:])) == 1
    assert 2 * cost(ns[-1]) >= budget / HYSTERESIS - 0.004
    # And back: when the cost falls again the count grows back.
    fb2 = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    ns2 = run(fb2, 60, f=lambda n, t: cost(n) * (2.0 if t < 20 else 1.0))
    assert cost(ns2[-1]) >= budget / HYSTERESIS - 0.002 and cost(ns2[-1]) <= budget


def test_one_stalled_frame_does_not_cut_the_lights():
    budget = 0.08
    fb = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    stall = lambda n, t: cost(n) * (6.0 if t == 20 else 1.0)
    ns = run(fb, 30, f=stall)
    assert ns[21] == ns[20] == ns[19] and len(set(ns[10:])) == 1, ns
    # Two in a row are a real change: it shrinks.
    fb = FrameBudget(budget, n_min=4, n_max=256, shadow_cap=16)
    ns = run(fb, 30, f=lambda n, t: cost(n) * (2.5 if t >= 20 else 1.0))
    assert ns[-1] < ns[19] and all(2.5 * cost(n) <= budget for n in ns[24:]), ns


def test_one_count_gives_the_proportional_model_and_time_budget_is_unchanged():
    fb = FrameBudget(0.05, n_min=4, n_max=256, shadow_cap=0)
    fb.observe(100, 0, 0.1)
    np.testing.assert_allclose(fb.coef, [0.0, 1e-3, 0.0], atol=1e-9)
    # TimeBudget (now stepping through budget_step) keeps its rule: shrink by max_step, grow past 25 %.
    tb = TimeBudget(0.010, n_min=4, n_max=500, max_step=8, smoothing=1.0)
    assert tb.next_n(100, 0.020) == 92          # over budget: −max_step
    assert tb.next_n(40, 0.002) == 48           # well under: +max_step
    assert tb.next_n(180, 0.010 * 180 / 200) == 180   # inside the band: hold


def test_draw_prefix_keeps_the_first_moment_and_compact_sources():
    rng = np.random.default_rng(3)
    ids = np.r_[rng.permutation(40), SOURCE_ID_FIRST + 15, SOURCE_ID_FIRST + 14]
    d = rng.normal(size=(len(ids), 3))
    rgb = rng.uniform(0.1, 2.0, size=(len(ids), 3))
    rgb[-2:] *= 50                                    # a sun split over two source lights
    k_ids, k_dirs, k_rgb, scale = draw_prefix(ids, d, rgb, 10)
    assert len(k_ids) == 10
    assert set(k_ids[:2]) == {SOURCE_ID_FIRST + 14, SOURCE_ID_FIRST + 15}   # the sun is kept
    assert list(k_ids[2:]) == list(range(8))          # then the progressive prefix by id
    src = ids >= SOURCE_ID_FIRST
    np.testing.assert_allclose(k_rgb[:2], rgb[src][np.argsort(ids[src])])   # sources exact
    seq = np.argsort(np.where(src, 1 << 30, ids))[:8]
    assert scale == pytest.approx((rgb[~src] @ LUM).sum() / (rgb[seq] @ LUM).sum())
    # Each kept sequence light is the Sun of the sequence lights nearest to it (its Voronoi
    # cell): the cell's luminous first moment Σ lum_i d_i, its direction and length.
    dn = d / np.linalg.norm(d, axis=1, keepdims=True)
    cell = np.argmax(dn[~src] @ dn[seq].T, axis=1)
    lum = rgb[~src] @ LUM
    mom = np.array([(lum[cell == j, None] * dn[~src][cell == j]).sum(0) for j in range(8)])
    np.testing.assert_allclose(k_dirs[2:], mom / np.linalg.norm(mom, axis=1, keepdims=True), atol=1e-12)
    np.testing.assert_allclose(k_rgb[2:] @ LUM, np.linalg.norm(mom, axis=1), rtol=1e-12)
    # So the diffuse irradiance is kept for every normal that sees the whole rig.
    n = np.array([0.0, 0.0, 1.0])
    up = dn[:, 2] > 0
    if up.all():
        np.testing.assert_allclose((k_rgb @ LUM) @ (k_dirs @ n), (rgb @ LUM) @ (dn @ n), rtol=1e-12)
    # Without directions: the uniform rescale.
    _, u_rgb, _ = prefix_index(ids, rgb, 10)
    np.testing.assert_allclose(u_rgb[2:], rgb[seq] * scale)
    np.testing.assert_allclose(u_rgb[:2], rgb[src][np.argsort(ids[src])])
    # Nothing to cut: the very same arrays.
    a = draw_prefix(ids, d, rgb, None)
    b = draw_prefix(ids, d, rgb, len(ids))
    assert a[0] is ids and b[2] is rgb and a[3] == b[3] == 1.0


def test_cell_sun_keeps_irradiance_and_covers_the_cell(seed=11):
    """A cell's Sun gives every normal that sees the whole cell its summed irradiance; a cell
    of one light is that light; a cone of half-angle a filled uniformly gets radius ≈ a."""
    rng = np.random.default_rng(seed)
    for trial in range(20):
        a = rng.uniform(0.05, 0.6)
        centre = rng.normal(size=3)
        centre /= np.linalg.norm(centre)
        t = np.cross(centre, [0.3, 0.5, 0.8])
        t /= np.linalg.norm(t)
        b = np.cross(centre, t)
        m = 4000
        ct = 1 - rng.uniform(size=m) * (1 - np.cos(a))
        ph = rng.uniform(0, 2 * np.pi, m)
        st = np.sqrt(1 - ct * ct)
        d = ct[:, None] * centre + st[:, None] * (np.cos(ph)[:, None] * t + np.sin(ph)[:, None] * b)
        rgb = rng.uniform(0.5, 1.5, size=(m, 1)) * np.ones(3)
        sd, sc, sh = cell_sun(d, rgb, np.zeros(m), centre[None])
        for _ in range(5):                   # normals that see the whole cell
            nrm = centre + 0.4 * rng.normal(size=3)
            nrm /= np.linalg.norm(nrm)
            if (d @ nrm).min() <= 0:
                continue
            np.testing.assert_allclose((sc @ LUM) * (sd @ nrm), (rgb @ LUM) @ (d @ nrm), rtol=1e-9,
                                       err_msg=f"seed {seed} trial {trial}")
        assert sh[0] == pytest.approx(a, rel=0.08), (seed, trial, a, sh)
    one_d, one_c, one_h = cell_sun(d[:3], rgb[:3], np.array([0.1, 0.2, 0.3]), d[:3])
    np.testing.assert_allclose(one_d, d[:3], atol=1e-12)
    np.testing.assert_allclose(one_c, rgb[:3], rtol=1e-12)
    np.testing.assert_allclose(one_h, [0.1, 0.2, 0.3], atol=1e-6)


def test_frame_stats_limit_follows_the_budget():
    st = PreviewFrameStats()
    st.configure(0.0, 16)
    st.record(0.2, 144, 144, 16, 1.0, 1.0, 1.0)
    assert st.limit is None and st.budget is None          # off: every light
    st.configure(1 / 0.08, 16)                             # 12.5 fps
    n = 144
    for _ in range(10):
        st.record(cost(n), n, 144, min(n, 16), 1.0, 1.0, 1.0)
        n = min(st.limit, 144)
    assert cost(n) <= 0.08 and n < 144
    assert st.mean_ms(1) == pytest.approx(cost(n) * 1e3)
    # A cheap scene: the limit stays one step above the lights there are.
    st2 = PreviewFrameStats()
    st2.configure(10.0, 16)
    st2.record(0.001, 20, 20, 16, 1.0, 1.0, 1.0)
    assert st2.limit == 20 + st2.budget.max_step


class _Limit:
    def __init__(self, limit):
        self.limit = limit


@pytest.fixture(scope="module")
def sunset():
    a = read_image(paths.bundled_hdri("sunset"))
    a[~np.isfinite(a) | (a < 0)] = 0
    return envmap.box_downsample(a, 8)   # 128×64


def test_pipeline_n_follows_the_preview_limit(sunset):
    lim = _Limit(None)
    tp = TemporalSampler.from_options(32, filter=None, sanitize=True, preview_budget=lim)
    assert tp.step(sunset).meta["n_next"] == 32             # no limit yet
    lim.limit = 12
    assert tp.step(sunset).meta["n_next"] == 12
    out = tp.step(sunset)
    assert out.meta["n"] == 12
    # the change of N cross-fades the old set into the new one (the preview draws its own prefix
    # meanwhile); once the fade is over only the 12 remain
    for _ in range(tp.tracker.fade_frames + 1):
        out = tp.step(sunset)
    assert out.meta["n"] == 12 and len(out) == 12
    lim.limit = None                                        # the preview allows all again
    assert tp.step(sunset).meta["n_next"] == 32
    # With the sampling-time budget both hold: an impossible time budget shrinks N below the limit.
    lim.limit = 24
    tp = TemporalSampler.from_options(32, filter=None, sanitize=True, preview_budget=lim, time_budget_s=1e-6,
                          n_range=(4, 32))
    ns = [tp.step(sunset).meta["n_next"] for _ in range(4)]
    assert ns[0] <= 24 and ns == sorted(ns, reverse=True) and ns[-1] < 24
    # A loose time budget: the preview's limit holds.
    tp = TemporalSampler.from_options(32, filter=None, sanitize=True, preview_budget=lim, time_budget_s=10.0,
                          n_range=(4, 32))
    assert all(tp.step(sunset).meta["n_next"] <= 24 for _ in range(3))


def test_make_temporal_links_the_preview_budget():
    from vem_lights.core.pipeline.build import make_temporal
    from vem_lights.core.pipeline.settings import Settings

    lim = _Limit(8)
    tp = make_temporal(Settings(light_count_mode="FIXED"), preview_budget=lim)
    assert tp.preview_budget is lim
    assert make_temporal(Settings(light_count_mode="FIXED")).preview_budget is None


# --- the engine on llvmpipe -------------------------------------------------------------------

@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("budget") / "job.npz")
    r = run_py([os.path.join(ROOT, "tests", "blender", "preview_budget_job.py"), out], timeout=900)
    assert r.returncode == 0 and "JOB OK" in r.stdout, r.stdout[-3000:] + r.stderr[-3000:]
    return dict(np.load(out))


def test_engine_cuts_lights_to_hold_the_target_fps(job):
    """Target = half the full-count frame cost, the engine timed by a virtual clock that each
    illumination pass advances by a fixed cost of the lights it draws (preview_budget_job: no
    wall time, so load cannot fail it, and without the cut the full count takes 2 × budget).
    The cost is linear, so the controller must settle into its band: the last 5 frames within
    the budget, above budget/1.25 less one step's cost. The drawn Suns keep the rig's first
    moment (light_sets.cell_sun): their power is at most the rig's, and not far under it."""
    total = int(job["total"][0])
    drawn, sec, budget = job["drawn"], job["seconds"], float(job["budget_s"])
    print("\nN per frame:", list(drawn), "budget", budget)
    assert drawn[0] == total and drawn[-1] < 0.6 * total, drawn
    np.testing.assert_allclose(sec, 0.004 + 0.0005 * np.asarray(drawn), rtol=1e-9)   # the clock
    assert np.all(sec[-5:] <= budget), (sec, budget)
    assert np.all(sec[-5:] >= budget / 1.25 - 8 * 0.0005), (sec, budget)
    assert np.all(job["shadows"] <= np.minimum(drawn, 16))
    pd, pt = np.asarray(job["power_drawn"]), np.asarray(job["power_total"])
    assert np.all(pd <= pt * (1 + 1e-9)) and np.all(pd >= 0.8 * pt), (pd, pt)


def test_engine_draws_the_rescaled_prefix(job):
    """The budgeted frame is the numpy reference of prefix_index's lights (test_preview_gpu bound)."""
    f = {k: job["scene_" + k] for k in PreviewScene.__dataclass_fields__}
    for k in ("ortho", "width", "height"):
        f[k] = f[k].item()
    s = PreviewScene(**f)
    cfg = PreviewSettings(shadow_count=16, shadow_resolution=64)
    keep, k_dirs, k_rgb, k_angle, _ = prefix_cells(job["ids"], job["dirs"], job["rgb"], int(job["drawn"][-1]),
                                                   job["angle"])
    # The engine splits wide lamps within the limit too (light_sets.lights_drawn counts the parts).
    ref = rr.render_reference(s, build_light_sets(job["ids"][keep], k_dirs, k_rgb, cfg.high_count,
                                                  cfg.shadow_count, k_angle, job["casts"][keep],
                                                  slots=int(job["drawn"][-1])), cfg)
    _check_bound(job["img_budget"], ref)


def test_engine_without_a_binding_budget_changes_nothing(job):
    total = int(job["off_total"][0])
    assert list(job["off_drawn"]) == [total] * len(job["off_drawn"])
    assert np.all(job["off_scale"] == 1.0)
    assert list(job["loose_drawn"]) == [total] * 3
    np.testing.assert_array_equal(job["img_loose"], job["img_off"])
    np.testing.assert_array_equal(job["img_off_again"], job["img_off"])


def test_an_artificially_slow_stretch_cuts_n_and_it_comes_back_without_popping(job):
    """Budget = 3 full-count frames of the virtual clock (preview_budget_job): met by every
    light. Frames 6–11 cost 6 full frames more (an injected stall): the frame time drives N down there,
    and back up after, growing by at most the controller's step a frame; each kept light is its
    Voronoi cell's Sun (light_sets.cell_sun: the cell's irradiance), so from the fewest lights
    on, the image's brightness stays within 3 % of the full count's every frame (no popping;
    measured 0.8 % worst at 7 lights)."""
    total = int(job["total"][0])
    drawn, lum = [int(x) for x in job["slow_drawn"]], np.asarray(job["slow_lum"])
    print("\nN per frame:", drawn)
    assert drawn[:6] == [total] * 6, drawn
    assert min(drawn[6:14]) < 0.6 * total, drawn
    assert max(drawn[25:]) == total, drawn
    low = int(np.argmin(drawn))
    step = FrameBudget(1.0).max_step
    assert all(b - a <= step for a, b in zip(drawn[low:], drawn[low + 1:])), drawn
    # The cut itself is one late frame's correction; on the way back every step is small.
    ref = lum[0]
    back = lum[low:] / ref
    print("brightness / full, from the fewest lights on:", np.round(back, 4))
    print("largest change a frame on the way back:", float(np.abs(np.diff(back)).max()))
    assert np.all(np.abs(back - 1) <= 0.03), back
