"""One release of the Blender versions matrix (scripts/blender_matrix.sh), run by that release's
bpy with BLENDER_USER_RESOURCES pointing at an empty folder:

install the extension zip with Blender's installer → enable → sample a bundled HDRI → bake an
eight-frame EXR sequence (the world plays it too) → play the bake back → render one Cycles frame and one VEM Preview
frame → disable → uninstall, and nothing of the add-on is left.
Prints "MATRIX {json}" with the findings and exits non-zero when a check fails.
    python tests/blender_matrix_check.py EXTENSION.zip
"""
import json
import os
import shutil
import sys
import tempfile

import bpy

zip_path = sys.argv[1]
PKG = "bl_ext.user_default.vem_lights"
work = tempfile.mkdtemp(prefix="vem-matrix-")
out = {"blender": bpy.app.version_string, "python": sys.version.split()[0]}
failures = []


def step(name):
    print("STEP", name, flush=True)   # where a crash of Blender itself happened


def check(name, ok, detail=""):
    step(name)
    if not ok:
        failures.append(f"{name}: {detail}")


def render_to(path):
    """Mean rgb of one rendered frame, read back from its file (OpenImageIO, no GPU texture)."""
    import OpenImageIO as oiio

    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    px = oiio.ImageBuf(path).get_pixels(oiio.FLOAT)
    return float(px[..., :3].mean())


try:
    res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
    out["install"] = sorted(res)
    check("install", res == {"FINISHED"} and PKG in bpy.context.preferences.addons.keys(), res)

    native = sys.modules[PKG + ".core.native"]
    ok, text = native.status()
    out["native"] = {"ok": ok, "text": text, "binding": getattr(sys.modules.get("vem_native"), "__file__", None)}
    check("native", ok and "vem_native" in (out["native"]["binding"] or ""), out["native"])

    sc = bpy.context.scene
    s = sc.vem_lights
    world = os.path.join(bpy.utils.system_resource("DATAFILES"), "studiolights", "world")
    s.source_path = os.path.join(world, "sunset.exr")
    s.light_count = 16
    out["sample"] = sorted(bpy.ops.vem.sample_image())
    coll = bpy.data.collections.get("VEM Lights")
    out["lamps"] = len(coll.objects) if coll else 0
    check("sample", out["sample"] == ["FINISHED"] and out["lamps"] == 16, (out["sample"], out["lamps"]))

    # An eight-frame sequence of different skies, baked into the lamp pool and saved.
    for i, name in enumerate(("sunset", "sunrise", "forest", "city") * 2):
        shutil.copy(os.path.join(world, name + ".exr"), os.path.join(work, f"shot.{i:04d}.exr"))
    s.source_kind = "SEQUENCE"
    s.source_path = os.path.join(work, "shot.####.exr")
    s.light_count = 8
    s.bake_blend_path = os.path.join(work, "shot.blend")
    out["bake"] = sorted(bpy.ops.vem.bake())
    act = bpy.data.actions.get("VEM Rig")
    out["bake_saved"] = os.path.isfile(s.bake_blend_path)
    check("bake", out["bake"] == ["FINISHED"] and act is not None and out["bake_saved"], (out["bake"], act))
    # The world plays the same recording, its frame offset keyed per scene frame.
    env = sc.world.node_tree.nodes.get("VEM Environment") if sc.world else None
    wact = bpy.data.actions.get("VEM World")
    out["world"] = s.last_report
    check("world", env is not None and env.image.source == "SEQUENCE" and wact is not None
          and "world plays" in s.last_report, s.last_report)

    # Playback: the baked keys drive the lamps, frame by frame.
    lamps = sorted((o for o in bpy.data.collections["VEM Lights"].objects), key=lambda o: o.name)
    energies = []
    f0, f1 = (int(round(x)) for x in act.frame_range)
    for f in range(f0, f1 + 1):
        sc.frame_set(f)
        energies.append([round(o.data.energy, 6) for o in lamps if o.data.energy > 0])
    out["playback_frames"] = len(energies)
    out["playback_distinct"] = len({tuple(e) for e in energies})
    check("playback", out["playback_distinct"] >= 2, energies[:3])

    sc.frame_set(sc.frame_start)
    bpy.ops.mesh.primitive_plane_add(size=4)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location = (0.0, 0.0, 5.0)
    sc.render.resolution_x = sc.render.resolution_y = 16
    sc.render.resolution_percentage = 100
    sc.render.image_settings.file_format = "OPEN_EXR"
    sc.render.engine = "CYCLES"
    sc.cycles.samples = 4
    sc.cycles.device = "CPU"
    out["cycles_mean"] = render_to(os.path.join(work, "cycles.exr"))
    check("cycles", out["cycles_mean"] > 0, out["cycles_mean"])
    sc.render.engine = "VEM_PREVIEW"
    step("rendering VEM Preview")
    out["preview_mean"] = render_to(os.path.join(work, "preview.exr"))
    check("preview", out["preview_mean"] > 0, out["preview_mean"])

    reg = sys.modules[PKG + ".blender.registration"]
    classes, timers = list(reg.classes), list(reg.timers)
    site = os.path.join(bpy.utils.resource_path("USER"), "extensions", ".local", "lib",
                        f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages")
    out["wheels"] = sorted(os.listdir(site)) if os.path.isdir(site) else []
    step("disabling")
    bpy.ops.preferences.addon_disable(module=PKG)
    left = [c.__name__ for c in classes if getattr(c, "is_registered", False)]
    check("disable", PKG not in bpy.context.preferences.addons.keys() and not left
          and not hasattr(bpy.types.Scene, "vem_lights")
          and not any(bpy.app.timers.is_registered(t) for t in timers), left)
    repos = [r.module for r in bpy.context.preferences.extensions.repos]
    out["uninstall"] = sorted(bpy.ops.extensions.package_uninstall(repo_index=repos.index("user_default"),
                                                                  pkg_id="vem_lights"))
    repo_dir = bpy.utils.user_resource("EXTENSIONS", path="user_default")
    left_files = os.path.exists(os.path.join(repo_dir, "vem_lights"))
    left_wheels = [n for n in os.listdir(site) if n.startswith(("vem_native", "cv2", "OpenEXR", "openexr"))] \
        if os.path.isdir(site) else []
    check("uninstall", out["uninstall"] == ["FINISHED"] and not left_files and not left_wheels,
          (out["uninstall"], left_files, left_wheels))
except Exception as exc:   # a check that raised is a failed check, reported with the rest
    import traceback
    traceback.print_exc()
    failures.append(f"raised {type(exc).__name__}: {exc}")
finally:
    shutil.rmtree(work, ignore_errors=True)

out["failures"] = failures
print("MATRIX " + json.dumps(out))
sys.exit(1 if failures else 0)
