#!/usr/bin/env python3
"""The error-targeted light count (TemporalSampler.from_options('auto'), light_count.AutoLightCount) against
the truth, written to docs/benchmarks/error_target.{json,md} and error_target.png.

Still maps (the eight bundled HDRIs, 256×128): the count the pipeline settles on after 80 frames,
the true error of what it draws (vem_eval.error_target: the disk-shadow metric against the fine
exact field), and the oracle N — the smallest N whose settled rig meets the target, found by a
full scan up from N = 4 with the exact metric (the N a bisection would report beside it: the
error is not monotonic in N). Held-out maps, the main judge (vem_eval.error_target.held_out_map:
bundled maps turned, re-exposed, half with random suns; seeds 3000+, never used to develop or
calibrate the count; the estimate's calibration uses seeds 1000+). Sequences: a setting sun over
courtyard and a 0.7°/frame pan of sunset; every 8th output (delay compensated) against its own
frame's oracle. Everywhere the estimate the count saw beside the truth of the same lights, and the
distribution of chosen / oracle and of the true error. Claims: chosen N ≤ 1.3 × oracle N and true
error ≤ target. Each map is one task (--jobs worker processes).

    .venv/bin/python benchmarks/bench_error_target.py [--target 0.01] [--maps city forest …]
"""
import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from common import DOCS, bundled_maps, machine  # noqa: E402

from vem_eval import error_target as et  # noqa: E402
from vem_eval.sequences import camera_pan, setting_sun  # noqa: E402
from vem_lights.core import paths  # noqa: E402
from vem_lights.core.temporal.light_count import DEFAULT_TARGET  # noqa: E402


HELD_OUT_SEEDS = 3000      # the judge: never used to develop or calibrate the count
CALIBRATION_SEEDS = 1000   # the estimate's calibration (and the count's development: 1000–1015)


def _task(task):
    kind, key, target, frames = task
    t0 = time.perf_counter()
    if kind == "still":
        r = et.check_still(bundled_maps(4, [key])[0][key], target)
    elif kind == "held":
        label, m = et.held_out_map(key, bundled_maps(4)[0])
        r = et.check_still(m, target)
        r["seed"], r["label"] = key, label
    elif kind == "calibration":
        return kind, key, et.estimate_calibration(key, bundled_maps(4)[0])
    else:
        seq = setting_sun("courtyard", frames=frames) if key == "setting-sun-courtyard" else camera_pan("sunset", frames=frames)
        rows, trace = et.check_sequence(list(seq.frames), target)
        r = {"rows": rows, "trace": trace}
    r["seconds"] = time.perf_counter() - t0
    return kind, key, r


def _ok(r, t):
    return r["chosen"] <= 1.3 * r["oracle"] and r["true"] <= t


def summary(rows, t):
    """Distribution of chosen / oracle and of the true error over ``rows`` (each with chosen,
    oracle, true): quantiles, and how many meet both parts of the claim."""
    if not rows:
        return {}
    ratio = np.array([r["chosen"] / r["oracle"] for r in rows])
    true = np.array([r["true"] for r in rows])
    q = lambda a: {k: float(np.quantile(a, v)) for k, v in (("min", 0), ("q25", .25), ("median", .5), ("q75", .75), ("max", 1))}
    return {"count": len(rows), "met": int(sum(_ok(r, t) for r in rows)),
            "ratio_ok": int((ratio <= 1.3).sum()), "true_ok": int((true <= t).sum()),
            "ratio": q(ratio), "true": q(true)}


