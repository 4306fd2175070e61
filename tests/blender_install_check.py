"""Run in a fresh process with BLENDER_USER_RESOURCES pointing at an empty folder:
installs the built extension zip with Blender's installer, enables it, checks what it
registered, disables and removes it, and checks that nothing is left behind.
Prints one JSON line with the findings (tests/blender/test_extension_install.py asserts on it)."""
import json
import os
import sys

import bpy

zip_path = sys.argv[1]
MOD = "bl_ext.user_default.vem_lights"
CLASSES = ("VEM_PG_settings", "VEM_OT_sample_image", "VEM_PT_main")
out = {"user_resources": bpy.utils.resource_path("USER")}


def handler_snapshot():
    snap = {}
    for name in dir(bpy.app.handlers):
        lst = getattr(bpy.app.handlers, name)
        if isinstance(lst, list):
            snap[name] = [getattr(f, "__module__", "") or "" for f in lst]
    return snap


before_handlers = handler_snapshot()
res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
out["install"] = sorted(res)
out["enabled"] = MOD in bpy.context.preferences.addons.keys()


def registered(name):
    base = bpy.types.PropertyGroup if name.startswith("VEM_PG") else (
        bpy.types.Operator if "_OT_" in name else bpy.types.Panel)
    return base.bl_rna_get_subclass_py(name) is not None


out["classes_registered"] = {c: registered(c) for c in CLASSES}
out["scene_property"] = hasattr(bpy.types.Scene, "vem_lights")
out["scene_defaults"] = {"light_count": bpy.context.scene.vem_lights.light_count} if out["scene_property"] else None
site = os.path.join(out["user_resources"], "extensions", ".local", "lib",
                    f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages")
out["wheel_site"] = site
out["wheels_installed"] = sorted(n for n in os.listdir(site)) if os.path.isdir(site) else []

# The native module from the bundled wheel loads and works.
import importlib.util

pkg = os.path.join(site, "vem_native", "__init__.py")   # the ctypes binding and its library
out["native_from_wheel"] = None
if os.path.isfile(pkg):
    spec = importlib.util.spec_from_file_location("vem_native", pkg)
    modn = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(modn)
    out["native_from_wheel"] = modn.version()

# The add-on's operator runs in Blender on a bundled HDRI and builds the lamp pool.
hdri = os.path.join(bpy.utils.system_resource("DATAFILES"), "studiolights", "world", "sunset.exr")
bpy.context.scene.vem_lights.source_path = hdri
bpy.context.scene.vem_lights.light_count = 16
out["sample_op"] = sorted(bpy.ops.vem.sample_image())
coll = bpy.data.collections.get("VEM Lights")
out["lamps"] = len(coll.objects) if coll else 0
bpy.context.scene.vem_lights.light_count = 8
bpy.ops.vem.sample_image()
out["lamps_after_shrink"] = len(coll.objects) if coll else 0
out["orphan_lights"] = sum(1 for l in bpy.data.lights if l.users == 0)

# Timers the add-on may hold (live mode, playback): after disabling none may stay registered.
reg = sys.modules[MOD + ".blender.registration"]
timer_fns = list(reg.timers)
all_classes = list(reg.classes)   # every class the add-on registers (settings, operators, panels, preview engine)
out["all_classes_registered"] = all(getattr(c, "is_registered", False) for c in all_classes)
out["class_count"] = len(all_classes)
out["timer_count_declared"] = len(timer_fns)

# Disable, then uninstall.
bpy.ops.preferences.addon_disable(module=MOD)
out["disabled"] = MOD not in bpy.context.preferences.addons.keys()
out["classes_left"] = [c for c in CLASSES if registered(c)] + [
    c.__name__ for c in all_classes if getattr(c, "is_registered", False)]
out["scene_property_left"] = hasattr(bpy.types.Scene, "vem_lights")
out["timers_left"] = sum(1 for fn in timer_fns if bpy.app.timers.is_registered(fn))
after = handler_snapshot()
out["handlers_left"] = {k: v for k, v in after.items()
                        if [m for m in v if "vem_lights" in m] or len(v) != len(before_handlers.get(k, []))}
from bl_ext.user_default import __path__ as _p  # noqa: E402  (package exists while the repo does)
repo_dir = list(_p)[0]
res = bpy.ops.extensions.package_uninstall(repo_index=[r.module for r in bpy.context.preferences.extensions.repos].index("user_default"),
                                           pkg_id="vem_lights")
out["uninstall"] = sorted(res)
out["package_dir_left"] = os.path.exists(os.path.join(repo_dir, "vem_lights"))
out["wheels_left"] = sorted(n for n in os.listdir(site) if n.startswith(("vem_native", "cv2", "OpenEXR", "openexr"))) if os.path.isdir(site) else []
out["modules_left"] = sorted(m for m in sys.modules if m.startswith(MOD + "."))
print("RESULT " + json.dumps(out))
