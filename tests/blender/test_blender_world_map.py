"""The world shows the map the lamps describe (blender/world_map.py), read back from renders.

Every frame of a synthetic recording is dim noise with one bright marker whose column says
which frame it is (column 2 + 2k for position k). Bake: Cycles renders the world through an
equirectangular camera at scene frames where the lamps' keys sit, and the marker found there
must be the capture the lamps describe: output step k − the filter's delay (4 frames for the
25 fps FIR), a missing and a corrupt file showing the last good map, as the lamps hold it.
Live: the world image's pixels and the VEM Preview's background after each lamp update are the
map of the frame those lamps describe.
"""
import os
import textwrap

import numpy as np
import pytest

from blender_helpers import run_blender

W, H = 32, 16
FRAMES = 12
ROW = 6


def marker_map(k, seed=0):
    rng = np.random.default_rng(seed * 1000 + k)
    m = rng.uniform(0.05, 0.15, (H, W, 3)).astype(np.float32)
    m[ROW, 2 + 2 * k] = (60.0, 50.0, 40.0)
    return m


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    """shot.0001–0012.exr; position 5 (shot.0006) missing, position 7 (shot.0008) corrupt."""
    import OpenImageIO as oiio

    d = tmp_path_factory.mktemp("worldseq")
    for k in range(FRAMES):
        if k == 5:
            continue
        p = str(d / f"shot.{k + 1:04d}.exr")
        if k == 7:
            open(p, "wb").write(b"not an exr")
            continue
        o = oiio.ImageOutput.create(p)
        o.open(p, oiio.ImageSpec(W, H, 3, oiio.FLOAT))
        o.write_image(marker_map(k))
        o.close()
    return str(d / "shot.####.exr")


RENDER = """
import math
import OpenImageIO as oiio
def pano_setup(sc, out_dir):
    for o in [o for o in sc.objects if o.type == "MESH"]:    # the startup cube would hide the world
        bpy.data.objects.remove(o)
    # one texel per pixel, so the marker stays one bright pixel
    sc.world.node_tree.nodes["VEM Environment"].interpolation = "Closest"
    cam = bpy.data.objects.new("pano", bpy.data.cameras.new("pano"))
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.data.type = "PANO"
    cam.data.panorama_type = "EQUIRECTANGULAR"
    cam.rotation_euler = (math.pi / 2, 0.0, -math.pi / 2)     # the image centre faces +X
    sc.render.engine = "CYCLES"
    sc.cycles.samples = 1
    sc.cycles.device = "CPU"
    sc.cycles.pixel_filter_type = "BOX"
    sc.cycles.use_denoising = False          # the denoiser would take the marker for a firefly
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = %d, %d, 100
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.render.film_transparent = False
    sc.render.filepath = os.path.join(out_dir, "r.exr")
def marker_at(sc, f):
    sc.frame_set(f)
    bpy.ops.render.render(write_still=True)
    i = oiio.ImageInput.open(sc.render.filepath)
    r = np.asarray(i.read_image(0, 0, 0, 3, oiio.FLOAT)).reshape(%d, %d, 3)
    i.close()
    y, x = np.unravel_index(np.argmax(r[..., 0]), r.shape[:2])
    return [int(y), int(x), float(r[y, x, 0])]
""" % (W, H, H, W)


