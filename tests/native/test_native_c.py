"""The standalone C tests, plain and under ASan + UBSan, and a bounded fuzz run (native/Makefile)."""
import fcntl
import os
import shutil
import subprocess

import pytest

from conftest import ROOT

NATIVE = os.path.join(ROOT, "native")


@pytest.mark.parametrize("target", ["test", "sanitize", "fuzz"])
def test_c_suite(target):
    if shutil.which("make") is None or shutil.which("cc") is None:
        pytest.fail("make and a C compiler are required for the native tests")
    os.makedirs(os.path.join(NATIVE, "build-c"), exist_ok=True)
    with open(os.path.join(NATIVE, "build-c", ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # parallel runs share build-c/
        r = subprocess.run(["make", "-s", "-C", NATIVE, target, "FUZZ_RUNS=20000"],
                           capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr
    if target == "fuzz":
        assert "no crash" in r.stdout or "Done" in r.stderr
    else:
        assert " 0 failed" in r.stdout
