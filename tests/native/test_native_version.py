"""The native module's version: one number in vem.h that the package (setup.py), the ctypes
binding and vem_lights.core.native agree on, and a stale build (another version) refused at
load with both versions named, the add-on then running on the numpy references as when the
module is missing."""
import os
import re

import pytest

from conftest import ROOT, run_py
from vem_lights.core import native


def header_version():
    with open(os.path.join(ROOT, "native", "include", "vem.h"), encoding="utf-8") as f:
        text = f.read()
    major = int(re.search(r"#define VEM_VERSION_MAJOR (\d+)", text).group(1))
    minor = int(re.search(r"#define VEM_VERSION_MINOR (\d+)", text).group(1))
    string = re.search(r'#define VEM_VERSION_STRING "([^"]+)"', text).group(1)
    return major, minor, string


def test_one_version_everywhere():
    major, minor, string = header_version()
    assert string.split(".")[:2] == [str(major), str(minor)]
    assert native.NATIVE_VERSION == (major, minor)
    with open(os.path.join(ROOT, "native", "ctypes", "vem_native", "__init__.py"), encoding="utf-8") as f:
        assert re.search(r"_API_MAJOR, _API_MINOR = (\d+), (\d+)", f.read()).groups() == (str(major), str(minor))
    with open(os.path.join(ROOT, "native", "setup.py"), encoding="utf-8") as f:
        assert "version=VERSION" in f.read()   # read from vem.h, not written twice


@pytest.mark.skipif(not native.available(), reason="native module not built")
def test_the_built_module_is_the_headers_version():
    assert native.load().version() == header_version()[2]


@pytest.mark.parametrize("found,ok", [("0.4.0", True), ("0.4.7", True), ("0.5.0", True), ("0.3.0", False), ("0.2.0", False),
                                      ("0.1.9", False), ("1.3.0", False), ("", False), ("abc", False),
                                      ("unknown (no version())", False)])
def test_version_rule(found, ok):
    problem = native.version_problem(found, "/x/vem_native.so")
    assert (problem is None) == ok
    if not ok:
        want = "%d.%d" % native.NATIVE_VERSION
        assert f"version {found}," in problem and f"needs {want}.x" in problem
        assert "/x/vem_native.so" in problem and "bootstrap.sh" in problem


STALE = ('def version():\n    return "0.2.0"\n'
         'def simd_best():\n    return 0\n')


@pytest.mark.parametrize("module", [STALE, "x = 1\n"], ids=["old version", "no version()"])
def test_a_stale_build_is_refused_and_sampling_falls_back(tmp_path, module):
    (tmp_path / "vem_native.py").write_text(module)
    code = ("import numpy as np\n"
            "from vem_lights.core import native\n"
            "from vem_lights.core.sampling.sampler import sample_lights\n"
            "from vem_lights.core.sampling.sampler_reference import sample_lights_reference\n"
            "try:\n    native.load(); print('loaded')\n"
            "except ImportError as e:\n    print('refused:', e)\n"
            "m = np.random.default_rng(3).uniform(0, 3, (16, 32, 3)).astype(np.float32)\n"
            "la, lb = sample_lights(m, 8), sample_lights_reference(m, 8)\n"
            "ok, text = native.status()\n"
            "print(native.available(), native.backend(), ok, float(np.abs(la.rgb - lb.rgb).max()))\n"
            "print(text)\n")
    r = run_py(["-c", code], env={"PYTHONPATH": os.pathsep.join([str(tmp_path), ROOT])})
    assert r.returncode == 0, r.stderr
    refused, first, text = r.stdout.strip().splitlines()[-3:]
    assert refused.startswith("refused:") and str(tmp_path / "vem_native.py") in refused
    want = "%d.%d" % native.NATIVE_VERSION
    assert f"needs {want}.x" in refused and ("0.2.0" in refused or "unknown" in refused)
    assert first.split() == ["False", "numpy", "False", "0.0"]
    assert "numpy fallback" in text and f"needs {want}.x" in text
