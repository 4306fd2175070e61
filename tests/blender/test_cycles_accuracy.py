"""Cycles proves the conventions (DESIGN.md): a rig lit with a black world must look like the
world-lit render. Small and noisy here (48×36 px, 32 samples, one HDRI, N = 64) — the study
with more samples and N = 16…256 on three HDRIs is benchmarks/cycles_accuracy.py.

What a wrong convention would do, and why the bounds hold at this noise level:
* direction: the rig turned 180° about Z (the azimuth convention flipped) must differ from the
  world render clearly more than the right rig does (sunset has a strong low sun);
* energy: Σ rig / Σ world within 10 % — a units slip (π, 4π, a missing solid angle) is off by
  a factor ≥ 3; Monte Carlo noise in a sum over ~1,700 pixels is far below 10 %.
"""
import json

from conftest import ROOT, run_py


def test_rig_matches_world_in_cycles(tmp_path):
    out = tmp_path / "acc.json"
    r = run_py([f"{ROOT}/benchmarks/cycles_accuracy.py", "--hdri", "sunset", "--lights", "64",
                "--res", "48", "--samples", "32", "--json", str(out)], timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    res = json.load(open(out))["hdris"]["sunset"]["N"]["64"]
    assert abs(res["ratio"] - 1.0) < 0.10, res
    assert res["flipped_rel_l1"] > 2.0 * res["rel_l1"], res
    assert res["rel_l1_block"] < res["flipped_rel_l1_block"] / 2.0, res
