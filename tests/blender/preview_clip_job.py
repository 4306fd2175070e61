"""Subprocess job of test_preview_clip: the preview's GPU passes (Blender's gpu module inside a
RenderEngine's GPU context, llvmpipe) on the near-plane scene of test_preview_clip.near_scene;
writes the HDR image to OUT.npy. Usage: python preview_clip_job.py OUT.npy"""
import os
import sys

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.dirname(HERE)]   # this folder's tests, and tests/ (conftest)
from test_preview_clip import near_lights, near_scene, near_settings  # noqa: E402

from vem_lights.blender.preview.engine import draw_hdr  # noqa: E402
from vem_lights.blender.preview.gpu_renderer import PreviewRenderer, read  # noqa: E402
from vem_lights.core.preview.light_sets import Lamps  # noqa: E402

OUT = sys.argv[1]


class ClipEngine(bpy.types.RenderEngine):
    bl_idname = "VEM_CLIP_JOB"
    bl_label = "clip job"
    bl_use_gpu_context = True

    def render(self, depsgraph):
        scene = near_scene()
        r = PreviewRenderer()
        r.set_scene(scene)
        tex, _ = draw_hdr(r, scene, Lamps.of(*near_lights()), near_settings())
        np.save(OUT, read(tex))
        print("JOB OK")


bpy.utils.register_class(ClipEngine)
s = bpy.context.scene
s.render.engine = "VEM_CLIP_JOB"
s.render.resolution_x = s.render.resolution_y = 4
bpy.ops.render.render()
