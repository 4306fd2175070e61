"""Subprocess job of test_preview_budget: the VEM Preview engine (F12 path, llvmpipe) rendering one
small scene repeatedly, with the frame budget off, on with a target it always meets, and on with
targets the full light count cannot meet; dumps per-frame stats and images to OUT.npz.
Usage: python preview_budget_job.py OUT.npz [RES]"""
import os
import sys

import time

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from preview_gpu_job import build_scene  # noqa: E402

import vem_lights  # noqa: E402
from vem_lights.blender.preview import engine, extract  # noqa: E402
from vem_lights.blender.preview.gpu_renderer import PreviewRenderer  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.preview.frame_budget import stats_for, stats_key  # noqa: E402
from vem_lights.core.preview.light_sets import LUM  # noqa: E402


FACTOR = 2.0    # the budget: 1/FACTOR of the full-count frame time
RES = 64
COST_A, COST_B = 0.004, 0.0005     # virtual frame cost, s: fixed + per light drawn


class VirtualClock:
    """Stands in for the time module in engine.py: perf_counter() reads a clock that only the
    costed illumination pass moves."""

    def __init__(self):
        self.now = 0.0

    def perf_counter(self):
        return self.now


def render(sc, out, name):
    sc.render.filepath = f"{out}_{name}.exr"
    bpy.ops.render.render(write_still=True)
    return read_image(sc.render.filepath)[::-1]


def main(out, res):
    sc, _ = build_scene()
    sc.render.resolution_x = sc.render.resolution_y = res
    p = sc.vem_preview
    p.shadow_count, p.shadow_resolution = 16, 64
    st = stats_for(stats_key(sc.name, "render"))
    r = {}
    r["img_off"] = render(sc, out, "off")
    for _ in range(3):
        render(sc, out, "off")
    full = [f.seconds for f in list(st.frames)[-3:]]
    r["t_full"] = min(full)          # the least loaded of three: this machine is shared
    r["off_drawn"] = [f.lights_drawn for f in st.frames]
    r["off_total"] = [f.lights_total for f in st.frames]
    r["off_scale"] = [f.scale for f in st.frames]
    p.frame_budget, p.target_fps = True, 0.01      # 100 s per frame: always met
    for _ in range(3):
        r["img_loose"] = render(sc, out, "loose")
    r["loose_drawn"] = [f.lights_drawn for f in list(st.frames)[-3:]]
    # The cut against a cost that load on this shared machine cannot change: the engine's clock
    # (engine.time) is a virtual one that each illumination pass advances by a fixed cost of
    # the lights drawn, COST_A + COST_B·n s; the real passes still run and draw the frames.
    clock = VirtualClock()
    orig_pass = PreviewRenderer.illumination_pass

    def costed_pass(self, scene, sets, *a, **kw):
        clock.now += COST_A + COST_B * len(sets.l_dirs)
        return orig_pass(self, scene, sets, *a, **kw)

    PreviewRenderer.illumination_pass = costed_pass
    engine.time = clock
    total = len(extract.sun_lights(bpy.context.evaluated_depsgraph_get(), "ALL"))
    r["t_full_virtual"] = COST_A + COST_B * total
    for factor, frames in ((FACTOR, 16),):
        p.target_fps = factor / r["t_full_virtual"]    # 1/FACTOR of the full-count frame cost
        for i in range(frames):
            img = render(sc, out, f"budget{i}")
        fr = list(st.frames)[-frames:]
        r["budget_s"] = 1.0 / p.target_fps
        r["seconds"] = [f.seconds for f in fr]
        r["drawn"] = [f.lights_drawn for f in fr]
        r["total"] = [f.lights_total for f in fr]
        r["shadows"] = [f.shadow_maps for f in fr]
        r["power_drawn"] = [f.power_drawn for f in fr]
        r["power_total"] = [f.power_total for f in fr]
        r["img_budget"] = img
    PreviewRenderer.illumination_pass = orig_pass
    engine.time = time
    # An artificially slow stretch, on the virtual clock: frames 6–11 cost 6 full frames more
    # (an injected stall). The target, 3 full frames, is met by every light otherwise, so N
    # falls there and comes back after; the real passes draw every frame.
    engine.time = clock
    slow = [0.0]

    def slow_pass(self, scene, sets, *a, **kw):
        clock.now += COST_A + COST_B * len(sets.l_dirs) + slow[0]
        return orig_pass(self, scene, sets, *a, **kw)

    PreviewRenderer.illumination_pass = slow_pass
    p.target_fps = 1.0 / (3.0 * r["t_full_virtual"])
    lum, drawn, secs = [], [], []
    for i in range(40):
        slow[0] = 6.0 * r["t_full_virtual"] if 6 <= i < 12 else 0.0
        img = render(sc, out, f"slow{i}")
        lum.append(float((img @ LUM).mean()))
        f = st.frames[-1]
        drawn.append(f.lights_drawn)
        secs.append(f.seconds)
    PreviewRenderer.illumination_pass = orig_pass
    engine.time = time
    r["slow_lum"], r["slow_drawn"], r["slow_seconds"] = lum, drawn, secs
    r["slow_budget_s"] = 1.0 / p.target_fps
    p.frame_budget = False
    r["img_off_again"] = render(sc, out, "off2")
    dg = bpy.context.evaluated_depsgraph_get()
    ps = extract.preview_scene(dg, extract.camera_from_object(dg, sc.camera, res, res), res, res)
    for k in ps.__dataclass_fields__:
        r["scene_" + k] = np.asarray(getattr(ps, k))
    lm = extract.sun_lights(dg, "ALL")
    r["ids"], r["dirs"], r["rgb"] = lm.ids, lm.directions, lm.rgb
    r["angle"], r["casts"] = lm.angle, lm.casts
    np.savez(out, **{k: np.asarray(v) for k, v in r.items()})
    vem_lights.unregister()
    print("JOB OK")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else RES)
