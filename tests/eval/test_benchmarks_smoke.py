"""The benchmark harness (scripts/benchmarks.sh → benchmarks/run_all.py) runs end to end on its
tiny configuration and writes valid JSON, Markdown and PNG files. No figure or timing is asserted:
the figures of a 64×32 run mean nothing, and speed is never tested here (docs/evaluation.md)."""
import json
import os

from conftest import ROOT, run_py


def _strict_json(path):
    def no_constants(name):
        raise ValueError(f"{path}: non-standard JSON constant {name}")
    with open(path, encoding="utf-8") as fh:
        return json.load(fh, parse_constant=no_constants)


def test_harness_tiny_run_writes_valid_outputs(tmp_path):
    out = tmp_path / "bench"
    r = run_py([os.path.join(ROOT, "benchmarks", "run_all.py"), "--tiny", "--out", str(out)], timeout=1500)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    for stem in ("accuracy", "pareto", "sequences", "claims"):
        assert (out / f"{stem}.json").is_file(), stem
        assert (out / f"{stem}.md").read_text(encoding="utf-8").startswith("# ")
    for png in ("pareto.png", "sequences.png", "claims.png", "accuracy_irradiance.png",
                "accuracy_disk.png", "error_target.png"):     # the last two: their own scripts, run by run_all
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    for stem in ("accuracy_disk", "error_target"):
        _strict_json(out / f"{stem}.json")
        assert (out / f"{stem}.md").read_text(encoding="utf-8").startswith("# ")
    parts = _strict_json(out / "run_all.json")["parts"]
    assert {"accuracy", "pareto", "sequences", "disk", "error_target"} <= set(parts)
    assert all(p["code"] and p["when"] and p["tiny"] for p in parts.values())

    claims = _strict_json(out / "claims.json")["claims"]
    groups = {c["group"] for c in claims}
    assert groups == {"accuracy", "stability", "time"}
    assert all(isinstance(c["pass"], bool) and c["detail"] for c in claims)

    pareto = _strict_json(out / "pareto.json")
    assert pareto["physical_limit"]["stream_from_memory_s"] > 0
    assert {"ours", "ours:pipeline", "median_cut"} <= set(pareto["results"])
    for v in pareto["results"].values():
        assert v["implementation"] and v["implementation"] != "?"

    seq = _strict_json(out / "sequences.json")
    assert {"ours", "paper", "median_cut"} <= set(seq["meta"]["methods"])
    assert "ours" not in seq["meta"]["baselines"] and "paper" in seq["meta"]["baselines"]
    kinds = {v["kind"] for v in seq["sequences"].values()}
    assert kinds == {"pan", "fluorescent flicker"}
    for v in seq["sequences"].values():
        assert "failed" not in v["results"]["ours"], v["results"]["ours"]
    # The README is rewritten only by a full run into docs/benchmarks, never by --tiny.
    assert "results:begin" not in r.stdout

    # The README block names when each part was measured, links the disk-metric and
    # error-target charts, and marks a part measured at other code as stale.
    import importlib
    import sys

    sys.path.insert(0, os.path.join(ROOT, "benchmarks"))
    run_all = importlib.import_module("run_all")
    meta = _strict_json(out / "claims.json")["meta"]
    acc, acc_ns = run_all.load_accuracy(str(out))
    pdoc, seqdoc = run_all.load_pareto(str(out)), run_all.load_sequences(str(out))
    block = run_all.readme_block(claims, pdoc, seqdoc, meta, str(out))
    assert "docs/benchmarks/accuracy_disk.png" in block and "docs/benchmarks/error_target.png" in block
    for part in ("accuracy", "pareto", "sequences", "disk", "error_target"):
        assert f"{part} ({run_all.SCRIPTS.get(part, 'run_all')}): measured in this run" in block, part
    assert "cycles (cycles_shadow.py): **not measured**" in block
    later = run_all.readme_block(claims, pdoc, seqdoc, dict(meta, parts=[], code="other"), str(out))
    assert f"disk (bench_accuracy_disk.py): **stale**: measured {parts['disk']['when']}" in later
