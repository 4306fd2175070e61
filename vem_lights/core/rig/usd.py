"""Rig ↔ USD: one UsdLux DistantLight per light id with animated transform, intensity, colour
and angle, through Pixar's ``pxr`` (the copy bundled with Blender; no bpy needed).

Layout written (Z up, metres):
    /VEMLights                      Xform, the default prim
      /VEMLights/VEM_Sun_0007       DistantLight; custom int ``vem:lightId`` = 7
         xformOp:rotateXYZ          (0, θ, φ) degrees, time-sampled — the light's local −Z
                                    shines towards the scene, as a Blender Sun's does
         inputs:intensity           from the Sun Strength (W/m²), see conventions
         inputs:color               [0, 1], Strength × color = rgb
         inputs:angle               from the Sun angle (angular diameter), degrees
Conventions (``convention=``, recorded in the root's customData ``vem:convention``):
  ``blender`` (default) what Blender 5.0's own USD importer and exporter do, measured both
             ways in tests/core/rig/test_rig_usd.py: Sun Strength = 4 × intensity, Sun angle (diameter)
             = 2 × inputs:angle. Files open in Blender as baked; Blender's exports read right.
  ``usdlux`` intensity = Strength (W/m²) and inputs:angle = the angular diameter, as the UsdLux
             schema's example reads (the Sun ≈ 0.53°).
Time codes are scene frames (timeCodesPerSecond = the scene's fps); a light absent from a
frame has intensity 0 there. ``read_usd`` also reads DistantLights written by other tools
(Blender's own exporter): direction from the evaluated local-to-world transform.
"""
import importlib
import importlib.util
import os
import re
import sys

import numpy as np

from ..atomic import atomic_write
from ..lights import cone_angle
from . import sun_params as sp
from .arrays import RigArrays