def run(names, target, frames, sequences=True, held_out=8, held_out_auto=16, jobs=2, log=print):
    res = {"meta": {"target": target, "machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M"),
                    "held_out_seeds": list(range(HELD_OUT_SEEDS, HELD_OUT_SEEDS + held_out_auto)) if held_out else [],
                    "calibration_seeds": list(range(CALIBRATION_SEEDS, CALIBRATION_SEEDS + (held_out or 0)))},
           "still": {}, "sequences": {}}
    log(f"held-out seeds (judge): {res['meta']['held_out_seeds']}; calibration seeds: "
        f"{res['meta']['calibration_seeds']}", flush=True)
    tasks = [("still", name, target, frames) for name in names]
    if held_out:
        tasks.append(("calibration", range(CALIBRATION_SEEDS, CALIBRATION_SEEDS + held_out), target, frames))
        tasks += [("held", sd, target, frames) for sd in range(HELD_OUT_SEEDS, HELD_OUT_SEEDS + held_out_auto)]
    if sequences:
        tasks += [("seq", label, target, frames) for label in ("setting-sun-courtyard", "pan-sunset")]
    if jobs > 1 and len(tasks) > 1:
        import multiprocessing as mp
        pool = mp.get_context("spawn").Pool(jobs)
        results = pool.imap_unordered(_task, tasks)
    else:
        pool, results = None, map(_task, tasks)
    got = {}
    for kind, key, r in results:
        got[(kind, str(key))] = r
        if kind in ("still", "held"):
            log(f"{kind} {key} {r.get('label', '')}: chosen {r['chosen']} (held {r['held']}) oracle {r['oracle']} "
                f"(bisection {r['bisection']}) ratio {r['chosen'] / r['oracle']:.2f} | true {100 * r['true']:.3f} % | "
                f"estimate {100 * r['estimate']:.3f} % against {100 * r['true_raw']:.3f} % true of the same lights | "
                f"sources {r['sources']} | {r['seconds']:.0f} s", flush=True)
        elif kind == "seq":
            for x in r["rows"]:
                log(f"{key} frame {x['frame']:3d}: chosen {x['chosen']:4d} oracle {x['oracle']:4d} true "
                    f"{100 * x['true']:.3f} % | estimate {100 * x['estimate']:.3f} % against {100 * x['true_raw']:.3f} %",
                    flush=True)
        else:
            rr = [x["true"] / x["estimate"] for x in r]
            log(f"held-out estimate calibration: true / estimate median {np.median(rr):.3f}, "
                f"90 % {np.quantile(rr, 0.9):.3f}, max {max(rr):.3f} over {len(rr)}", flush=True)
    if pool:
        pool.close()
        pool.join()
    for kind, key, *_ in tasks:
        r = got[(kind, str(key))]
        if kind == "still":
            res["still"][key] = r
        elif kind == "held":
            res.setdefault("held_out", {})[f"{key}: {r['label']}"] = r
        elif kind == "calibration":
            res["calibration"] = r
        else:
            res["sequences"][key] = r
    res["summary"] = summaries(res)
    for k, v in res["summary"].items():
        log(f"{k}: {v}", flush=True)
    return res


def summaries(res):
    t = res["meta"]["target"]
    return {k: v for k, v in (
        ("still", summary(list(res["still"].values()), t)),
        ("held_out", summary(list(res.get("held_out", {}).values()), t)),
        ("sequences", summary([x for s in res["sequences"].values() for x in s["rows"]], t))) if v}


