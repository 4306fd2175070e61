#!/usr/bin/env python3
"""Which block level of the tracked cells holds accuracy: the default estimator's static shadow and
irradiance errors (one frame, unfiltered, TemporalSampler.from_options(n, filter=None)) with the
cells on f × f blocks (Settings.block_pixels_per_light = P: the largest power-of-two f leaving at
least P level pixels per light) against the cells on every pixel, computed in the same run, for
five bundled HDRIs at 1024×512 and 256×128 and N = 16 … 1024. Writes docs/benchmarks/block_level.{json,md}.

    .venv/bin/python benchmarks/bench_block_level.py [--levels 1024,256,128] [--maps ...]
(run from the repository root; a level that leaves f < 2 for a row is the full-resolution field
and is not listed; a ratio above 1.02 is more than 2 % worse than every pixel)
"""
import argparse
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, machine  # noqa: E402


def run(levels, maps, ns=(16, 64, 256, 1024), factors=(1, 4)):
    from vem_eval.metrics.irradiance import irradiance_error, irradiance_exact
    from vem_eval.metrics.normals import fibonacci_sphere
    from vem_eval.metrics.shadow import ShadowScene, shadow_error, shadow_exact
    from vem_lights.core import envmap, paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.sampling.map_blocks import block_factor
    from vem_lights.core.temporal.temporal_sampler import TemporalSampler
    rows = []
    for name in maps:
        full = read_image(paths.bundled_hdri(name))
        full[~np.isfinite(full) | (full < 0)] = 0
        for fac in factors:
            rgb = np.ascontiguousarray(envmap.box_downsample(full, fac) if fac > 1 else full, np.float32)
            h, w = rgb.shape[:2]
            scene = ShadowScene(grid=8)
            sx = shadow_exact(rgb, scene)
            nrm = fibonacci_sphere(128)
            ix = irradiance_exact(rgb, nrm, subdivide=1)
            for n in ns:
                def errors(ppl):
                    lights = TemporalSampler.from_options(n, filter=None, capacity=4096,
                                                          tracked_options={"pixels_per_light": ppl}).step(rgb)
                    return shadow_error(lights, exact=sx, scene=scene), irradiance_error(lights, exact=ix, normals=nrm)
                every = errors(0)
                row = {"map": name, "size": f"{w}x{h}", "n": n, "every_shadow": every[0], "every_irradiance": every[1],
                       "levels": {}}
                for ppl in levels:
                    f = block_factor(w, h, n, ppl)
                    if f < 2:
                        continue
                    e = errors(ppl)
                    row["levels"][str(ppl)] = {"factor": f, "shadow_ratio": e[0] / every[0],
                                               "irradiance_ratio": e[1] / every[1]}
                rows.append(row)
                print(name, row["size"], n, {k: (v["factor"], round(v["shadow_ratio"], 3), round(v["irradiance_ratio"], 3))
                                             for k, v in row["levels"].items()}, flush=True)
    return rows


def write_md(res, path):
    levels = res["levels"]
    L = ["# Block level of the tracked cells against every pixel (benchmarks/bench_block_level.py)", "",
         f"Machine: {res['machine']}. Static errors of one unfiltered frame of the default estimator with "
         "the cells on the block level of Settings.block_pixels_per_light = P, divided by the same errors "
         "with the cells on every pixel (computed in the same run); a ratio above 1.02 (bold) is more than "
         "2 % worse. f is the block side the level gives for that map and N (rows where it is 1 are every "
         "pixel, not listed).", "",
         "| map | size | N | every pixel shadow / irradiance | " + " | ".join(f"P = {p}: f, shadow, irradiance" for p in levels) + " |",
         "|---|---|---:|---|" + "---|" * len(levels)]
    worst = {str(p): 0.0 for p in levels}
    for r in res["rows"]:
        cells = []
        for p in levels:
            v = r["levels"].get(str(p))
            if v is None:
                cells.append("–")
                continue
            worst[str(p)] = max(worst[str(p)], v["shadow_ratio"], v["irradiance_ratio"])
            fmt = lambda x: f"**{x:.3f}**" if x > 1.02 else f"{x:.3f}"  # noqa: E731
            cells.append(f"{v['factor']}, {fmt(v['shadow_ratio'])}, {fmt(v['irradiance_ratio'])}")
        L.append(f"| {r['map']} | {r['size']} | {r['n']} | {r['every_shadow']:.4f} / {r['every_irradiance']:.4f} | "
                 + " | ".join(cells) + " |")
    L += ["", "Worst ratio per level: " + ", ".join(f"P = {p}: {w:.3f}" for p, w in worst.items()) + "."]
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def main():
    ap = argparse.ArgumentParser(description="static errors of the cells' block levels against every pixel "
                                 "(writes docs/benchmarks/block_level.json, .md)")
    ap.add_argument("--levels", default="1024,256,128", help="pixels per light to try (comma-separated)")
    ap.add_argument("--maps", default="courtyard,sunset,forest,studio,night", help="bundled HDRIs")
    a = ap.parse_args()
    levels = [int(x) for x in a.levels.split(",")]
    res = {"machine": machine(), "levels": levels, "rows": run(levels, a.maps.split(","))}
    with open(os.path.join(DOCS, "block_level.json"), "w") as f:
        json.dump(res, f, indent=1)
    write_md(res, os.path.join(DOCS, "block_level.md"))
    print(open(os.path.join(DOCS, "block_level.md")).read())


if __name__ == "__main__":
    main()
