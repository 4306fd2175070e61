"""The verbs on inputs a user brings and the repository does not hold: maps of any size and
aspect, half and float EXRs, 8-bit PNG/JPEG, multi-layer renders, very dark, very bright and
all-zero maps; and the mistakes a user makes (an output that cannot be written, options that
are NaN or out of range, a file that is no .blend, a recording whose every frame is bad). Each
valid input works and keeps the map's power; each mistake is one message naming what was wrong,
before any work is done, with no traceback."""
import json
import os

import numpy as np
import pytest

from conftest import run_py

pytestmark = pytest.mark.fault


def write_exr(path, channels, half=False):
    import OpenEXR

    t = np.float16 if half else np.float32
    OpenEXR.File({"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage},
                 {k: np.ascontiguousarray(v, t) for k, v in channels.items()}).write(str(path))


def map_power(rgb):
    """∫ L dω of a lat-long map, per channel (what the lights' rgb must sum to)."""
    from vem_lights.core import envmap

    h, w = rgb.shape[:2]
    omega = envmap.pixel_solid_angles("latlong", w, h)[:, None, None]
    return (rgb.astype(np.float64) * omega).sum(axis=(0, 1))


def rig_power(path):
    ls = json.load(open(path))["frames"][0]["lights"]
    return np.sum([l["rgb"] for l in ls], axis=0), len(ls)


@pytest.fixture(scope="module")
def base(bundled_maps):
    from vem_lights.core.envmap import box_downsample

    return box_downsample(bundled_maps["courtyard"], 8)      # 128×64


def test_sample_keeps_the_power_of_any_map_shape_scale_and_precision(tmp_path, base, capsys):
    """A seeded family: sizes from 1×1 to odd widths, 1-pixel-high and taller-than-wide maps,
    half and float, scaled from 1e-30 to 1e30 (and all zero): every one samples, and the lights
    carry the map's own power (the map as read back, to 1e-9)."""
    import cv2

    from vem_lights.cli import main
    from vem_lights.core.acquisition.open_source import read_image

    seed = 20261218
    rng = np.random.default_rng(seed)
    shapes = [(1, 1), (1, 64), (2, 3), (3, 2), (63, 129), (64, 64), (200, 100)]
    shapes += [(int(rng.integers(1, 90)), int(rng.integers(1, 300))) for _ in range(5)]
    for k, (h, w) in enumerate(shapes):
        scale = float(10.0 ** rng.uniform(-30, 30)) if k % 3 else 1.0
        half = bool(k % 2) and scale == 1.0          # half float holds 6e-5 … 65504
        m = cv2.resize(base, (w, h), interpolation=cv2.INTER_AREA).reshape(h, w, 3) * scale
        p = tmp_path / f"m{k}.exr"
        write_exr(p, {"RGB": m}, half=half)
        out = tmp_path / f"m{k}.json"
        n = int(rng.integers(1, 40))
        assert main(["sample", str(p), "--lights", str(n), "--json", str(out)]) == 0, (seed, h, w)
        got, count = rig_power(out)
        want = map_power(read_image(str(p)))
        assert count >= n, (seed, h, w)
        assert np.allclose(got, want, rtol=1e-9, atol=0), f"seed {seed}: {w}×{h} ×{scale:g}: {got} vs {want}"
    zero = tmp_path / "zero.exr"
    write_exr(zero, {"RGB": np.zeros((32, 64, 3))})
    assert main(["sample", str(zero), "--lights", "8", "--json", str(tmp_path / "z.json")]) == 0
    doc = json.load(open(tmp_path / "z.json"))
    assert doc["frames"][0]["black"] is True
    assert all(l["rgb"] == [0.0, 0.0, 0.0] for l in doc["frames"][0]["lights"])
    capsys.readouterr()


def test_8bit_frames_and_multilayer_renders(tmp_path, base):
    """PNG and JPEG frames are decoded as sRGB (what Blender does with 8-bit images) and keep
    that power; a multi-layer render (Blender's ViewLayer.Combined.R/G/B/A beside depth and
    normals) is read through its Combined layer; a file with two colour layers and no plain
    R,G,B is refused naming both layers."""
    import cv2

    from vem_lights.cli import main
    from vem_lights.core.acquisition.oiio_reader import srgb_to_linear

    code = (np.clip(base / base.max() * 8, 0, 1) ** (1 / 2.2) * 255).astype(np.uint8)
    for ext in ("png", "jpg"):
        p = tmp_path / f"frame.{ext}"
        cv2.imwrite(str(p), code[..., ::-1])
        back = cv2.imread(str(p))[..., ::-1]
        assert main(["sample", str(p), "--lights", "16", "--json", str(tmp_path / f"{ext}.json")]) == 0
        got, _ = rig_power(tmp_path / f"{ext}.json")
        assert np.allclose(got, map_power(srgb_to_linear(back / 255.0)), rtol=1e-6), ext
    layers = {f"ViewLayer.Combined.{c}": base[..., i] for i, c in enumerate("RGB")}
    layers["ViewLayer.Combined.A"] = np.ones(base.shape[:2])
    layers["ViewLayer.Depth.Z"] = np.full(base.shape[:2], 7.0)
    layers.update({f"ViewLayer.Normal.{c}": base[..., i] for i, c in enumerate("XYZ")})
    layers.update({f"ViewLayer.Emit.{c}": base[..., i] * 50 for i, c in enumerate("RGB")})
    write_exr(tmp_path / "render.exr", layers)
    assert main(["sample", str(tmp_path / "render.exr"), "--lights", "16", "--json", str(tmp_path / "r.json")]) == 0
    got, _ = rig_power(tmp_path / "r.json")
    assert np.allclose(got, map_power(base), rtol=1e-6)
    write_exr(tmp_path / "two.exr", {f"{l}.{c}": base[..., i] for l in ("diffuse", "specular")
                                     for i, c in enumerate("RGB")})
    r = run_py(["-m", "vem_lights", "sample", str(tmp_path / "two.exr"), "--json", str(tmp_path / "t.json")])
    assert r.returncode == 1 and "two.exr" in r.stderr and "diffuse, specular" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "t.json").exists()


