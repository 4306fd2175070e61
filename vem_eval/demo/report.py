"""The main job's output folder: charts (matplotlib), index.html, summary.md, summary.json.

compare.png   the world-lit and the rig-lit render side by side, the difference of the two and
              the noise floor's (world against world, another seed) on one colour scale
flicker.png   mean irradiance per frame (capture, steady truth, default, paper) and the irradiance
              flicker per frame of the default, the paper's configuration and the floor
lights.png    light count per frame and sampling time per frame (thread CPU)
strip.png     rig-lit frames over the shot
"""
import html
import json
import os
import platform

import numpy as np

LUM = np.array([0.2126, 0.7152, 0.0722])
SCALE_PCT = 25.0   # colour scale of the difference images: |Δ luminance| / mean luminance of the set


def machine():
    """CPU model, cores, SIMD flags, load, Python: where the figures were measured."""
    model, flags = platform.processor() or platform.machine(), set()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name") and model in ("", platform.machine(), platform.processor()):
                    model = line.split(":", 1)[1].strip()
                elif line.startswith("flags"):
                    flags = set(line.split(":", 1)[1].split())
    except OSError:
        pass
    simd = [f for f in ("avx2", "avx512f", "neon", "asimd") if f in flags]
    try:
        load = os.getloadavg()[0]
    except OSError:
        load = None
    return {"cpu": model, "cores": os.cpu_count(), "simd": simd, "load_1min": load,
            "python": platform.python_version(), "platform": platform.platform()}


def machine_line(m):
    load = f", load {m['load_1min']:.1f}" if m.get("load_1min") is not None else ""
    return (f"{m['cpu']}, {m['cores']} cores ({', '.join(m['simd']) or 'no AVX2'}){load}, "
            f"Python {m['python']}")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _pct(v):
    return f"{100 * v:.2f} %"