@pytest.mark.parametrize("scene_fps,compensate,checks", [
    # 25 fps scene = 25 fps recording, delay compensated: output step k is keyed at scene frame
    # 1 + k − 4 and describes capture k − 4, so frame f shows capture f − 1 (5 → the held 4, 7 → 6)
    (25, True, {1: 0, 4: 3, 6: 4, 8: 6}),
    # 50 fps scene, no compensation: frame f shows output p = (f − 1)/2, describing capture p − 4
    # (before the filter primes: capture 0); 14 → p 6.5 → capture 3 (nearest), 19 → 5 (held 4)
    (50, False, {9: 0, 14: 3, 19: 4, 23: 6}),
])
def test_bake_world_plays_the_frames_the_lamps_describe(recording, tmp_path, scene_fps, compensate, checks):
    res = run_blender(RENDER + textwrap.dedent(f"""
    from vem_lights.blender import keyframes
    sc = bpy.context.scene
    sc.render.fps, sc.render.fps_base = {scene_fps}, 1.0
    s = sc.vem_lights
    s.source_kind = "SEQUENCE"; s.source_path = {recording!r}; s.light_count = 8; s.source_fps = 25.0
    s.compensate_delay = {compensate}
    ret = bpy.ops.vem.bake()
    act = bpy.data.actions["VEM Rig"]
    pano_setup(sc, {str(tmp_path)!r})
    env = sc.world.node_tree.nodes["VEM Environment"]
    vis = sc.world.cycles_visibility
    out = {{"ret": sorted(ret), "delay": act["vem_delay_frames"], "report": s.last_report,
           "range": [sc.frame_start, sc.frame_end], "image": env.image.source,
           "vis": [vis.camera, vis.diffuse, vis.glossy, vis.scatter],
           "markers": {{f: marker_at(sc, f) for f in {sorted(checks)!r}}},
           "files": sorted(os.listdir(os.path.dirname({recording!r})))}}
    done(out)
    """), timeout=600)
    assert res["ret"] == ["FINISHED"] and res["delay"] == 4.0 and res["image"] == "SEQUENCE"
    assert "world plays shot." in res["report"] and "2 bad frames held" in res["report"], res["report"]
    assert res["vis"] == [True, False, False, False], "the world lights nothing: the lamps do"
    for f, want in checks.items():
        y, x, v = res["markers"][str(f)]
        assert (y, x) == (ROW, 2 + 2 * want) and v > 30, f"scene frame {f}: marker at {(y, x)}, capture {want} expected"
    assert len(res["files"]) == FRAMES - 1, "nothing written beside the footage"


