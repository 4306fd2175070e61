"""Acquisition speed and accuracy.

  1. decode + remap of 1024×512 EXR frames (a sequence written from the bundled HDRIs, per
     compression and pixel type), sequential and with the 2-thread prefetch;
  2. fisheye 1920×1080 → 360×90 polar remap (float32 frames, and 8-bit frames through the
     response LUT as video delivers them);
  3. speed against accuracy for prefilter/supersample choices: energy error of a fisheye
     probe of 'city' (its sun holds 7 % of the power in one pixel) → polar map.

Rates are frames per second over a run of frames, best of 3 runs, all in this one run of the
script (the machine is shared).  Writes docs/benchmarks/acquisition.md and .json.

    .venv/bin/python benchmarks/bench_acquisition.py [--frames 60] [--quick]
"""
import argparse
import json
import os
import shutil
import tempfile
import time

import numpy as np

from common import DOCS, bundled_maps  # noqa: F401  (sets sys.path)

from vem_lights.core import envmap  # noqa: E402
from vem_eval import synthetic  # noqa: E402
from vem_lights.core.acquisition.camera_models import KannalaBrandtFisheye, LatLongModel  # noqa: E402
from vem_lights.core.acquisition.file_sequence import FileSequence  # noqa: E402
from vem_lights.core.acquisition.orientation import Orientation  # noqa: E402
from vem_lights.core.acquisition.remap_table import RemapTable  # noqa: E402
from vem_lights.core.acquisition.video_source import SrgbResponse  # noqa: E402


def best_rate(fn, n, runs=3):
    """Frames per second of fn() run n times, best of ``runs``."""
    best = 0.0
    for _ in range(runs):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        best = max(best, n / (time.perf_counter() - t))
    return best


def write_sequence(folder, maps, n, compression, dtype):
    import OpenEXR

    names = sorted(maps)
    for i in range(n):
        OpenEXR.File({"compression": getattr(OpenEXR, compression), "type": OpenEXR.scanlineimage},
                     {"RGB": maps[names[i % len(names)]].astype(dtype)}).write(
            os.path.join(folder, f"f.{i:04d}.exr"))


def bench_exr(maps, n):
    rows = []
    tables = {"latlong 1024×512": RemapTable(LatLongModel(1024, 512), "latlong", 1024, 512,
                                            orientation=Orientation(azimuth_deg=37.3)),
              "polar 360×90": RemapTable(LatLongModel(1024, 512), "polar_hemi", 360, 90)}
    tmp = tempfile.mkdtemp(prefix="vem-bench-")
    try:
        for comp, dt in [("ZIP_COMPRESSION", np.float16), ("PIZ_COMPRESSION", np.float16),
                         ("DWAB_COMPRESSION", np.float16), ("ZIP_COMPRESSION", np.float32),
                         ("NO_COMPRESSION", np.float16)]:
            folder = os.path.join(tmp, f"{comp}_{np.dtype(dt).name}")
            os.makedirs(folder)
            write_sequence(folder, maps, n, comp, dt)
            for prefetch in (0, 2):
                seq_rate = 0.0
                for _ in range(3):
                    seq = FileSequence(os.path.join(folder, "f.####.exr"), fps=30, prefetch=prefetch)
                    t = time.perf_counter()
                    k = sum(1 for _ in seq)
                    seq_rate = max(seq_rate, k / (time.perf_counter() - t))
                row = {"compression": comp.split("_")[0], "pixel": np.dtype(dt).name,
                       "prefetch": prefetch, "decode_fps": seq_rate}
                for name, tab in tables.items():
                    best = 0.0
                    for _ in range(3):
                        # The remap runs in the prefetch workers, next to the decode.
                        seq = FileSequence(os.path.join(folder, "f.####.exr"), fps=30, prefetch=prefetch,
                                           transform=tab.apply)
                        t = time.perf_counter()
                        k = sum(1 for f in seq if f.rgb.shape[:2] == (tab.height, tab.width))
                        best = max(best, k / (time.perf_counter() - t))
                    row[f"decode+remap {name} fps"] = best
                rows.append(row)
                print(row, flush=True)
    finally:
        shutil.rmtree(tmp)
    return rows


def fisheye_setup(ref):
    """A 185° Kannala–Brandt lens filling the 1080 rows of a 1920×1080 sensor."""
    K = np.array([[330.0, 0, 959.5], [0, 330.0, 539.5], [0, 0, 1]])
    D = np.array([0.01, -0.002, 0.0, 0.0])
    model = KannalaBrandtFisheye(1920, 1080, K, D, fov_deg=185)
    rays, ok = synthetic.rays_kannala_brandt(K, D, 1920, 1080, ss=2, fov_deg=178)
    probe = synthetic.render_probe(ref, rays, ok, ss=2)
    return model, probe


