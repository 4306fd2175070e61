"""A small baked rig for the farm's tests and benchmark: the bundled courtyard HDRI panned
over N frames, sampled into a few sun lamps per frame (rig JSON), baked into a .blend with
the test set (spheres on a plane, camera) by the ``bake`` verb."""
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def make_rig_blend(dirpath, frames=24, lights=6, fps=24):
    from vem_lights.core import paths
    from vem_lights.core.acquisition.open_source import read_image
    from vem_lights.core.envmap import box_downsample
    from vem_lights.core.rig import format as rig_format
    from vem_lights.core.sampling.sampler import sample_lights

    base = read_image(paths.bundled_hdri("courtyard"))
    base = box_downsample(base, 16)
    step = max(1, base.shape[1] // frames)
    seq = [(i, i / fps, sample_lights(np.ascontiguousarray(np.roll(base, step * i, axis=1)), lights))
           for i in range(frames)]
    rig = os.path.join(dirpath, "rig.json")
    rig_format.write_rig(rig, seq, fps=fps, source={"input": "courtyard pan (farm tests)"})
    blend = os.path.join(dirpath, "rig.blend")
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "vem_lights", "bake", rig, "--out", blend,
                        "--scene-fps", str(fps), "--fps", str(fps)],
                       capture_output=True, text=True, env=env, cwd=ROOT, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(f"bake of {rig} failed:\n{r.stderr[-3000:]}")
    return blend