def test_an_output_that_cannot_be_written_is_named_before_any_frame_is_read(tmp_path, base):
    """sample and rig with --json under a file, on a folder, or into a read-only folder: one
    message naming the path, before the first frame is read (rig would otherwise sample the
    whole recording and lose it at the end)."""
    seq = tmp_path / "seq"
    seq.mkdir()
    for n in range(1, 4):
        write_exr(seq / f"shot.{n:04d}.exr", {"RGB": np.roll(base, n, axis=1)})
    write_exr(seq / "shot.0002.exr".replace("0002", "0009"), {"RGB": base})    # a gap 4–8
    (tmp_path / "blocker").write_text("x")
    readonly = tmp_path / "readonly"
    readonly.mkdir()
    readonly.chmod(0o555)
    targets = {str(tmp_path / "blocker" / "x.json"): "blocker", str(tmp_path): "is a folder"}
    if os.geteuid() != 0:            # root writes anywhere
        targets[str(readonly / "x.json")] = "readonly: not writable"
    for target, named in targets.items():
        for verb, src in (("rig", str(seq)), ("sample", str(seq / "shot.0001.exr"))):
            r = run_py(["-m", "vem_lights", verb, src, "--lights", "4", "--json", target])
            assert r.returncode == 1 and named in r.stderr, (verb, target, r.stderr)
            assert "Traceback" not in r.stderr and "missing" not in r.stderr, (verb, r.stderr)
    assert sorted(os.listdir(tmp_path / "seq")) == [f"shot.{n:04d}.exr" for n in (1, 2, 3, 9)]


