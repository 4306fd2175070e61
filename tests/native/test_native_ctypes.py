"""The ctypes binding (what the extension zips ship) passes the tests of the native routines that
the CPython extension passes: the same suites, run with the ctypes binding and a shared library
built by the host compiler first on the path."""
import os
import shutil
import subprocess
import sys

from conftest import ROOT

SUITES = ["core/sampling/test_pixel_pdf.py", "core/temporal/test_temporal_filter.py",
          "core/temporal/test_cluster.py", "core/sampling/test_sampling.py",
          "core/temporal/test_frame_native.py", "core/sampling/test_tracked_native.py",
          "native/test_simd_builds.py"]


def test_native_suites_pass_with_the_ctypes_binding(tmp_path):
    r = subprocess.run(["make", "-s", "-C", os.path.join(ROOT, "native"), "shared"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    shutil.copytree(os.path.join(ROOT, "native", "ctypes", "vem_native"), tmp_path / "vem_native")
    shutil.copy(os.path.join(ROOT, "native", "build-c", "libvem.so"), tmp_path / "vem_native" / "libvem.so")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.path.join(ROOT, "tests"), ROOT]))
    check = subprocess.run([sys.executable, "-c", "import vem_native; print(vem_native.__file__)"],
                           env=env, capture_output=True, text=True)
    assert check.stdout.strip().startswith(str(tmp_path)), check.stdout + check.stderr
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                        "--basetemp=" + str(tmp_path / "pytest"),
                        *[os.path.join(ROOT, "tests", s) for s in SUITES]],
                       env=env, capture_output=True, text=True, timeout=1800, cwd=ROOT)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and " failed" not in r.stdout
