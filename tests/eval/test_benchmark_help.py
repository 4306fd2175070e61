"""Every benchmark script answers --help from the repository root, as its docstring says it is
run (no PYTHONPATH), without running: exit 0, a usage line, and no result file touched."""
import glob
import os
import subprocess
import sys

import pytest

from conftest import ROOT

SCRIPTS = sorted(p for p in glob.glob(os.path.join(ROOT, "benchmarks", "*.py"))
                 if os.path.basename(p) != "common.py")


def _result_files():
    out = {}
    for p in glob.glob(os.path.join(ROOT, "docs", "benchmarks", "*")):
        out[p] = os.stat(p).st_mtime_ns
    return out


@pytest.mark.parametrize("script", SCRIPTS, ids=os.path.basename)
def test_help_runs_nothing(script):
    before = _result_files()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, os.path.relpath(script, ROOT), "--help"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "usage" in r.stdout.lower(), r.stdout[-2000:]
    assert _result_files() == before, "a result file changed on --help"