def test_bake_world_follows_rotation_and_can_be_left_alone(recording, tmp_path):
    """The lamps' Rotation turns the world with them (a quarter turn moves the marker by a
    quarter of the width); World Shows the Map off leaves the user's world as it was."""
    res = run_blender(RENDER + textwrap.dedent(f"""
    sc = bpy.context.scene
    sc.render.fps = 25
    s = sc.vem_lights
    s.source_kind = "SEQUENCE"; s.source_path = {recording!r}; s.light_count = 8; s.source_fps = 25.0
    s.rotation_offset = math.pi / 2
    bpy.ops.vem.bake()
    pano_setup(sc, {str(tmp_path)!r})
    turned = marker_at(sc, 1)
    user = bpy.data.worlds.new("user"); sc.world = user
    s.world_map = False
    bpy.ops.vem.bake()
    done({{"turned": turned, "user_world": sc.world.name, "nodes": user.node_tree.nodes.get("VEM Environment") is None}})
    """), timeout=600)
    # azimuth φ sits at column u = 0.5 − φ/2π: +90° moves the marker W/4 columns to the left
    assert res["turned"][:2] == [ROW, (2 - W // 4) % W] and res["turned"][2] > 30
    assert res["user_world"] == "user" and res["nodes"] is True


def test_live_world_and_preview_background_show_the_delayed_map(tmp_path):
    """Live mode with the default pipeline (FIR for 25 fps: 4 frames delay) fed marker maps one
    at a time, one of them a frame the device could not deliver (Frame.skip): after each lamp
    update the world image holds the map of the delivered frame 4 back (the first while the
    filter primes), the skipped one neither shown nor counted, as the lamps skip it; a VEM
    Preview render's background is that map (the same render with the map loaded as a plain
    image) and not the newest one."""
    maps = [marker_map(k, seed=3) for k in range(11)]
    np.save(str(tmp_path / "maps.npy"), np.stack(maps))
    res = run_blender(f"""
    import math, queue, time
    from vem_lights.blender import live, settings, world_map
    from vem_lights.core.acquisition.frame import Frame, skipped
    import OpenImageIO as oiio
    maps = np.load({str(tmp_path / "maps.npy")!r})
    sc = bpy.context.scene
    for o in [o for o in sc.objects if o.type == "MESH"]:
        bpy.data.objects.remove(o)
    q = queue.Queue()
    class Dev:
        def __iter__(self):
            while True:
                try:
                    item = q.get(timeout=0.05)
                except queue.Empty:
                    yield None
                    continue
                yield item
        def close(self):
            pass
    s = settings.from_scene(sc); s.light_count = 8; s.source_fps = 25.0
    live.start(sc, s, opener=Dev)
    sess = live._session
    def pump_until_shown(n, seconds=20.0):
        t_end = time.monotonic() + seconds
        while sess.shown < n and time.monotonic() < t_end:
            live._timer(); time.sleep(0.005)
        return sess.shown >= n
    img = None
    shown, buf = [], np.empty(16 * 32 * 4, np.float32)
    delivered = 0
    for k in range(len(maps)):
        if k == 6:                      # the device could not deliver this one
            q.put(skipped(k, 0.04 * k, "unreadable", f"frame {{k}}: truncated"))
            continue
        q.put(Frame(k, 0.04 * k, maps[k].copy(), {{"host_time": time.monotonic()}}))
        delivered += 1
        assert pump_until_shown(delivered), f"frame {{k}} never reached the lamps"
        img = bpy.data.images[world_map.LIVE_IMAGE]
        img.pixels.foreach_get(buf)
        px = buf.reshape(16, 32, 4)[::-1, :, :3]
        shown.append([int(np.argmin([np.abs(px - m).max() for m in maps])),
                      float(min(np.abs(px - m).max() for m in maps)), sess.world.shown])
    bad = sess.capture.bad_frames
    env = sc.world.node_tree.nodes["VEM Environment"]
    # The preview: a camera looking up and around, world opaque.
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    sc.collection.objects.link(cam); sc.camera = cam
    cam.data.lens = 12.0
    cam.rotation_euler = (1.2, 0.0, 0.4)
    sc.render.engine = "VEM_PREVIEW"
    sc.render.resolution_x, sc.render.resolution_y, sc.render.resolution_percentage = 64, 48, 100
    sc.render.film_transparent = False
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.image_settings.color_depth = "32"
    sc.vem_preview.tonemap_final = False
    def render(name):
        sc.render.filepath = os.path.join({str(tmp_path)!r}, name + ".exr")
        bpy.ops.render.render(write_still=True)
        i = oiio.ImageInput.open(sc.render.filepath)
        r = np.asarray(i.read_image(0, 0, 0, 3, oiio.FLOAT)).reshape(48, 64, 3); i.close()
        return r
    live_bg = render("live")
    # the map the last lights describe, and the newest one, as plain images in the same node
    def as_image(m, name):
        im = bpy.data.images.new(name, 32, 16, float_buffer=True)
        a = np.ones((16, 32, 4), np.float32); a[..., :3] = m[::-1]
        im.pixels.foreach_set(a.ravel())
        return im
    live_img = env.image
    env.image = as_image(maps[shown[-1][2] + (1 if shown[-1][2] >= 6 else 0)], "expected")
    ref_bg = render("expected")
    env.image = as_image(maps[-1], "newest")
    new_bg = render("newest")
    live.stop()
    done({{"shown": shown, "bad": bad, "vis": [sc.world.cycles_visibility.camera, sc.world.cycles_visibility.diffuse],
          "live_vs_expected": float(np.abs(live_bg - ref_bg).max()),
          "live_vs_newest": float(np.abs(live_bg - new_bg).max()),
          "bg_mean": float(live_bg.mean()), "same_image_kept": live_img.name == world_map.LIVE_IMAGE}})
    """, timeout=600)
    # delivered frames: 0..5, 7..10 (frame 6 skipped); the j-th delivered shows delivered j − 4
    delivered = [k for k in range(11) if k != 6]
    for j, (got, err, frame) in enumerate(res["shown"]):
        want = delivered[max(j - 4, 0)]
        assert got == want and err == 0.0 and frame == max(j - 4, 0), \
            f"lamp update {j}: the world shows map {got} (err {err}), map {want} expected"
    assert res["bad"] == 1
    assert res["vis"] == [True, False]
    assert res["bg_mean"] > 0.02
    assert res["live_vs_expected"] <= 1e-6, "the preview's background is the live map"
    assert res["live_vs_newest"] > 1e-2, "and not the newest map"


@pytest.fixture(scope="module")
def movie(tmp_path_factory):
    """12 frames, lossless (FFV1), the marker as in the sequence, 8-bit."""
    import cv2

    path = str(tmp_path_factory.mktemp("worldmovie") / "probe.mkv")
    w = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"FFV1"), 25.0, (W, H))
    for k in range(FRAMES):
        m = np.full((H, W, 3), 30, np.uint8)
        m[ROW, 2 + 2 * k] = 255
        w.write(m)
    w.release()
    return path


