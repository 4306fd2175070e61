"""Builds the extension zip with Blender's tool, installs it with Blender's installer into a
fresh user extension repository, uses it, then disables and removes it: nothing may be left."""
import json
import os
import re
import subprocess
import tempfile

import pytest

from conftest import ROOT, run_py


@pytest.fixture(scope="module")
def extension_zip(tmp_path_factory):
    dist = tmp_path_factory.mktemp("dist")
    r = subprocess.run(["bash", os.path.join(ROOT, "scripts", "build_extension.sh"), str(dist)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "Success" in r.stderr or "complete" in r.stderr
    paths = r.stdout.strip().splitlines()
    platforms = sorted(p.rsplit("-", 1)[-1][:-4] for p in paths)
    assert platforms == ["linux_arm64", "linux_x64", "macos_arm64", "macos_x64", "windows_x64"], paths
    assert all(os.path.isfile(p) for p in paths)
    return next(p for p in paths if p.endswith("-linux_x64.zip"))   # the one this machine runs


def test_install_enable_disable_remove(extension_zip):
    with tempfile.TemporaryDirectory() as user:
        r = run_py([os.path.join(ROOT, "tests", "blender_install_check.py"), extension_zip],
                   env={"BLENDER_USER_RESOURCES": user}, timeout=600)
        line = [l for l in r.stdout.splitlines() if l.startswith("RESULT ")]
        assert line, r.stdout[-3000:] + r.stderr[-3000:]
        res = json.loads(line[0][7:])
    assert res["user_resources"] == user
    assert res["install"] == ["FINISHED"] and res["enabled"]
    assert all(res["classes_registered"].values()), res["classes_registered"]
    assert res["all_classes_registered"] and res["class_count"] >= 10
    assert res["scene_property"] and res["scene_defaults"] == {"light_count": 64}
    # The wheels the manifest names were installed, and the native one is the one that loads.
    for name in ("vem_native", "cv2", "OpenEXR.cpython-311-x86_64-linux-gnu.so", "dask", "distributed"):
        assert name in res["wheels_installed"], res["wheels_installed"]
    with open(os.path.join(ROOT, "native", "include", "vem.h")) as f:     # the version this tree builds
        header = re.search(r'#define VEM_VERSION_STRING "([^"]+)"', f.read()).group(1)
    assert res["native_from_wheel"] == header
    assert res["sample_op"] == ["FINISHED"] and res["lamps"] == 16 and res["lamps_after_shrink"] == 8
    assert res["orphan_lights"] == 0
    assert res["disabled"] and res["classes_left"] == [] and not res["scene_property_left"]
    assert res["handlers_left"] == {} and res["timers_left"] == 0
    assert res["uninstall"] == ["FINISHED"] and not res["package_dir_left"]
    assert res["wheels_left"] == [] and res["modules_left"] == []
