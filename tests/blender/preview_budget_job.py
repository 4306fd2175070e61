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
from vem_lights.blender.preview import extract  # noqa: E402
from vem_lights.blender.preview.gpu_renderer import PreviewRenderer  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.preview.frame_budget import stats_for, stats_key  # noqa: E402
from vem_lights.core.preview.light_sets import LUM  # noqa: E402


FACTOR = 2.0    # the budget: 1/FACTOR of the full-count frame time
RES = 64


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
    for factor, frames in ((FACTOR, 16),):
        p.target_fps = factor / r["t_full"]          # 1/FACTOR of the full-count frame time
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
    # An artificially slow stretch: the GPU wait of frames 6–11 takes 6 full frames longer. The
    # target is met by every light otherwise, so N falls there and comes back after.
    p.target_fps = 1.0 / (3.0 * r["t_full"])
    orig = PreviewRenderer.finish
    slow = [0.0]

    def finish(self, tex):
        orig(self, tex)
        time.sleep(slow[0])

    PreviewRenderer.finish = finish
    lum, drawn, secs = [], [], []
    for i in range(40):
        slow[0] = 6.0 * r["t_full"] if 6 <= i < 12 else 0.0
        img = render(sc, out, f"slow{i}")
        lum.append(float((img @ LUM).mean()))
        f = st.frames[-1]
        drawn.append(f.lights_drawn)
        secs.append(f.seconds)
    PreviewRenderer.finish = orig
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