def compare_chart(path, summary, images):
    """World | rig on the top row, |rig − world| | |world seed 2 − world| below (module docstring)."""
    plt = _plt()
    c = summary["compare"]
    m = c["measures"]
    w, r, w2 = (images[k] for k in ("world", "rig", "world_seed2"))
    cover = w[..., 3] > 0.5
    mean = float((w[..., :3] @ LUM)[cover].mean()) if cover.any() else 1.0

    def diff(a):
        d = np.abs((a[..., :3] - w[..., :3]) @ LUM) / mean * 100
        return np.where(cover, d, np.nan)
    fig, axes = plt.subplots(2, 2, figsize=(10.5, 7.0), dpi=110)
    for ax in axes.ravel():
        ax.set_facecolor("0.35")
        ax.set_xticks([])
        ax.set_yticks([])
    import matplotlib.image as mpimg

    files = c["files"]
    out = os.path.dirname(path)
    axes[0, 0].imshow(mpimg.imread(os.path.join(out, files["world"])))
    axes[0, 0].set_title("lit by the world: the frame's environment map (steady light)", fontsize=9)
    axes[0, 1].imshow(mpimg.imread(os.path.join(out, files["rig"])))
    s = m.get("set", {})
    axes[0, 1].set_title(f"lit by the rig: {c['lights']} Sun lamps, black world", fontsize=9)
    im = axes[1, 0].imshow(diff(r), cmap="magma", vmin=0, vmax=SCALE_PCT)
    axes[1, 0].set_title(f"|rig − world|: {_pct(s.get('rig_vs_world', np.nan))} relative RMS", fontsize=9)
    axes[1, 1].imshow(diff(w2), cmap="magma", vmin=0, vmax=SCALE_PCT)
    axes[1, 1].set_title(f"noise floor |world seed 2 − world|: {_pct(s.get('floor', np.nan))}", fontsize=9)
    fig.subplots_adjust(left=0.01, right=0.9, top=0.84, bottom=0.02, wspace=0.03, hspace=0.14)
    box = axes[1, 1].get_position()
    cb = fig.colorbar(im, cax=fig.add_axes([0.915, box.y0, 0.015, box.height]))
    cb.set_label("|Δ luminance| / mean luminance, %", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    lines = [f"{k}: rig {_pct(v['rig_vs_world'])} (floor {_pct(v['floor'])}, brightness {v['brightness_ratio']:.3f}×)"
             for k, v in m.items() if k != "set"]
    fig.suptitle(f"map frame {c['map_frame']} (sun {c['sun_elevation_deg']:.1f}° up), Cycles {c['resolution'][0]}×"
                 f"{c['resolution'][1]}, {c['samples']} spp denoised — disk metric of this rig "
                 f"{_pct(c['disk_metric']['rig'])}\n" + "\n".join(lines), fontsize=8)
    fig.savefig(path)
    plt.close(fig)


def flicker_chart(path, summary):
    plt = _plt()
    fl = summary["flicker"]
    t = np.arange(len(fl["truth"]["steady"]))
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(8, 8.4), dpi=110, sharex=True)
    a.plot(t, fl["truth"]["capture"], color="0.6", lw=1, label="captured map (with the flicker)")
    a.plot(t, fl["truth"]["steady"], "k-", lw=1.6, label="steady light (the truth)")
    styles = {"default": ("C3", "default (settings.DEFAULTS)"), "paper": ("C0", "paper's configuration"),
              "floor": ("C2", "floor: static lights turned with the map, the sun exact")}
    for k, (col, label) in styles.items():
        e = [np.nan if v is None else v for v in fl[k]["mean_irradiance"]]
        if k != "floor":
            a.plot(t, e, color=col, lw=1.2, label=f"{label}, delay {fl[k]['delay']:g} frames removed")
    a.set_ylabel("mean irradiance over\n256 normals, W/m²", fontsize=8)
    a.legend(fontsize=7)
    a.set_title("what the lights deliver, frame by frame", fontsize=9)
    for ax, key, pct, title in (
            (b, "excess_pct", "flicker_pct", "irradiance flicker against the steady light (what a viewer sees "
                                             "against the room as it is)"),
            (c, "capture_excess_pct", "capture_flicker_pct", "irradiance flicker against the captured map "
                                                             "(what the lights add beyond the map's own change)")):
        for k, (col, label) in styles.items():
            ax.plot(fl[k]["frames"], fl[k][key], color=col, lw=1.2, label=f"{label}: {fl[k][pct]:.3f} % RMS")
        ax.set_yscale("log")
        ax.set_ylabel("frame-to-frame change\nbeyond the truth's, %", fontsize=8)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)
    c.set_xlabel(f"map frame ({summary['sequence']['fps']:g} fps)", fontsize=8)
    fig.suptitle(summary["sequence"]["name"], fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def lights_chart(path, summary):
    plt = _plt()
    li, tm = summary["lights"], summary["time_per_frame"]
    t = np.arange(len(li["n_per_frame"]))
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5), dpi=110, sharex=True)
    a.step(t, li["n_per_frame"], where="post", color="C3", label="N drawn (light count)")
    a.step(t, li["lamps_per_frame"], where="post", color="C1", lw=0.8,
           label="lamps in the frame (N + source lights + cross-fades)")
    a.set_ylabel("lights", fontsize=8)
    a.set_ylim(bottom=0)
    a.legend(fontsize=7, loc="lower left")
    est = [np.nan if e is None else 100 * e for e in li["estimated_error"]]
    if np.isfinite(est).any():      # an error-targeted count: the estimate it steers by
        a2 = a.twinx()
        a2.plot(t, est, color="0.4", lw=0.8, ls="--", label="estimated rendered error, %")
        a2.set_ylabel("estimated error, %", fontsize=8)
        a2.set_ylim(bottom=0)
        a2.legend(fontsize=7, loc="lower right")
    st = summary["settings"]
    mode = (f"AUTO, error target {st['error_target_pct']:g} %, at most {st['light_count']}"
            if st["light_count_mode"] == "AUTO" else f"{st['light_count_mode']} {st['light_count']}")
    a.set_title(f"chosen N per step ({mode})", fontsize=9)
    b.plot(t, tm["default_cpu_ms"], color="C3", lw=1,
           label=f"default: median {np.median(tm['default_cpu_ms']):.2f} ms")
    b.plot(t, tm["paper_cpu_ms"], color="C0", lw=1, label=f"paper's: median {np.median(tm['paper_cpu_ms']):.2f} ms")
    b.set_yscale("log")
    b.set_xlabel("pipeline step (output frame)", fontsize=8)
    b.set_ylabel("ms per frame (thread CPU)", fontsize=8)
    b.set_title("time per frame of sampling + filtering", fontsize=9)
    b.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def strip_chart(path, summary):
    import matplotlib.image as mpimg

    plt = _plt()
    st = summary["strip"]
    fig, axes = plt.subplots(1, len(st), figsize=(2.6 * len(st), 1.9), dpi=110, squeeze=False)
    for ax, s in zip(axes[0], st):
        ax.set_facecolor("0.35")
        ax.imshow(mpimg.imread(s["png"]))
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"frame {s['frame']}: sun {s['sun_elevation_deg']:.1f}°"
                     + ("" if s["sun_irradiance"] > 0 else " (set)"), fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def write(out, summary, images, _cpu=None):
    """The charts; returns {label: path} of every file the folder shows."""
    files = {}
    files["compare"] = os.path.join(out, "compare.png")
    compare_chart(files["compare"], summary, images)
    files["flicker"] = os.path.join(out, "flicker.png")
    flicker_chart(files["flicker"], summary)
    files["lights"] = os.path.join(out, "lights.png")
    lights_chart(files["lights"], summary)
    if summary["strip"]:
        files["strip"] = os.path.join(out, "strip.png")
        strip_chart(files["strip"], summary)
    return files