def bench_fisheye(model, probe, ref_polar, n):
    import cv2

    rows = []
    omega = envmap.pixel_solid_angles("polar_hemi", 360, 90)[:, None]
    y_ref = ref_polar.astype(np.float64) @ envmap.LUMINANCE_REC709
    for pf, ss in [(None, None), (1, 1), (1, 4), (1, 6), (2, 3), (4, 1), (4, 2), (8, 1)]:
        t0 = time.perf_counter()
        tab = RemapTable(model, "polar_hemi", 360, 90, prefilter=pf, supersample=ss)
        build = time.perf_counter() - t0
        out = tab.apply(probe)
        rows_ok = int(np.argmin(tab.coverage.min(axis=1) > 0.999)) or 90
        y = out.astype(np.float64) @ envmap.LUMINANCE_REC709
        e = float((y * omega)[:rows_ok].sum() / (y_ref * omega)[:rows_ok].sum() - 1.0)
        rate = best_rate(lambda: tab.apply(probe), n)
        row = {"prefilter": tab.prefilter, "supersample": tab.supersample, "auto": pf is None,
               "table_build_s": build, "fps_float32": rate, "energy_error": e, "rows_compared": rows_ok}
        rows.append(row)
        print(row, flush=True)
    # The video path: 8-bit BGR frame → response LUT → remap (auto factors).
    tab = RemapTable(model, "polar_hemi", 360, 90)
    lut = np.ascontiguousarray(SrgbResponse().lut(256)[None])
    frame8 = (np.clip(probe / (1 + probe), 0, 1) * 255).astype(np.uint8)

    def video_path():
        rgb8 = cv2.cvtColor(frame8, cv2.COLOR_BGR2RGB)
        return tab.apply(cv2.LUT(rgb8, lut))
    video = best_rate(video_path, n)
    print({"fps_uint8_lut_remap": video}, flush=True)
    return rows, video


def write_docs(exr_rows, fish_rows, video_fps, args):
    os.makedirs(DOCS, exist_ok=True)
    with open(os.path.join(DOCS, "acquisition.json"), "w") as f:
        json.dump({"exr": exr_rows, "fisheye": fish_rows, "fisheye_video_uint8_fps": video_fps,
                   "frames": args.frames, "cv2_threads": __import__("cv2").getNumThreads(),
                   "cpu_count": os.cpu_count(), "load_average": os.getloadavg()}, f, indent=1)
    L = ["# Acquisition speed and accuracy (benchmarks/bench_acquisition.py)", "",
         f"Shared {os.cpu_count()}-core machine (load average at the end of the run: "
         f"{os.getloadavg()[0]:.1f}, i.e. other engineers' jobs competing for the cores); frames/s "
         f"over {args.frames} frames, best of 3, all in one run. Targets: decode + remap of a 1024×512 EXR ≥ 60 frames/s; "
         "fisheye 1920×1080 → 360×90 polar ≥ 200 frames/s.", "",
         "## 1024×512 EXR sequence: decode, and decode + remap", "",
         "Sequence written from the bundled HDRIs (ZIP/PIZ/DWAB/none; half/float). 'prefetch 2' "
         "decodes two frames ahead in threads (OpenEXR releases the GIL).", "",
         "| compression | pixel | prefetch | decode fps | + remap to latlong 1024×512 (azimuth 37.3°) fps | + remap to polar 360×90 fps |",
         "|---|---|---:|---:|---:|---:|"]
    for r in exr_rows:
        L.append(f"| {r['compression']} | {r['pixel']} | {r['prefetch']} | {r['decode_fps']:.0f} | "
                 f"{r['decode+remap latlong 1024×512 fps']:.0f} | {r['decode+remap polar 360×90 fps']:.0f} |")
    L += ["", "## Fisheye 1920×1080 (185° Kannala–Brandt) → 360×90 polar", "",
          "Probe of 'city' made through OpenCV's inverse (cv2.fisheye.undistortPoints, 2×2 rays a "
          "pixel); energy error = luminous power over the fully seen rows against the map's own "
          "polar remap. 'auto' is what RemapTable picks.", "",
          "| prefilter | supersample | auto | float32 fps | energy error | table build s |",
          "|---:|---:|---|---:|---:|---:|"]
    for r in fish_rows:
        L.append(f"| {r['prefilter']} | {r['supersample']} | {'yes' if r['auto'] else ''} | "
                 f"{r['fps_float32']:.0f} | {r['energy_error']:+.3%} | {r['table_build_s']:.2f} |")
    L += ["", f"8-bit frame through the response LUT, then the auto table: **{video_fps:.0f} frames/s**.", ""]
    with open(os.path.join(DOCS, "acquisition.md"), "w") as f:
        f.write("\n".join(L))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--quick", action="store_true", help="12 frames, no docs written")
    args = ap.parse_args()
    if args.quick:
        args.frames = 12
    maps, _ = bundled_maps(factor=1)
    exr_rows = bench_exr(maps, args.frames)
    ref = maps["city"]
    model, probe = fisheye_setup(ref)
    ref_polar = RemapTable(LatLongModel(1024, 512), "polar_hemi", 360, 90).apply(ref)
    fish_rows, video = bench_fisheye(model, probe, ref_polar, max(args.frames, 100))
    if not args.quick:
        write_docs(exr_rows, fish_rows, video, args)


if __name__ == "__main__":
    main()
