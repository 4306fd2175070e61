"""The command line: the README's main job and ``sample`` write real rigs; errors exit 1."""
import json
import os

import numpy as np

from conftest import run_py
from vem_lights.core.rig import format as rig_format


def test_demo_writes_rig_and_png(tmp_path):
    r = run_py(["-m", "vem_lights", "demo", "--out", str(tmp_path), "--lights", "32"])
    assert r.returncode == 0, r.stderr
    assert f"output folder: {tmp_path}" in r.stdout
    doc, frames = rig_format.read_rig(os.path.join(tmp_path, "lights.json"))
    assert doc["format"] == "vem-lights-rig" and len(frames) == 1
    lights = frames[0][2]
    assert len(lights) == 32 and np.allclose(np.linalg.norm(lights.directions, axis=1), 1)
    png = open(os.path.join(tmp_path, "lights.png"), "rb").read()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000


def test_sample_errors_name_the_file(tmp_path):
    bad = tmp_path / "broken.exr"
    bad.write_bytes(b"v/1\x01garbage")
    r = run_py(["-m", "vem_lights", "sample", str(bad), "--json", str(tmp_path / "o.json")])
    assert r.returncode == 1 and "broken.exr" in r.stderr
    r = run_py(["-m", "vem_lights", "sample", str(tmp_path / "missing.exr"), "--json", str(tmp_path / "o.json")])
    assert r.returncode == 1 and "no such file" in r.stderr
    assert not (tmp_path / "o.json").exists()


def test_sample_refuses_negative_pixels_unless_sanitized(tmp_path):
    from vem_lights.core import paths

    src = paths.bundled_hdri("sunset")  # holds 4 slightly negative channels
    out = tmp_path / "rig.json"
    r = run_py(["-m", "vem_lights", "sample", src, "--lights", "8", "--json", str(out)])
    assert r.returncode == 1 and "negative pixel" in r.stderr
    r = run_py(["-m", "vem_lights", "sample", src, "--lights", "8", "--sanitize", "--json", str(out)])
    assert r.returncode == 0, r.stderr
    assert "sanitized 4 bad channels" in r.stderr
    assert len(json.load(open(out))["frames"][0]["lights"]) == 8