def _figures(summary):
    """[(figure, value, how measured)] — the rows of the summary's table."""
    c, fl, li, tm = summary["compare"], summary["flicker"], summary["lights"], summary["time_per_frame"]
    s = c["measures"].get("set", {})
    st = summary["settings"]
    rows = [("chosen N", f"{li['n_median']} (range {li['n_min']}–{li['n_max']}); {li['lamps_in_rig']} lamps in the rig",
             f"light count the default pipeline drew per frame (DEFAULTS: {st['light_count_mode']}, "
             f"light_count {st['light_count']}); lamps = N plus source lights and cross-fading cells"),
            ("time per frame (sampling + filter)", f"{np.median(tm['default_cpu_ms']):.2f} ms median, "
             f"{np.percentile(tm['default_cpu_ms'], 95):.2f} ms 95th pct",
             "thread CPU time (time.thread_time) of each pipeline step on the 256×128 map, 1 thread; "
             f"the paper's configuration: {np.median(tm['paper_cpu_ms']):.2f} ms"),
            ("rig against world (Cycles)", _pct(s.get("rig_vs_world", np.nan)),
             f"relative RMS over the set's pixels and RGB of the rig-lit against the world-lit render of map "
             f"frame {c['map_frame']} ({c['resolution'][0]}×{c['resolution'][1]}, {c['samples']} spp, denoised, "
             f"{c['bounces']} bounces, seed 1)"),
            ("Cycles noise floor", _pct(s.get("floor", np.nan)),
             "the same measure between the world-lit render with seed 2 and with seed 1")]
    for k, v in c["measures"].items():
        if k != "set":
            rows.append((f"… {k}", f"{_pct(v['rig_vs_world'])} (floor {_pct(v['floor'])})",
                         f"the same over the pixels whose centre ray hits that surface first; brightness rig/world "
                         f"{v['brightness_ratio']:.3f}"))
    rows += [("disk metric of that frame's rig", _pct(c["disk_metric"]["rig"]),
              "vem_eval.metrics.shadow_disk: plane under a sphere, each light a disk of its Sun angle, against "
              "the exact field of the same map (relative RMS over points and RGB)"),
             ("capture gain of that frame", f"{c['capture_gain_vs_steady']:.3f} × the steady light",
              "the world render shows the steady light (the flicker is the capture's artefact)")]
    for k, label in (("default", "irradiance flicker, default"), ("paper", "irradiance flicker, paper's configuration"),
                     ("floor", "irradiance flicker, floor")):
        rows.append((label, f"{fl[k]['flicker_pct']:.3f} % (against the capture {fl[k]['capture_flicker_pct']:.3f} %)",
                     "RMS over frames and 256 normals of the frame-to-frame irradiance change beyond the steady "
                     "light's, / mean irradiance (stability_metrics.irradiance_flicker, delay removed); in brackets "
                     "beyond the captured map's (the floor then carries each frame's gain)"
                     if k == "default" else ("equal-power lights, its 9-tap FIR, no source lights, at the default's "
                                             f"N = {summary['paper']['n']}" if k == "paper" else
                                             "static lights of the sun-free sky turned rigidly with the pan, plus "
                                             "the sun exactly: what no temporal method could beat")))
    return rows


