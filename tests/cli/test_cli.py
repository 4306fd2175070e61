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


def test_sample_repairs_tiny_negatives_and_refuses_only_the_unrepairable(tmp_path, capsys):
    """One pixel policy everywhere: every bundled HDRI samples (a few tiny negatives from its
    compression are repaired and counted); a map with more bad pixels than 1 % is refused naming
    the file, the first bad pixel and --sanitize."""
    from vem_lights.cli import main
    from vem_lights.core import paths

    out = tmp_path / "rig.json"
    for name in paths.BUNDLED_HDRI_NAMES:       # in this process: the verb itself, eight times
        assert main(["sample", paths.bundled_hdri(name), "--lights", "8", "--json", str(out)]) == 0, name
        assert len(json.load(open(out))["frames"][0]["lights"]) == 8
        err = capsys.readouterr().err
        if name == "sunset":
            assert "repaired 4 negative pixels" in err and "sunset" in err
    import OpenEXR

    bad = np.ones((32, 64, 3), np.float32)
    bad[3:10, 5:20] = -1.0                                     # 105 of 2048 pixels: 5 %
    p = str(tmp_path / "neg.exr")
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {"RGB": bad}).write(p)
    r = run_py(["-m", "vem_lights", "sample", p, "--lights", "8", "--json", str(tmp_path / "n.json")])
    assert r.returncode == 1 and "neg.exr" in r.stderr and "row 3, column 5" in r.stderr
    assert "--sanitize" in r.stderr and not (tmp_path / "n.json").exists()
    assert "Traceback" not in r.stderr
    r = run_py(["-m", "vem_lights", "sample", p, "--lights", "8", "--sanitize", "--json", str(tmp_path / "n.json")])
    assert r.returncode == 0 and "repaired 105 negative pixels" in r.stderr


def test_command_runs_from_any_folder(tmp_path):
    """The set-up makes the project importable from the environment: no PYTHONPATH, another cwd."""
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-m", "vem_lights", "--help"], cwd=tmp_path, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0 and "sample" in r.stdout, r.stderr
    exe = os.path.join(os.path.dirname(sys.executable), "vem-lights")
    r = subprocess.run([exe, "sample", "--help"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert r.returncode == 0 and "--lights" in r.stdout, r.stderr


def test_bake_world_options_default_to_settings_and_turn_off():
    """The bake verb's world options take their defaults from DEFAULTS and each turns off alone."""
    from vem_lights.cli import build_parser
    from vem_lights.cli.blender_verbs import _settings
    from vem_lights.core.pipeline.settings import DEFAULTS

    p = build_parser()
    s = _settings(p.parse_args(["bake", "seq/frame.####.exr", "--out", "out.blend"]))
    assert (s.world_map, s.world_map_remapped) == (DEFAULTS.world_map, DEFAULTS.world_map_remapped)
    s = _settings(p.parse_args(["bake", "seq/frame.####.exr", "--out", "out.blend", "--no-world-map-remapped"]))
    assert (s.world_map, s.world_map_remapped) == (DEFAULTS.world_map, False)
    s = _settings(p.parse_args(["bake", "seq/frame.####.exr", "--out", "out.blend", "--no-world-map"]))
    assert (s.world_map, s.world_map_remapped) == (False, DEFAULTS.world_map_remapped)
