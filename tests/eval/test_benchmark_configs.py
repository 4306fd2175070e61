"""The benchmarks build the configurations they name: the paper's is the paper's (not the
default with its options dropped), and a configuration dict that leaves an option out gets the
sampler's own default."""
import os
import sys

from conftest import ROOT
from vem_lights.core.pipeline.settings import DEFAULTS
from vem_lights.core.temporal.temporal_sampler import TemporalSampler

sys.path.insert(0, os.path.join(ROOT, "benchmarks"))


def test_option_defaults_build_the_default_sampler():
    d = TemporalSampler.option_defaults()
    assert d["n"] == DEFAULTS.light_count and d["estimator"] == DEFAULTS.estimator
    assert d["filter"] == DEFAULTS.filter_name() and d["warp"] == DEFAULTS.warp
    n = d.pop("n")
    assert TemporalSampler.from_options(n, **d).config == TemporalSampler().config


def test_sequence_benchmark_runs_the_papers_configuration():
    import bench_sequences

    _, paper, _ = bench_sequences.pipeline_variants()
    assert paper["estimator"] == "paper" and paper["filter"] == "paper" and paper["cluster_q"] is None
    cfg = TemporalSampler.from_options(64, **paper).config
    assert cfg["estimator"] == "paper" and cfg != TemporalSampler().config
    # the sequence's own rate picks the filter of the same family
    assert bench_sequences.filter_for_fps(DEFAULTS.filter_name(), 30.0) == "fir_30fps"
