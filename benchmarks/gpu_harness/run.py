"""Standalone VEM Preview harness: the engine's .glsl passes on a headless EGL context (moderngl),
no bpy. Needs only numpy + moderngl (+ this repo).

1. check: a tiny sphere-on-plane frame (64², 72 shadow maps of 64², 144 lights) against the numpy
   reference renderer (core/preview) with the bound of tests/blender/test_preview_gpu.py, and
   the same for 16 wide lamps split into parts; culling vs brute force; the tone-map pass vs numpy.
2. bench (unless --check-only): frame time (shadow atlas + illumination + read-back, median of
   --repeat after one warm-up) against light count |H| and shadow count K, each with culling on
   and off, plus the glossy path and the tone-map pass; ratios from this one run.
Writes OUT/check.json (+ check.npz images) and OUT/bench.json; exit status 1 when the check fails.

Usage: python benchmarks/gpu_harness/run.py --out DIR [--res 512] [--shadow-res 256] [--repeat 5]
Lights: sample_lights on the bundled "sunrise" HDRI (sanitize=True) when bpy's data files are
installed, else the same lights cached in benchmarks/gpu_harness/lights/ (--write-lights
refreshes them; tests check the cache against a fresh sampling).
"""
import argparse
import dataclasses
import json
import os
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(os.path.dirname(HERE)))

import numpy as np  # noqa: E402

from benchmarks.gpu_harness.gl_renderer import ContextError, GLRenderer  # noqa: E402
from vem_eval.preview_oracle import render as rr  # noqa: E402
from vem_lights.core.preview import scene as sc  # noqa: E402
from vem_lights.core.preview import tonemap as tm  # noqa: E402
from vem_lights.core.preview.light_sets import build_light_sets, build_tables  # noqa: E402
from vem_lights.core.preview.settings import PreviewSettings  # noqa: E402

HDRI = "sunrise"
LIGHT_COUNTS = (144, 1024)
LIGHT_DIR = os.path.join(HERE, "lights")


def cache_path(n):
    return os.path.join(LIGHT_DIR, f"{HDRI}_{n}.npz")


def sample(n):
    """(ids, directions, rgb) from sample_lights on the bundled HDRI (needs bpy's data files)."""
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.sampling.sampler import sample_lights
    lights = sample_lights(read_image(paths.bundled_hdri(HDRI)), n, sanitize=True)
    return np.asarray(lights.ids), np.asarray(lights.directions), np.asarray(lights.rgb)


def load_lights(n):
    """(ids, directions, rgb, source)."""
    try:
        return (*sample(n), f"sample_lights({HDRI}, {n}, sanitize=True)")
    except (FileNotFoundError, ImportError, OSError) as e:
        if not os.path.exists(cache_path(n)):
            raise RuntimeError(f"no bundled HDRI ({e}) and no cache {cache_path(n)}") from e
        z = np.load(cache_path(n))
        return z["ids"], z["directions"], z["rgb"], f"cache {os.path.relpath(cache_path(n))}"


def write_lights():
    os.makedirs(LIGHT_DIR, exist_ok=True)
    for n in LIGHT_COUNTS:
        ids, d, c = sample(n)
        np.savez_compressed(cache_path(n), ids=ids, directions=d, rgb=c)
        print("wrote", cache_path(n))


def bound_figures(gpu, ref):
    """The figures tests/test_preview_gpu._check_bound asserts, for (H, W, 3) gpu vs (H, W, 4) ref:
    coverage agreement (≥ 0.995), share of geometry pixels within 1e-3·max(ref, 1e-2·max ref)
    per channel (≥ 0.995), mean abs error / mean ref (≤ 1e-4)."""
    m = ref[..., 3] > 0
    gm = gpu.max(-1) > 0
    scale = np.maximum(ref[..., :3], 1e-2 * ref[..., :3].max())
    ok = np.all(np.abs(gpu - ref[..., :3]) <= 1e-3 * scale, axis=-1)
    mae = float(np.abs(gpu - ref[..., :3])[m].mean())
    figs = {"coverage_agree": float((m == gm).mean()), "within_tol": float(ok[m].mean()),
            "mae_over_mean": mae / float(ref[..., :3][m].mean()),
            "max_rel_err": float((np.abs(gpu - ref[..., :3]) / scale)[m].max())}
    figs["passes"] = bool(figs["coverage_agree"] >= 0.995 and figs["within_tol"] >= 0.995
                          and figs["mae_over_mean"] <= 1e-4)
    return figs


def frame(r, scene, sets, tables, cfg, tonemap=None):
    """HDR (H, W, 4) image (and the tone-mapped one when tonemap = (lavg, key, white))."""
    colour, fb = r.illumination_pass(scene, sets, tables, cfg, scene.width, scene.height)
    img = r.read(fb, scene.width, scene.height)
    tone = None
    if tonemap is not None:
        out, tfb = r.tonemap_pass(colour, *tonemap)
        tone = r.read(tfb, scene.width, scene.height)
        tfb.release(), out.release()
    fb.release(), colour.release()
    return img, tone


