"""Preview frame time vs light count, shadow count, culling and glossy path, as ratios in one run.

Runs the VEM Preview GPU passes (Blender's gpu module, inside a RenderEngine's GPU context) on
the core test scene (glossy sphere on a ground square) lit by the bundled "sunrise" map.
A frame = shadow atlas + illumination pass + read-back (the read-back makes the time include
the GPU work). Median of REPEAT frames per configuration.
Last section: the frame budget holding 2x and 4x the full-count frame rate.
Usage (from the repository root): .venv/bin/python benchmarks/bench_preview.py [--res 128] [--shadow-res 128] [--repeat 3]
       [--budget-lights 288] [--budget-frames 30]
Works the same on a GPU machine (larger --res is then sensible).
"""
import argparse
import dataclasses
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from vem_lights.blender.preview.gpu_renderer import PreviewRenderer, read  # noqa: E402
from vem_lights.core import paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.preview import scene as sc  # noqa: E402
from vem_lights.core.preview.light_sets import Lamps, build_light_sets, build_tables  # noqa: E402
from vem_lights.core.preview.settings import PreviewSettings  # noqa: E402
from vem_lights.core.sampling.sampler import sample_lights  # noqa: E402

ARGS = None


def cpu_line():
    """CPU model and the SIMD sets llvmpipe can use (avx2, avx512f), from /proc/cpuinfo."""
    model, flags = "unknown", set()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name") and model == "unknown":
                    model = line.split(":", 1)[1].strip()
                elif line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return f"{model}; avx2 {'avx2' in flags}, avx512f {'avx512f' in flags}"


def frame_time(r, scene, lights, cfg, repeat):
    sets = build_light_sets(lights.ids, lights.directions, lights.rgb, cfg.high_count, cfg.shadow_count,
                            lights.angle, None, cfg.shadow_fallback)
    tables = build_tables(sets, cfg)
    times = []
    for _ in range(repeat + 1):
        t = time.perf_counter()
        read(r.illumination_pass(scene, sets, tables, cfg, scene.width, scene.height))
        times.append(time.perf_counter() - t)
    return statistics.median(times[1:])


def run():
    a = ARGS
    scene = sc.test_scene(a.res, a.res, roughness=0.3)
    lights = sample_lights(read_image(paths.bundled_hdri("sunrise")), 1024, sanitize=True)
    r = PreviewRenderer()
    r.set_scene(scene)
    base = PreviewSettings(shadow_resolution=a.shadow_res, shadow_count=0, high_count=72)
    rows = []

    def t(label, **kw):
        cfg = dataclasses.replace(base, **kw)
        ms = frame_time(r, scene, lights, cfg, a.repeat) * 1e3
        rows.append((label, ms))
        print(f"{label:48s} {ms:9.1f} ms", flush=True)
        return ms

    print(f"device: {__import__('gpu').platform.renderer_get()}  image {a.res}²  shadow tile {a.shadow_res}²")
    print(f"cpu: {cpu_line()}")
    print("-- light count |H| (no shadows, no glossy path)")
    ref = None
    for n in (18, 36, 72, 144, 288):
        ms = t(f"|H|={n}", high_count=n, use_glossy=False)
        ref = ref or ms
    print("-- shadow count K (|H| = 72, glossy on)")
    k0 = None
    for k in (0, 8, 16, 32, 72):
        ms = t(f"K={k}", shadow_count=k)
        k0 = k0 or ms
    print("-- soft shadows (PCSS from each lamp's angle) against PCF, |H| = 72, K = 72")
    hard = t("K=72 PCF (Soft Shadows off)", shadow_count=72, soft_shadows=False)
    soft = t("K=72 PCSS (Soft Shadows on)", shadow_count=72)
    print(f"   soft/hard {soft / hard:.2f}x")
    print("-- culling speedup (angular regions vs brute force)")
    for n, k in ((72, 0), (288, 0), (72, 16)):
        on = t(f"culling on  |H|={n} K={k} (Lambert path)", high_count=n, shadow_count=k, use_glossy=False)
        off = t(f"culling off |H|={n} K={k} (Lambert path)", high_count=n, shadow_count=k, use_glossy=False,
                use_culling=False)
        print(f"   speedup {off / on:.2f}x")
    print("-- glossy path cost (|H| = 72, L = 1024 lights)")
    no = t("glossy off", use_glossy=False)
    yes = t("glossy on (culled S_L)")
    brute = t("glossy on, no culling", use_culling=False)
    print(f"   glossy/lambert {yes / no:.2f}x, glossy culled speedup {brute / yes:.2f}x")
    frame_budget_section(r, scene, lights, a)


def frame_budget_section(r, scene, lights, a):
    """Frame Budget: the engine's own draw_hdr (timed: tables + shadow atlas +
    illumination + GPU finish) with the controller on, for targets of 2x and 4x the full-count
    frame rate; every light drawn is a bright (H) light, K = 32. Full count measured first
    (median of REPEAT frames, budget off), then FRAMES frames per target."""
    from vem_lights.blender.preview.engine import draw_hdr
    from vem_lights.core.preview.frame_budget import PreviewFrameStats

    n_all = a.budget_lights
    sub = Lamps.of(lights.ids[:n_all], lights.directions[:n_all], lights.rgb[:n_all], lights.angle[:n_all])
    cfg = PreviewSettings(shadow_resolution=a.shadow_res, high_count=n_all, shadow_count=32)
    st = PreviewFrameStats()
    for _ in range(a.repeat + 1):
        draw_hdr(r, scene, sub, cfg, st)
    full_ms = statistics.median([f.seconds for f in list(st.frames)[1:]]) * 1e3
    print(f"-- frame budget: {n_all} lights (|H| = {n_all}, K = 32), full count {full_ms:.1f} ms")
    print(f"   {'target':>10s} {'budget ms':>10s} {'N drawn':>8s} {'K':>4s} {'frame ms':>9s} "
          f"{'(p90)':>7s} {'ms/budget':>9s} {'frames to settle':>16s}")
    for factor in (2.0, 4.0):
        cfg_b = dataclasses.replace(cfg, frame_budget=True, target_fps=factor * 1e3 / full_ms)
        st = PreviewFrameStats()
        for _ in range(a.budget_frames):
            draw_hdr(r, scene, sub, cfg_b, st)
        fr = list(st.frames)
        tail = fr[-10:]
        ms = [f.seconds * 1e3 for f in tail]
        ns = [f.lights_drawn for f in fr]
        settle = next((i for i in range(len(ns)) if len(set(ns[i:])) <= 2), len(ns))
        budget_ms = 1e3 / cfg_b.target_fps
        print(f"   {factor:>4.0f}x full {budget_ms:10.1f} {statistics.median([f.lights_drawn for f in tail]):8.0f} "
              f"{tail[-1].shadow_maps:4d} {statistics.median(ms):9.1f} {sorted(ms)[8]:7.1f} "
              f"{statistics.median(ms) / budget_ms:9.2f} {settle:16d}", flush=True)
        print(f"   N per frame: {ns}")


class BenchEngine(bpy.types.RenderEngine):
    bl_idname = "VEM_BENCH"
    bl_label = "bench"
    bl_use_gpu_context = True

    def render(self, depsgraph):
        run()


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--shadow-res", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--budget-lights", type=int, default=288)
    ap.add_argument("--budget-frames", type=int, default=30)
    ARGS = ap.parse_args(sys.argv[1:])
    bpy.utils.register_class(BenchEngine)
    s = bpy.context.scene
    s.render.engine = "VEM_BENCH"
    s.render.resolution_x = s.render.resolution_y = 4
    bpy.ops.render.render()