def test_bake_world_plays_a_movie(movie, tmp_path):
    """A video recording plays as a Blender movie, frame-matched the same way (the first frame
    of a movie is its number 1)."""
    checks = {1: 0, 5: 4, 8: 7}
    res = run_blender(RENDER + textwrap.dedent(f"""
    sc = bpy.context.scene
    sc.render.fps = 25
    s = sc.vem_lights
    s.source_kind = "SEQUENCE"; s.source_path = {movie!r}; s.light_count = 8
    ret = bpy.ops.vem.bake()
    pano_setup(sc, {str(tmp_path)!r})
    done({{"ret": sorted(ret), "report": s.last_report,
          "image": sc.world.node_tree.nodes["VEM Environment"].image.source,
          "markers": {{f: marker_at(sc, f) for f in {sorted(checks)!r}}}}})
    """), timeout=600)
    assert res["ret"] == ["FINISHED"] and res["image"] == "MOVIE" and "world plays probe.mkv" in res["report"]
    for f, want in checks.items():
        y, x, v = res["markers"][str(f)]
        assert (y, x) == (ROW, 2 + 2 * want) and v > 0.5, f"scene frame {f}: marker at {(y, x)}, capture {want} expected"


def test_bake_from_inside_the_recording(recording, tmp_path):
    """A bake that starts at position 3 (the filter primed on the frames before it): scene frame
    f shows position 3 + f − 1, the missing and the corrupt file held as before."""
    checks = {1: 3, 3: 4, 5: 6}
    res = run_blender(RENDER + textwrap.dedent(f"""
    from vem_lights.blender import bake, settings
    from vem_lights.core.pipeline.build import make_pipeline
    sc = bpy.context.scene
    sc.render.fps = 25
    s = settings.from_scene(sc)
    s.source_kind = "SEQUENCE"; s.source_path = {recording!r}; s.light_count = 8
    job = bake.make_job(make_pipeline(s), s, start=3)
    job.run()
    rep = bake.finish(sc, job, s)
    pano_setup(sc, {str(tmp_path)!r})
    done({{"world": rep["world"], "markers": {{f: marker_at(sc, f) for f in {sorted(checks)!r}}}}})
    """), timeout=600)
    assert "2 bad frames held" in res["world"], res["world"]
    for f, want in checks.items():
        y, x, v = res["markers"][str(f)]
        assert (y, x) == (ROW, 2 + 2 * want) and v > 30, f"scene frame {f}: marker at {(y, x)}, capture {want} expected"