SPLIT_LAMPS = 16


def wide_lamp_sets(ids, dirs, rgb, cfg):
    """Light sets of SPLIT_LAMPS wide lamps: the Voronoi-cell Suns of the first 16 of the lights
    (frame_budget.prefix_cells: angles 20°–90°), fewer than |H|, so the wide-lamp split cuts them
    into parts (core/preview/disc_parts.py) and the specular lobe meets wide discs."""
    from vem_lights.core.preview.frame_budget import prefix_cells
    keep, d, c, ang, _ = prefix_cells(ids, dirs, rgb, SPLIT_LAMPS)
    return build_light_sets(np.asarray(ids)[keep], d, c, cfg.high_count, cfg.shadow_count, ang)


def check(r, out):
    scene = sc.test_scene(64, 64, roughness=0.3)
    ids, dirs, rgb, src = load_lights(144)
    cfg = PreviewSettings(shadow_count=72, shadow_resolution=64)
    r.set_scene(scene)
    sets = build_light_sets(ids, dirs, rgb, cfg.high_count, cfg.shadow_count)
    t = time.perf_counter()
    culled, _ = frame(r, scene, sets, build_tables(sets, cfg), cfg)
    brute_cfg = dataclasses.replace(cfg, use_culling=False)
    brute, _ = frame(r, scene, sets, build_tables(sets, brute_cfg), brute_cfg)
    lavg, key = tm.TemporalTonemap(cfg.tau, 0.0).update(culled, 1 / 24)
    _, tone = frame(r, scene, sets, build_tables(sets, cfg), cfg, (lavg, key, cfg.white))
    split_sets = wide_lamp_sets(ids, dirs, rgb, cfg)
    split, _ = frame(r, scene, split_sets, build_tables(split_sets, cfg), cfg)
    gpu_s = time.perf_counter() - t
    t = time.perf_counter()
    split_ref = rr.render_reference(scene, split_sets, cfg)
    ref = rr.render_reference(scene, sets, cfg)
    noshadow = rr.render_reference(scene, build_light_sets(ids, dirs, rgb, cfg.high_count, 0), cfg)
    ref_s = time.perf_counter() - t
    m = brute[..., 3] > 0
    res = {"scene": "test_scene 64x64, roughness 0.3", "lights": src, "settings": dataclasses.asdict(cfg),
           "reference_vs_gpu": bound_figures(culled[..., :3], ref),
           "split_lamps_vs_gpu": dict(bound_figures(split[..., :3], split_ref), lamps=SPLIT_LAMPS,
                                      lights=len(split_sets.l_dirs)),
           "shadowed_pixel_share": float((noshadow[..., :3].max(-1) > 1.05 * ref[..., :3].max(-1)).mean()),
           "culled_vs_brute_max_over_max": float(np.abs(culled - brute)[m].max() / brute[..., :3][m].max()),
           "tonemap_max_abs_err": float(np.abs(tone[..., :3] - tm.apply(culled, lavg, key, cfg.white)[..., :3]).max()),
           "gpu_seconds": gpu_s, "reference_seconds": ref_s}
    res["passes"] = bool(res["reference_vs_gpu"]["passes"] and res["split_lamps_vs_gpu"]["passes"]
                         and res["split_lamps_vs_gpu"]["lights"] > SPLIT_LAMPS
                         and res["shadowed_pixel_share"] > 0.02
                         and res["culled_vs_brute_max_over_max"] <= 1e-4
                         and res["tonemap_max_abs_err"] <= 2e-5 + 1e-4 * float(tone[..., :3].max()))
    np.savez(os.path.join(out, "check.npz"), culled=culled, brute=brute, tone=tone, ref=ref, noshadow=noshadow,
             split=split, split_ref=split_ref)
    with open(os.path.join(out, "check.json"), "w") as f:
        json.dump(res, f, indent=1)
    print("check:", json.dumps(res["reference_vs_gpu"]), "split lamps:", json.dumps(res["split_lamps_vs_gpu"]),
          f"shadowed {res['shadowed_pixel_share']:.3f}",
          f"culled/brute {res['culled_vs_brute_max_over_max']:.2e}", f"tonemap {res['tonemap_max_abs_err']:.2e}",
          "PASS" if res["passes"] else "FAIL", flush=True)
    return res


