"""What shadowing only the K strongest lamps costs, measured in Cycles against every lamp shadowed.

EEVEE with 64 shadowed Sun lamps fills its shadow buffer ("Shadow buffer full") and renders
slowly, so for EEVEE the add-on shadows only the strongest few lamps by default
(Settings.eevee_shadow_count). This measures the image error that costs, with Cycles as the
judge (it shadows any number of lamps exactly): the cycles_accuracy scene (diffuse and glossy
spheres on a plane), N lamps sampled from a bundled HDRI, black world; one render with every
lamp casting shadows, one per K with only the K strongest (sun_params.shadow_mask). Reported on
the luminance of non-background pixels, as cycles_accuracy does:
  rel_l1  Σ|L_K − L_all| / Σ L_all over 4×4-pixel block means    ratio  Σ L_K / Σ L_all
  noise   rel_l1 of two all-shadowed renders with different seeds (what noise alone gives).

    .venv/bin/python benchmarks/bench_eevee_shadows.py --hdri courtyard sunset interior --lights 64 \
        --k 4 8 16 32 --res 160 --samples 64
"""
import argparse
import json
import os
import platform
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from cycles_accuracy import LUM, build_scene, render, set_world  # noqa: E402
from vem_lights.blender import lamp_pool  # noqa: E402
from vem_lights.core import paths  # noqa: E402
from vem_lights.core.acquisition.open_source import read_image  # noqa: E402
from vem_lights.core.sampling.sampler import sample_lights  # noqa: E402


def cpu_line():
    model, flags = platform.processor() or "unknown CPU", ""
    try:
        with open("/proc/cpuinfo") as f:
            info = f.read()
        model = next(l.split(":", 1)[1].strip() for l in info.splitlines() if l.startswith("model name"))
        fl = next(l for l in info.splitlines() if l.startswith("flags")).split()
        flags = " ".join(x for x in ("avx2", "avx512f") if x in fl) or "no avx2"
    except (OSError, StopIteration):
        pass
    return f"{model} ({flags}), {os.cpu_count()} cores"


def rel(a, b, mask, block=4):
    """rel_l1 of block×block means of the masked luminance (Monte Carlo noise averages out
    there, a missing shadow does not), and the energy ratio."""
    la, lb = (a[..., :3] @ LUM) * mask, (b[..., :3] @ LUM) * mask
    h, w = (la.shape[0] // block) * block, (la.shape[1] // block) * block
    ba = la[:h, :w].reshape(h // block, block, w // block, block).mean(axis=(1, 3))
    bb = lb[:h, :w].reshape(h // block, block, w // block, block).mean(axis=(1, 3))
    return float(np.abs(ba - bb).sum() / bb.sum()), float(la.sum() / lb.sum())


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hdri", nargs="+", default=["courtyard", "sunset", "interior"])
    ap.add_argument("--lights", type=int, default=64)
    ap.add_argument("--k", type=int, nargs="+", default=[4, 8, 16, 32])
    ap.add_argument("--res", type=int, default=160)
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--json")
    a = ap.parse_args()
    print(f"CPU: {cpu_line()}; Cycles CPU, {a.res}×{a.res * 3 // 4}, {a.samples} samples, N = {a.lights}")
    sc, _ = build_scene(a.res, a.samples)
    set_world(sc, None)
    rows = []
    for name in a.hdri:
        lights = sample_lights(read_image(paths.bundled_hdri(name)), a.lights)
        lamp_pool.apply_lights(sc, lights, shadow_count=-1)
        t0 = time.perf_counter()
        ref = render(sc, seed=1)
        t_all = time.perf_counter() - t0
        mask = ref[..., 3] > 0.5
        noise = rel(render(sc, seed=2), ref, mask)[0]
        for k in a.k:
            lamp_pool.apply_lights(sc, lights, shadow_count=k)
            err, ratio = rel(render(sc, seed=1), ref, mask)
            rows.append({"hdri": name, "k": k, "rel_l1": err, "ratio": ratio, "noise": noise})
            print(f"{name:10s} K={k:3d}: rel_l1 {err:.4f}  ratio {ratio:.4f}  (noise floor {noise:.4f}; "
                  f"all-shadowed render {t_all:.1f} s)", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"cpu": cpu_line(), "args": vars(a), "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