@pytest.fixture(scope="module")
def polar_recording(tmp_path_factory):
    """pole.0001–0012.exr: polar hemispheres (W × W/4, zenith row first), the marker of frame k
    in column 2 + 2k of row 3."""
    import OpenImageIO as oiio

    d = tmp_path_factory.mktemp("worldpolar")
    for k in range(FRAMES):
        rng = np.random.default_rng(k)
        m = rng.uniform(0.05, 0.15, (W // 4, W, 3)).astype(np.float32)
        m[3, 2 + 2 * k] = (60.0, 50.0, 40.0)
        p = str(d / f"pole.{k + 1:04d}.exr")
        o = oiio.ImageOutput.create(p)
        o.open(p, oiio.ImageSpec(W, W // 4, 3, oiio.FLOAT))
        o.write_image(m)
        o.close()
    return str(d / "pole.####.exr")


def test_bake_world_plays_remapped_polar_maps(polar_recording, tmp_path):
    """A polar-hemisphere recording is not a lat-long map: the bake writes the maps the world
    shows (half EXR, the hemisphere on top of a black lower half) beside the saved .blend, the
    world plays them frame-matched as a plain sequence (25 fps, delay compensated: frame f shows
    capture f − 1; the range ends at 8: 12 frames less the delay), and a second bake reuses the files."""
    checks = {1: 0, 4: 3, 8: 7}
    blend = str(tmp_path / "shot.blend")
    res = run_blender(RENDER + textwrap.dedent(f"""
    sc = bpy.context.scene
    sc.render.fps = 25
    bpy.ops.wm.save_as_mainfile(filepath={blend!r})
    sc = bpy.context.scene
    s = sc.vem_lights
    s.source_kind = "SEQUENCE"; s.source_path = {polar_recording!r}; s.light_count = 8
    s.projection = "polar_hemi"
    ret = bpy.ops.vem.bake()
    first = s.last_report
    ret2 = bpy.ops.vem.bake()
    env = sc.world.node_tree.nodes["VEM Environment"]
    img = env.image
    pano_setup(sc, {str(tmp_path)!r})
    folder = os.path.join({str(tmp_path)!r}, "vem_world_maps")
    sub = os.listdir(folder)
    listed = sorted(os.listdir(os.path.join(folder, sub[0])))
    files = [f for f in listed if f != "source.json"]
    i = oiio.ImageInput.open(os.path.join(folder, sub[0], files[0]))
    spec = i.spec(); i.close()
    done({{"ret": sorted(ret) + sorted(ret2), "first": first, "second": s.last_report,
          "image": [img.source, bpy.path.abspath(img.filepath)], "sub": sub, "files": files,
          "manifest": "source.json" in listed,
          "spec": [spec.width, spec.height, str(spec.format)],
          "markers": {{f: marker_at(sc, f) for f in {sorted(checks)!r}}}}})
    """), timeout=600)
    assert res["ret"] == ["FINISHED", "FINISHED"] and res["image"][0] == "SEQUENCE"
    assert len(res["sub"]) == 1 and res["image"][1].startswith(str(tmp_path / "vem_world_maps"))
    assert res["spec"] == [W, W // 2, "half"]
    print(res["first"], "|", res["second"])
    assert "remapped maps in" in res["first"] and "0 written" in res["second"], res["second"]
    assert all(f.startswith("map.") and f.endswith(".exr") for f in res["files"]) and res["manifest"]
    for f, want in checks.items():
        y, x, v = res["markers"][str(f)]
        assert (y, x) == (3, 2 + 2 * want) and v > 30, f"scene frame {f}: marker at {(y, x)}, capture {want} expected"


def test_bake_world_plays_remapped_fisheye_maps(tmp_path):
    """A camera-calibrated recording (a 64×64 equidistant 185° fisheye preset, the marker of
    frame k at pixel column 8 + 2k): the world at scene frame f shows the sampler's own map of
    capture f − 1 (the camera image through the preset's remap table, as the lamps saw it),
    read back from a Cycles render at the map's size, its brightest pixel where the map's is."""
    import json

    import OpenImageIO as oiio

    doc = json.load(open(os.path.join(os.path.dirname(__file__), "..", "..", "presets", "cameras",
                                      "generic_fisheye_185_1920x1080.json")))
    r = 32.0
    doc["geometry"].update(image_size=[64, 64], f=r / np.radians(92.5), fy=r / np.radians(92.5), cx=31.5, cy=31.5)
    doc["name"] = "fisheye_64"
    preset = str(tmp_path / "fisheye_64.json")
    json.dump(doc, open(preset, "w"))
    d = tmp_path / "fish"
    d.mkdir()
    for k in range(FRAMES):
        m = np.random.default_rng(k).uniform(0.05, 0.15, (64, 64, 3)).astype(np.float32)
        m[30:32, 8 + 2 * k:10 + 2 * k] = (60.0, 50.0, 40.0)
        p = str(d / f"fish.{k + 1:04d}.exr")
        o = oiio.ImageOutput.create(p)
        o.open(p, oiio.ImageSpec(64, 64, 3, oiio.FLOAT))
        o.write_image(m)
        o.close()
    checks = {1: 0, 4: 3, 8: 7}
    res = run_blender(RENDER.replace("= %d, %d, 100" % (W, H), "= 512, 256, 100")
                      .replace("reshape(%d, %d, 3)" % (H, W), "reshape(256, 512, 3)") + textwrap.dedent(f"""
    from vem_lights.blender import bake, settings
    from vem_lights.core.pipeline.build import make_pipeline, make_source
    sc = bpy.context.scene
    sc.render.fps = 25
    bpy.ops.wm.save_as_mainfile(filepath={str(tmp_path / "fish.blend")!r})
    sc = bpy.context.scene
    s = settings.from_scene(sc)
    s.source_kind = "SEQUENCE"; s.source_path = {str(d / "fish.####.exr")!r}; s.light_count = 8
    s.calibration = {preset!r}
    job = bake.make_job(make_pipeline(s), s)
    job.run()
    rep = bake.finish(sc, job, s)
    pano_setup(sc, {str(tmp_path)!r})
    src = make_source(s)
    want = {{}}
    for f, k in {checks!r}.items():
        m = src.frame(k).rgb.astype(np.float16).astype(np.float32)
        y, x = np.unravel_index(np.argmax(m[..., 0]), m.shape[:2])
        want[f] = [int(y), int(x), list(m.shape)]
    done({{"world": rep["world"], "want": want, "markers": {{f: marker_at(sc, f) for f in {sorted(checks)!r}}}}})
    """), timeout=600)
    assert "remapped maps in" in res["world"], res["world"]
    seen = set()
    for f in checks:
        y, x, v = res["markers"][str(f)]
        wy, wx, shape = res["want"][str(f)]
        assert shape == [256, 512, 3]
        assert (y, x) == (wy, wx) and v > 5, f"scene frame {f}: marker at {(y, x)}, the map's at {(wy, wx)}"
        seen.add((y, x))
    assert len(seen) == len(checks), "each frame its own marker"
