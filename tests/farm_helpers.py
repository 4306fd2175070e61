"""A small baked rig for the farm tests and benchmark: a bundled HDRI panned over N frames,
sampled into a few sun lamps per frame (rig JSON), baked into a .blend with the test set."""
import os

import numpy as np


def make_rig_blend(dirpath, frames=24, lights=6, fps=24):
    from conftest import run_py
    from vem_lights.core import image_io, paths
    from vem_lights.core.rig import format as rig_format
    from vem_lights.core.envmap import box_downsample
    from vem_lights.core.sampling.sampler import sample_lights

    base = image_io.read_rgb(paths.bundled_hdri("courtyard"))
    base[~np.isfinite(base) | (base < 0)] = 0.0
    base = box_downsample(base, 16)
    step = max(1, base.shape[1] // frames)
    seq = []
    for i in range(frames):
        m = np.ascontiguousarray(np.roll(base, step * i, axis=1))
        seq.append((i, i / fps, sample_lights(m, lights)))
    rig = os.path.join(dirpath, "rig.json")
    rig_format.write_rig(rig, seq, fps=fps, source={"input": "courtyard pan (farm tests)"})
    blend = os.path.join(dirpath, "rig.blend")
    r = run_py(["-m", "vem_lights", "bake", rig, "--out", blend, "--scene-fps", str(fps),
                "--fps", str(fps)])
    assert r.returncode == 0, r.stderr[-3000:]
    return blend