def bench(r, out, a):
    scene = sc.test_scene(a.res, a.res, roughness=0.3)
    ids, dirs, rgb, src = load_lights(1024)
    r.set_scene(scene)
    base = PreviewSettings(shadow_resolution=a.shadow_res, shadow_count=0, high_count=72)
    rows = []

    def t(group, label, **kw):
        cfg = dataclasses.replace(base, **kw)
        sets = build_light_sets(ids, dirs, rgb, cfg.high_count, cfg.shadow_count)
        tables = build_tables(sets, cfg)
        times = []
        for _ in range(a.repeat + 1):
            t0 = time.perf_counter()
            colour, fb = r.illumination_pass(scene, sets, tables, cfg, scene.width, scene.height)
            r.read(fb, scene.width, scene.height)
            times.append(time.perf_counter() - t0)
            fb.release(), colour.release()
        ms = statistics.median(times[1:]) * 1e3
        rows.append({"group": group, "label": label, "ms": ms, **kw})
        print(f"{label:44s} {ms:9.2f} ms", flush=True)
        return ms

    ratios = {}
    info = r.ctx.info
    print(f"device: {info['GL_RENDERER']} ({info['GL_VERSION']})  image {a.res}²  tile {a.shadow_res}²  "
          f"lights {src}", flush=True)
    print("-- light count |H| (K = 0, Lambert path), culling on / off")
    hs = (18, 72, 288, 1024)
    for n in hs:
        on = t("lights", f"|H|={n} culling on", high_count=n, use_glossy=False)
        off = t("lights", f"|H|={n} culling off", high_count=n, use_glossy=False, use_culling=False)
        ratios[f"culling_speedup_lights_H{n}_K0"] = off / on
        print(f"   culling speedup {off / on:.2f}x")
    ratios["H1024_over_H72_culled"] = rows[6]["ms"] / rows[2]["ms"]
    print("-- shadow count K (|H| = 72, Lambert path), culling on / off")
    ks = (0, 8, 32, 72)
    k_on = {}
    for k in ks:
        k_on[k] = on = t("shadows", f"K={k} culling on", shadow_count=k, use_glossy=False)
        off = t("shadows", f"K={k} culling off", shadow_count=k, use_glossy=False, use_culling=False)
        ratios[f"culling_speedup_shadows_H72_K{k}"] = off / on
        print(f"   culling speedup {off / on:.2f}x")
    ratios["K72_over_K0_culled"] = k_on[72] / k_on[0]
    print("-- glossy path (|H| = 72, K = 16, L = 1024)")
    no = t("glossy", "glossy off", shadow_count=16, use_glossy=False)
    yes = t("glossy", "glossy on (culled S_L)", shadow_count=16)
    brute = t("glossy", "glossy on, no culling", shadow_count=16, use_culling=False)
    ratios["glossy_over_lambert"] = yes / no
    ratios["glossy_culling_speedup"] = brute / yes
    # Tone-map pass alone, on one HDR frame.
    cfg = dataclasses.replace(base, shadow_count=16)
    sets = build_light_sets(ids, dirs, rgb, cfg.high_count, cfg.shadow_count)
    colour, fb = r.illumination_pass(scene, sets, build_tables(sets, cfg), cfg, scene.width, scene.height)
    times = []
    for _ in range(a.repeat + 1):
        t0 = time.perf_counter()
        o, tfb = r.tonemap_pass(colour, 0.5, 0.18, 0.0)
        r.read(tfb, scene.width, scene.height)
        times.append(time.perf_counter() - t0)
        tfb.release(), o.release()
    rows.append({"group": "tonemap", "label": "tonemap pass + read-back", "ms": statistics.median(times[1:]) * 1e3})
    print(f"{'tonemap pass + read-back':44s} {rows[-1]['ms']:9.2f} ms")
    for k, v in ratios.items():
        print(f"ratio {k:32s} {v:6.2f}")
    res = {"device": info["GL_RENDERER"], "gl_version": info["GL_VERSION"], "res": a.res,
           "shadow_res": a.shadow_res, "repeat": a.repeat, "lights": src,
           "frame": "shadow atlas + illumination + read-back, median", "rows": rows, "ratios": ratios}
    with open(os.path.join(out, "bench.json"), "w") as f:
        json.dump(res, f, indent=1)
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="gpu_harness_out")
    ap.add_argument("--res", type=int, default=128)
    ap.add_argument("--shadow-res", type=int, default=128)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--check-only", action="store_true")
    ap.add_argument("--write-lights", action="store_true")
    a = ap.parse_args(argv)
    if a.write_lights:
        write_lights()
        return 0
    os.makedirs(a.out, exist_ok=True)
    try:
        r = GLRenderer()
    except ContextError as e:
        print(f"HARNESS ERROR: {e}", file=sys.stderr)
        return 2
    res = check(r, a.out)
    if not a.check_only:
        bench(r, a.out, a)
    return 0 if res["passes"] else 1


if __name__ == "__main__":
    sys.exit(main())