def test_rig_of_a_recording_whose_every_frame_fails_is_an_error(tmp_path):
    """Like a bake: a recording with no usable frame writes no rig of held black frames."""
    seq = tmp_path / "seq"
    seq.mkdir()
    for n in range(1, 4):
        (seq / f"shot.{n:04d}.exr").write_bytes(b"\x76\x2f\x31\x01" + b"\0" * 40)
    out = tmp_path / "rig.json"
    r = run_py(["-m", "vem_lights", "rig", str(seq), "--lights", "4", "--json", str(out)])
    assert r.returncode == 1 and "every one of the 3 frames failed" in r.stderr, r.stderr
    assert "shot.0001.exr" in r.stderr and not out.exists() and "Traceback" not in r.stderr


BAD_BAKE_OPTIONS = [
    ("--scene-fps", "0"), ("--scene-fps", "-5"), ("--scene-fps", "nan"), ("--intensity", "nan"),
    ("--intensity", "-1"), ("--rotation", "inf"), ("--time-offset", "nan"), ("--start", "-5"),
    ("--frames", "0"), ("--frames", "-3"), ("--lights", "4064"), ("--fps", "inf"),
]


@pytest.mark.parametrize("flag,value", BAD_BAKE_OPTIONS)
def test_bake_options_that_are_nan_or_out_of_range_are_usage_errors(flag, value, capsys):
    """Each is refused when the command line is read (exit 2, naming the option), so nothing is
    opened, sampled or written: before, --scene-fps 0 was ignored, -5 baked at 1 fps, NaN
    intensity baked NaN strengths, --start -5 baked from 0."""
    from vem_lights.cli import build_parser

    with pytest.raises(SystemExit) as exc:
        build_parser().parse_args(["bake", "shot.####.exr", "--out", "x.blend", flag, value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"argument {flag}" in err and value in err, err


def test_render_names_a_bad_range_and_a_file_that_is_no_blend(tmp_path):
    """render and bake --template on a rig JSON, a truncated .blend and a reversed frame range:
    one message each, no traceback (before: Blender's RuntimeError; a reversed range rendered
    nothing and exited 0)."""
    good = tmp_path / "good.json"
    good.write_text("{}")
    trunc = tmp_path / "trunc.blend"
    trunc.write_bytes(b"BLENDER-v500" + b"\0" * 200)
    for blend, named in ((good, "good.json: not a readable .blend"), (trunc, "trunc.blend: not a readable .blend")):
        r = run_py(["-m", "vem_lights", "render", str(blend), "--out", str(tmp_path / "f"), "--frames", "1",
                    "--engine", "workbench"])
        assert r.returncode == 1 and named in r.stderr and "Traceback" not in r.stderr, r.stderr
        r = run_py(["-m", "vem_lights", "bake", str(tmp_path / "none.json"), "--template", str(blend),
                    "--out", str(tmp_path / "o.blend")])
        assert r.returncode == 1 and f"--template {blend}: not a readable .blend" in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
    r = run_py(["-m", "vem_lights", "render", str(trunc), "--out", str(tmp_path / "f"), "--frames", "3-1"])
    assert r.returncode == 1 and "--frames '3-1'" in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert not (tmp_path / "f").exists() and not (tmp_path / "o.blend").exists()


def test_a_time_offset_that_shows_none_of_the_recording_is_named_before_sampling(tmp_path, base):
    """--time-offset past the recording's end, or so negative that the recording would start
    after Blender's last frame (1048574): one error naming the offset and the recording's
    length, before the first frame is sampled (before: a bake of keys no scene frame shows,
    'scene frames 1–1' or 1–1048574, with one light held for ever). An offset within it bakes."""
    seq = tmp_path / "seq"
    seq.mkdir()
    for n in range(1, 7):
        write_exr(seq / f"shot.{n:04d}.exr", {"RGB": np.roll(base, n, axis=1)})
    spec = str(seq / "shot.####.exr")
    for opts, named in ((["--time-offset", "1e6"], "the recording (6 frames, 0.2 s) ends before scene frame 1"),
                        (["--time-offset", "0.25"], "the recording (6 frames, 0.2 s) ends before scene frame 1"),
                        (["--scene-fps", "1000", "--time-offset=-2000"], "after Blender's last frame 1048574")):
        r = run_py(["-m", "vem_lights", "bake", spec, "--lights", "4", "--out", str(tmp_path / "o.blend")] + opts)
        assert r.returncode == 1 and named in r.stderr, (opts, r.stderr)
        assert "sampling [" not in r.stderr and "Traceback" not in r.stderr and not (tmp_path / "o.blend").exists()
    r = run_py(["-m", "vem_lights", "bake", spec, "--lights", "4", "--time-offset", "0.1", "--out", str(tmp_path / "o.blend")])
    assert r.returncode == 0 and (tmp_path / "o.blend").exists(), r.stderr


def test_rig_of_an_image_list_goes_through_the_camera_preset(tmp_path, base, bundled_maps):
    """`rig a.exr b.exr --calibration PRESET` remaps each image as a sequence's frames are (it
    ignored the preset before); an image of another camera is named."""
    from vem_eval import synthetic
    from vem_lights.core.calibration.camera_preset import load_preset
    from vem_lights.core.envmap import box_downsample

    preset = load_preset("mirror_ball_1024")
    rays, ok = synthetic.rays_mirror_ball(1024, 1024, 511.5, 511.5, 500.0, 1)
    room = box_downsample(bundled_maps["interior"], 2)
    balls = []
    for k in range(2):
        p = tmp_path / f"ball_{'ab'[k]}.exr"
        write_exr(p, {"RGB": synthetic.render_probe(np.roll(room, 8 * k, axis=1), rays, ok, ss=1,
                                                   orientation=preset.orientation)})
        balls.append(str(p))
    seq = tmp_path / "seq"
    seq.mkdir()
    for k, b in enumerate(balls):
        os.link(b, seq / f"ball.{k + 1:04d}.exr")
    r1 = run_py(["-m", "vem_lights", "rig", *balls, "--calibration", "mirror_ball_1024", "--lights", "8",
                 "--json", str(tmp_path / "list.json")])
    r2 = run_py(["-m", "vem_lights", "rig", str(seq), "--calibration", "mirror_ball_1024", "--lights", "8",
                 "--json", str(tmp_path / "seq.json")])
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    a, b = (json.load(open(tmp_path / f))["frames"] for f in ("list.json", "seq.json"))
    assert [[l["rgb"] for l in f["lights"]] for f in a] == [[l["rgb"] for l in f["lights"]] for f in b]
    write_exr(tmp_path / "latlong.exr", {"RGB": base})
    r = run_py(["-m", "vem_lights", "rig", balls[0], str(tmp_path / "latlong.exr"), "--calibration",
                "mirror_ball_1024", "--lights", "8", "--json", str(tmp_path / "mixed.json")])
    assert r.returncode == 0 and "latlong.exr: shape (64, 128, 3) does not match" in r.stderr, r.stderr


def test_bake_option_defaults_are_the_settings_defaults():
    """One product: what `bake` runs with nothing given is core/pipeline/settings.DEFAULTS, the
    panel's and the Python API's, field by field (the interpolation was a literal before)."""
    from vem_lights.cli import build_parser
    from vem_lights.cli.blender_verbs import _settings
    from vem_lights.core.pipeline.settings import DEFAULTS

    args = build_parser().parse_args(["bake", "shot.####.exr", "--out", "x.blend"])
    s = _settings(args)
    for name in ("light_count", "projection", "warp", "estimator", "fir_preset", "sun_extraction",
                 "cluster_budget", "source_fps", "calibration", "intensity_scale", "rotation_offset",
                 "shadow_count", "time_offset", "compensate_delay", "bake_resume", "interpolation",
                 "world_map", "world_map_remapped", "light_count_mode", "error_target_pct"):
        assert getattr(s, name) == getattr(DEFAULTS, name), name
