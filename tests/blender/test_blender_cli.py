"""Headless commands: ``python -m vem_lights bake|render`` on the bpy module, the same through
``blender -b -P vem_lights/__main__.py -- …`` argument handling, errors and exit codes."""
import os

import numpy as np
import pytest

from conftest import ROOT, run_py


@pytest.fixture(scope="module")
def seq(tmp_path_factory, bundled_maps):
    import OpenImageIO as oiio

    from vem_lights.core.envmap import box_downsample

    d = tmp_path_factory.mktemp("cliseq")
    base = box_downsample(bundled_maps["courtyard"], 16)
    for i in range(5):
        m = np.ascontiguousarray(np.roll(base, 4 * i, axis=1))
        p = str(d / f"take_{i:03d}.exr")
        o = oiio.ImageOutput.create(p)
        o.open(p, oiio.ImageSpec(m.shape[1], m.shape[0], 3, oiio.FLOAT))
        o.write_image(m)
        o.close()
    return d


def test_bake_then_render(seq, tmp_path):
    blend = str(tmp_path / "take.blend")
    r = run_py(["-m", "vem_lights", "bake", str(seq / "take_###.exr"), "--lights", "8", "--fps", "25",
                "--scene-fps", "25", "--out", blend])
    assert r.returncode == 0, r.stderr
    assert "baked 5 frames × 8 lights" in r.stdout and f"wrote {blend}" in r.stdout
    assert "sampling [" in r.stderr and "5/5" in r.stderr, "a progress bar on stderr"
    assert sorted(os.listdir(tmp_path)) == ["take.blend"]
    out = str(tmp_path / "frames")
    r = run_py(["-m", "vem_lights", "render", blend, "--out", out, "--frames", "1,3-4", "--res", "32x24",
                "--samples", "2"])
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == ["frame_00001.png", "frame_00003.png", "frame_00004.png"]
    from vem_lights.core.acquisition.open_source import read_image

    img = read_image(os.path.join(out, "frame_00003.png"))
    assert img.shape == (24, 32, 3) and img.mean() > 0.02, "the rig lights the set"
    # The add-on's own engine, enabled by the verb itself.
    r = run_py(["-m", "vem_lights", "render", blend, "--out", out, "--frames", "2", "--res", "32x24",
                "--engine", "vem_preview"])
    assert r.returncode == 0 and os.path.exists(os.path.join(out, "frame_00002.png")), r.stderr
    # An output folder that cannot be made: one error naming it, no traceback.
    (tmp_path / "f").write_text("x")
    r = run_py(["-m", "vem_lights", "render", blend, "--out", str(tmp_path / "f" / "frames"), "--frames", "1"])
    assert r.returncode == 1 and "f/frames: not writable" in r.stderr and "Traceback" not in r.stderr


def test_bad_frames_strict_and_errors(seq, tmp_path):
    (seq / "take_002.exr").rename(tmp_path / "keep.exr")
    (seq / "take_002.exr").write_bytes(b"truncated")
    try:
        blend = str(tmp_path / "b.blend")
        r = run_py(["-m", "vem_lights", "bake", str(seq), "--lights", "4", "--out", blend, "--strict"])
        assert r.returncode == 3, r.stderr
        assert "take_002.exr" in r.stderr and "held the previous frame" in r.stderr
        assert os.path.exists(blend), "a bad frame never loses the bake"
    finally:
        os.replace(tmp_path / "keep.exr", seq / "take_002.exr")
    r = run_py(["-m", "vem_lights", "bake", str(tmp_path / "none_####.exr"), "--out", str(tmp_path / "x.blend")])
    assert r.returncode == 1 and "none_####.exr" in r.stderr and "error" in r.stderr
    r = run_py(["-m", "vem_lights", "bake", str(seq), "--out", str(tmp_path / "x.json")])
    assert r.returncode == 1 and "must be a .blend" in r.stderr
    r = run_py(["-m", "vem_lights", "render", str(tmp_path / "missing.blend"), "--out", str(tmp_path)])
    assert r.returncode == 1 and "no such file" in r.stderr
    r = run_py(["-m", "vem_lights", "bake"])
    assert r.returncode == 2


def test_blender_dash_p_argument_handling(seq, tmp_path):
    """``blender -b -P vem_lights/__main__.py -- bake …``: Blender passes its own argv; the
    script must use what follows ``--`` and exit with the command's code."""
    blend = str(tmp_path / "p.blend")
    code = ("import sys, runpy, bpy\n"
            f"sys.argv = ['blender', '-b', '-P', {os.path.join(ROOT, 'vem_lights', '__main__.py')!r}, '--', "
            f"'bake', {str(seq)!r}, '--lights', '4', '--out', {blend!r}]\n"
            f"runpy.run_path({os.path.join(ROOT, 'vem_lights', '__main__.py')!r}, run_name='__main__')\n")
    r = run_py(["-c", code])
    assert r.returncode == 0, r.stderr
    assert os.path.exists(blend) and "baked 5 frames × 4 lights" in r.stdout
    code_bad = code.replace(f"{blend!r}", repr(str(tmp_path / "p.txt")))
    r = run_py(["-c", code_bad])
    assert r.returncode == 1 and "must be a .blend" in r.stderr
