"""Shared fixtures: paths, the bundled HDRIs (from the bpy wheel), a runner for subprocesses."""
import os
import subprocess
import sys

import pytest

# Tests live in per-domain folders (tests/core/sampling/, tests/blender/, …); the shared helpers
# (conftest, blender_helpers, hide_native) stay here, importable from every folder.
TESTS = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(TESTS)
sys.path.insert(0, ROOT)
sys.path.insert(0, TESTS)


def pytest_configure(config):
    config.addinivalue_line("markers", "needs_native: checks the native binding itself (skipped "
                            "where tests/native/test_native_missing.py runs the suite with vem_native hidden)")
    config.addinivalue_line("markers", "fault: the fault-injection suite (docs/fault-injection.md); "
                                       "run alone with `bash scripts/test.sh -m fault`")


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def bundled_maps():
    """name -> (H, W, 3) float32 map of every bundled HDRI, bad channels zeroed."""
    import numpy as np

    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image

    out = {}
    for name in paths.BUNDLED_HDRI_NAMES:
        a = read_image(paths.bundled_hdri(name))
        a[~np.isfinite(a) | (a < 0)] = 0.0
        out[name] = a
    return out


def run_py(args, env=None, timeout=600, cwd=ROOT):
    """Run the venv's python with args; returns CompletedProcess (text)."""
    e = dict(os.environ)
    e["PYTHONPATH"] = ROOT + os.pathsep + e.get("PYTHONPATH", "")
    if env:
        e.update(env)
    return subprocess.run([sys.executable] + list(args), capture_output=True, text=True,
                          env=e, timeout=timeout, cwd=cwd)