def write(res, out):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "error_target.json"), "w") as fh:
        json.dump(res, fh, indent=1)
    t = res["meta"]["target"]
    lines = ["# Error-targeted light count against the truth", "",
             f"Generated by `benchmarks/bench_error_target.py` ({res['meta']['date']}, {res['meta']['machine']}). "
             f"Target {100 * t:.2f} % (the default, core/temporal/light_count.DEFAULT_TARGET). Truth: the disk-shadow "
             "metric (each light as its Blender Sun) against the exact field with bright pixels subdivided; oracle N: "
             "the smallest N whose settled rig meets the target, by a full scan up from N = 4 (the error is not "
             "monotonic in N; the N a bisection would report is beside it). Estimate: what the count steered by, "
             "against the truth of the same raw lights. Method: docs/evaluation.md.", ""]
    lines += summary_lines(res)
    lines += ["", "| HDRI | chosen N | oracle N | bisection N | chosen / oracle | true error % | estimate % | "
              "true of those lights % | sources | met |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for name, r in res["still"].items():
        lines.append(row(name, r, t))
    if res.get("calibration"):
        r = np.array([x["true"] / x["estimate"] for x in res["calibration"]])
        lines += ["", "## Held-out maps", "",
                  "Bundled maps turned about random axes (10–60°), re-exposed (2^±3) and half with a random disc "
                  "sun (vem_eval.error_target.held_out_map; calibration seeds 1000+, judged on seeds 3000+, never "
                  "used to develop or calibrate the count). The estimate against the exact "
                  f"metric at random N: true / estimate median {np.median(r):.3f}, 90th percentile "
                  f"{np.quantile(r, 0.9):.3f}, max {r.max():.3f} over {len(r)} rigs (the count holds the estimate "
                  "to target / ESTIMATE_MARGIN).", "",
                  "| map | chosen N | oracle N | bisection N | chosen / oracle | true error % | estimate % | "
                  "true of those lights % | sources | met |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for label, x in res.get("held_out", {}).items():
            lines.append(row(label, x, t))
    for label, s in res["sequences"].items():
        lines += ["", f"## {label}", "", "| frame | chosen N | oracle N | true error % | estimate % | "
                  "true of those lights % | met |", "|---:|---:|---:|---:|---:|---:|---|"]
        for r in s["rows"]:
            lines.append(f"| {r['frame']} | {r['chosen']} | {r['oracle']} | {100 * r['true']:.3f} | "
                         f"{100 * r['estimate']:.3f} | {100 * r.get('true_raw', float('nan')):.3f} | "
                         f"{'yes' if _ok(r, t) else '**no**'} |")
    lines += ["", "Chart: `error_target.png` (chosen N against oracle N)."]
    with open(os.path.join(out, "error_target.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    chart(res, os.path.join(out, "error_target.png"))


def row(label, r, t):
    return (f"| {label} | {r['chosen']} | {r['oracle']} | {r.get('bisection', '')} | {r['chosen'] / r['oracle']:.2f} | "
            f"{100 * r['true']:.3f} | {100 * r['estimate']:.3f} | {100 * r.get('true_raw', float('nan')):.3f} | "
            f"{r['sources']} | {'yes' if _ok(r, t) else '**no**'} |")


def summary_lines(res):
    out = ["| inputs | met both | chosen / oracle ≤ 1.3 | true ≤ target | chosen / oracle: min · q25 · median · "
           "q75 · max | true error %: min · median · max |", "|---|---:|---:|---:|---|---|"]
    names = {"still": "bundled HDRIs", "held_out": "held-out maps (seeds "
             + ", ".join(map(str, res["meta"].get("held_out_seeds", []))) + ")", "sequences": "sequence frames"}
    for k, v in summaries(res).items():
        r, e = v["ratio"], v["true"]
        out.append(f"| {names[k]} | {v['met']} of {v['count']} | {v['ratio_ok']} | {v['true_ok']} | "
                   f"{r['min']:.2f} · {r['q25']:.2f} · {r['median']:.2f} · {r['q75']:.2f} · {r['max']:.2f} | "
                   f"{100 * e['min']:.3f} · {100 * e['median']:.3f} · {100 * e['max']:.3f} |")
    return out


def chart(res, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 5))
    for name, r in res["still"].items():
        ax.scatter(r["oracle"], r["chosen"], color="C0")
        ax.annotate(name, (r["oracle"], r["chosen"]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ho = res.get("held_out", {})
    if ho:
        ax.scatter([r["oracle"] for r in ho.values()], [r["chosen"] for r in ho.values()], marker="s",
                   facecolors="none", edgecolors="C5", label="held-out maps")
    for k, (label, s) in enumerate(res["sequences"].items()):
        ax.scatter([r["oracle"] for r in s["rows"]], [r["chosen"] for r in s["rows"]], marker="x",
                   color=f"C{k + 1}", label=label)
    lim = [2, 400]
    ax.plot(lim, lim, "k-", lw=0.8, label="chosen = oracle")
    ax.plot(lim, [1.3 * v for v in lim], "k--", lw=0.8, label="1.3 × oracle")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lim)
    ax.set_ylim(lim)
    ax.set_xlabel("oracle N (smallest N meeting the target, exact metric)")
    ax.set_ylabel("N chosen by the error target")
    ax.set_title(f"error target {100 * res['meta']['target']:.2f} %")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", type=float, default=DEFAULT_TARGET)
    ap.add_argument("--maps", nargs="+", default=list(paths.BUNDLED_HDRI_NAMES), help="'none': no still maps")
    ap.add_argument("--frames", type=int, default=48)
    ap.add_argument("--no-sequences", action="store_true", help="still maps only")
    ap.add_argument("--held-out", type=int, default=8, help="held-out maps for the estimate's calibration")
    ap.add_argument("--held-out-auto", type=int, default=16,
                    help=f"held-out maps the count is judged on (seeds {HELD_OUT_SEEDS}+)")
    ap.add_argument("--jobs", type=int, default=4, help="worker processes (each map is one task)")
    ap.add_argument("--merge", nargs="+", metavar="JSON",
                    help="write OUT's tables and chart from these runs' error_target.json (parts run apart)")
    ap.add_argument("--out", default=DOCS)
    a = ap.parse_args()
    if a.merge:
        res = {"still": {}, "sequences": {}, "calibration": [], "held_out": {}}
        for path in a.merge:
            part = json.load(open(path))
            res["meta"] = part["meta"]
            for k in ("still", "sequences", "held_out"):
                res[k].update(part.get(k, {}))
            res["calibration"] += part.get("calibration", [])
        write(res, a.out)
        return
    names = [] if a.maps == ["none"] else a.maps
    write(run(names, a.target, a.frames, not a.no_sequences, a.held_out, a.held_out_auto, a.jobs), a.out)


if __name__ == "__main__":
    main()
