"""The VemParams uniform block (shaders/params.glsl) packed as std140 bytes: shared by the
Blender engine (blender/preview/gpu_renderer.py) and the standalone GPU harness
(benchmarks/gpu_harness), so the two hosts cannot disagree on its layout. Pure numpy."""
import math

import numpy as np

from . import shadow as sh

# Widest penumbra (and blocker search) of a soft shadow, texels: bounds a wide Sun's filter cost.
MAX_PENUMBRA_TEXELS = 16.0
# The slope bias grows with tan(incidence) up to this; past it (N·L below GRAZING_COS) a shadow
# map cannot tell a receiver from itself, so shadows fade out there instead of turning to acne.
MAX_SLOPE_TAN = 10.0
GRAZING_COS = 1.0 / math.sqrt(1.0 + MAX_SLOPE_TAN ** 2)


def pack_params(scene, tables, settings, bounds, grid):
    """The VemParams uniform block (shaders/params.glsl) as 256 bytes, std140."""
    centre, radius = bounds
    ha, soft = settings.cone_half_angle, settings.cone_softness
    f = np.zeros(64, np.float32)
    f[0:16] = np.asarray(scene.view_proj, np.float64).T.ravel()     # column-major
    f[16:32] = sh.projection(radius).T.ravel()
    f[32:35], f[35] = scene.cam_pos, 1.0 if scene.ortho else 0.0
    f[36:39] = scene.cam_forward
    f[40:43], f[43] = centre, radius
    f[44:48] = (settings.bias_const, settings.bias_slope, math.cos(ha),
                math.cos(ha * (1.0 - soft)) if soft > 0 else 1.0)
    i = f.view(np.int32)
    i[48:52] = (grid, settings.shadow_resolution, settings.pcf_radius, bool(settings.soft_shadows))
    f[52:56] = (settings.bias_normal, MAX_PENUMBRA_TEXELS, GRAZING_COS, 0.0)
    i[56:60] = (tables.table_h.resolution, tables.table_l.resolution,
                len(tables.table_h) > 1, len(tables.table_l) > 1)
    i[60:64] = (bool(settings.use_glossy), soft > 0, 0, 0)
    return f


def shadow_dir_texels(sets):
    """(1, max(K, 1), 4) float32 image of the shadow maps: xyz the map's light direction,
    w tan of that Sun's angular radius (its penumbra), as the shader reads shadow_dirs."""
    k = len(sets.shadow_dirs)
    sd = np.zeros((1, max(k, 1), 4), np.float32)
    sd[0, :k, :3] = sets.shadow_dirs
    sd[0, :k, 3] = sets.shadow_tan
    return sd