def _pxr():
    """Import pxr, adding the copy bundled inside the bpy wheel to sys.path if needed."""
    try:
        return importlib.import_module("pxr")
    except ImportError:
        pass
    spec = importlib.util.find_spec("bpy")
    if spec is not None and spec.submodule_search_locations:
        base = list(spec.submodule_search_locations)[0]
        for ver in sorted(os.listdir(base)):
            cand = os.path.join(base, ver, "python", "lib",
                                f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages")
            if os.path.isdir(os.path.join(cand, "pxr")):
                sys.path.append(cand)
                return importlib.import_module("pxr")
    raise ImportError("USD export needs Pixar's pxr module (bundled with Blender); it was not found")


# (Sun Strength per unit intensity, Sun angle per unit inputs:angle)
CONVENTIONS = {"blender": (4.0, 2.0), "usdlux": (1.0, 1.0)}


def prim_name(light_id):
    return f"VEM_Sun_{int(light_id):04d}"


def write_usd(path, arr, time_codes, time_codes_per_second, intensity_scale=1.0, rotation_offset=0.0,
              convention="blender"):
    """Write RigArrays ``arr`` to a .usd/.usda/.usdc file atomically; ``time_codes`` (F,) are the
    scene frames of its frames, at ``time_codes_per_second``."""
    _pxr()
    from pxr import Gf, Sdf, Usd, UsdGeom, UsdLux

    if convention not in CONVENTIONS:
        raise ValueError(f"unknown USD light convention {convention!r}; expected one of {sorted(CONVENTIONS)}")
    k_int, k_ang = CONVENTIONS[convention]
    F, L = arr.rgb.shape[:2]
    tc = np.asarray(time_codes, dtype=np.float64)
    if len(tc) != F:
        raise ValueError(f"{len(tc)} time codes for {F} frames")
    euler = sp.direction_to_euler(arr.directions.reshape(-1, 3), rotation_offset).reshape(F, L, 3)
    theta = np.degrees(euler[..., 1])
    phi = np.degrees(np.unwrap(euler[..., 2], axis=0))
    energy, color, angle = sp.sun_strength(arr.rgb, arr.solid_angle, intensity_scale)
    angle = np.degrees(angle) / k_ang

    path = os.path.abspath(path)
    with atomic_write(path, suffix=os.path.splitext(path)[1] or ".usda") as tmp:
        stage = Usd.Stage.CreateNew(tmp)
        UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
        UsdGeom.SetStageMetersPerUnit(stage, 1.0)
        stage.SetTimeCodesPerSecond(float(time_codes_per_second))
        stage.SetFramesPerSecond(float(time_codes_per_second))
        stage.SetStartTimeCode(float(tc[0]))
        stage.SetEndTimeCode(float(tc[-1]))
        root = UsdGeom.Xform.Define(stage, "/VEMLights")
        stage.SetDefaultPrim(root.GetPrim())
        root.GetPrim().SetCustomDataByKey("vem:fps", float(arr.fps))
        root.GetPrim().SetCustomDataByKey("vem:delayFrames", float(arr.delay_frames))
        root.GetPrim().SetCustomDataByKey("vem:convention", convention)
        for j, lid in enumerate(arr.ids):
            light = UsdLux.DistantLight.Define(stage, f"/VEMLights/{prim_name(lid)}")
            prim = light.GetPrim()
            prim.CreateAttribute("vem:lightId", Sdf.ValueTypeNames.Int, custom=True).Set(int(lid))
            rot = UsdGeom.Xformable(prim).AddRotateXYZOp()
            inten = light.CreateIntensityAttr()
            col = light.CreateColorAttr()
            ang = light.CreateAngleAttr()
            for f in range(F):
                t = Usd.TimeCode(float(tc[f]))
                rot.Set(Gf.Vec3f(0.0, float(theta[f, j]), float(phi[f, j])), t)
                inten.Set(float(energy[f, j] / k_int), t)
                col.Set(Gf.Vec3f(*(float(c) for c in color[f, j])), t)
                ang.Set(float(angle[f, j]), t)
        stage.GetRootLayer().Save()
        del stage
    return path


def read_usd(path, convention=None):
    """(RigArrays, time_codes (F,), time_codes_per_second) of every DistantLight in a USD file.
    Frames are the union of the lights' time samples (one static frame if none is animated);
    solid angle from the Sun angle (diameter α): Ω = 2π(1 − cos(α/2)). The convention is the
    file's ``vem:convention`` if it has one, else ``convention`` (default ``blender``)."""
    _pxr()
    from pxr import Gf, Usd, UsdGeom, UsdLux

    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file")
    if os.path.getsize(path) == 0:
        raise ValueError(f"{path}: empty file, not a USD stage")
    try:
        stage = Usd.Stage.Open(path)
    except Exception:   # pxr raises Tf.ErrorException carrying a C++ source trace, not a reason
        raise ValueError(f"{path}: not a readable USD file (the USD parser refused it)") from None
    if stage is None:
        raise ValueError(f"{path}: not a USD stage")
    lights = [p for p in stage.Traverse() if p.IsA(UsdLux.DistantLight)]
    if not lights:
        raise ValueError(f"{path}: holds no UsdLux DistantLight")
    tcps = stage.GetTimeCodesPerSecond()
    root = stage.GetDefaultPrim()
    conv = (root.GetCustomDataByKey("vem:convention") if root else None) or convention or "blender"
    if conv not in CONVENTIONS:
        raise ValueError(f"{path}: unknown USD light convention {conv!r}")
    k_int, k_ang = CONVENTIONS[conv]
    times = set()
    for p in lights:
        l = UsdLux.DistantLight(p)
        for a in (l.GetIntensityAttr(), l.GetColorAttr(), l.GetAngleAttr()):
            times.update(a.GetTimeSamples())
        for op in UsdGeom.Xformable(p).GetOrderedXformOps():
            times.update(op.GetAttr().GetTimeSamples())
    tc = np.array(sorted(times)) if times else np.array([stage.GetStartTimeCode()])
    ids = []
    for k, p in enumerate(lights):
        a = p.GetAttribute("vem:lightId")
        if a and a.HasValue():
            ids.append(int(a.Get()))
        else:
            m = re.search(r"(\d+)$", p.GetName())
            ids.append(int(m.group(1)) if m else k)
    if len(set(ids)) != len(ids):
        ids = list(range(len(lights)))
    order = np.argsort(ids)
    F, L = len(tc), len(lights)
    dirs, rgb, solid = np.zeros((F, L, 3)), np.zeros((F, L, 3)), np.zeros((F, L))
    cache = UsdGeom.XformCache()
    for f, t in enumerate(tc):
        code = Usd.TimeCode(float(t))
        cache.SetTime(code)
        for col, j in enumerate(order):
            p = lights[j]
            l = UsdLux.DistantLight(p)
            m = cache.GetLocalToWorldTransform(p)
            d = np.array(m.TransformDir(Gf.Vec3d(0, 0, 1)))
            dirs[f, col] = d / max(np.linalg.norm(d), 1e-12)
            inten = l.GetIntensityAttr().Get(code)
            expo = l.GetExposureAttr().Get(code) or 0.0
            c = l.GetColorAttr().Get(code)
            c = np.array(c if c is not None else (1.0, 1.0, 1.0))
            ang = l.GetAngleAttr().Get(code)
            half = np.radians(0.53 / k_ang if ang is None else ang) * k_ang / 2.0
            solid[f, col] = 2 * np.pi * (1 - np.cos(half))
            # The Strength holds the light's power × the cone factor (sun_params.sun_strength).
            rgb[f, col] = (1.0 if inten is None else inten) * k_int * 2.0 ** expo * c / sp.cone_factor(2.0 * half)
    fps = tcps
    delay = 0.0
    if root:
        fps = float(root.GetCustomDataByKey("vem:fps") or tcps)
        delay = float(root.GetCustomDataByKey("vem:delayFrames") or 0.0)
    arr = RigArrays(np.array(ids)[order], dirs, rgb, solid, rgb.max(axis=2) > 0,
                    np.arange(F), (tc - tc[0]) / tcps, np.zeros(F, bool), fps, delay, {},
                    {"usd": os.path.abspath(path)})
    arr.present[:] = True
    return arr, tc, tcps