FILE_NOTES = {
    "compare": "world-lit and rig-lit Cycles renders side by side, their difference and the noise floor's",
    "flicker": "irradiance per frame and irradiance flicker: default against the paper's configuration, with the floor",
    "lights": "chosen N per frame and the time per frame of sampling",
    "strip": "rig-lit frames over the shot (the pan and the setting sun)",
}


def write_summary(out, summary, files):
    """summary.json, summary.md and index.html (one page naming every figure and how it was measured)."""
    summary = dict(summary, files={k: os.path.basename(v) for k, v in files.items()})
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump(summary, fh, indent=1, default=float)
    rows = _figures(summary)
    sec, cpu = summary["seconds"], summary["cpu_seconds"]
    head = (f"Sequence: {summary['sequence']['name']} ({summary['sequence']['frames']} frames, "
            f"{summary['sequence']['map'][0]}×{summary['sequence']['map'][1]} maps). Settings: the add-on's defaults "
            f"(core/pipeline/settings.DEFAULTS): estimator {summary['settings']['estimator']}, warp "
            f"{summary['settings']['warp']}, filter {summary['filter']} (delay {summary['delay_frames']:g} frames, "
            f"compensated in the bake). Baked rig: rig.blend.")
    when = (f"Wall time {sec['total']:.0f} s, process CPU {cpu['total']:.0f} s (every thread; the renders "
            f"{cpu['render_compare'] + cpu['render_strip']:.0f} s of it) on {machine_line(summary['machine'])}.")
    md = ["# vem-lights main job", "", head, "", when, "", "| figure | value | how measured |", "|---|---|---|"]
    md += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    md += ["", "| file | what |", "|---|---|"]
    md += [f"| [{os.path.basename(p)}]({os.path.basename(p)}) | {FILE_NOTES.get(k, k)} |" for k, p in files.items()]
    md += [f"| rig.blend | the demo set with the baked lamps (open in Blender, play) |",
           f"| {summary['compare']['files']['world']}, {summary['compare']['files']['world_seed2']}, "
           f"{summary['compare']['files']['rig']} (+ .exr) | the renders compared, linear EXR beside each |",
           "| summary.json | every figure above, per frame |", ""]
    with open(os.path.join(out, "summary.md"), "w", encoding="utf-8") as fh:
        fh.write("\n".join(md))
    e = html.escape
    body = [f"<h1>vem-lights main job</h1><p>{e(head)}</p><p>{e(when)}</p>",
            "<table><tr><th>figure</th><th>value</th><th>how measured</th></tr>"]
    body += [f"<tr><td>{e(a)}</td><td><b>{e(b)}</b></td><td>{e(c)}</td></tr>" for a, b, c in rows]
    body.append("</table>")
    for k, p in files.items():
        n = os.path.basename(p)
        body.append(f"<h2>{e(FILE_NOTES.get(k, k))}</h2><a href='{e(n)}'><img src='{e(n)}' alt='{e(n)}'></a>"
                    f"<p class='f'>{e(n)}</p>")
    body.append("<p>Every figure per frame: <a href='summary.json'>summary.json</a>; the same page as Markdown: "
                "<a href='summary.md'>summary.md</a>.</p>")
    style = ("body{font:14px sans-serif;max-width:1180px;margin:2em auto;color:#222}img{max-width:100%}"
             "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;vertical-align:top;"
             "text-align:left}.f{color:#777;font-size:12px}")
    with open(os.path.join(out, "index.html"), "w", encoding="utf-8") as fh:
        fh.write(f"<!doctype html><html><head><meta charset='utf-8'><title>vem-lights main job</title>"
                 f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n")
