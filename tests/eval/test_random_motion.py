"""The stability suite's sequences at every output size: a turn is integrated over oversample²
samples a pixel even where the output is as large as the bundled map, and the switched lamp's
truth is the energy the frames hold. Seeded families; the failing seed is in the message."""
import numpy as np
import pytest

from vem_eval.sequences.random_motion import random_sequence
from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles


def energy(rgb):
    h, w = rgb.shape[:2]
    return float(((rgb.astype(np.float64) @ LUMINANCE_REC709) * pixel_solid_angles("latlong", w, h)[:, None]).sum())


@pytest.mark.parametrize("factor", [4, 1])
@pytest.mark.parametrize("name", ["night", "interior"])
def test_a_tilted_turn_keeps_the_map_energy_at_every_size(name, factor):
    """A tilted turn point-sampled off the rows changes a compact lamp's energy by the rows'
    solid-angle ratio (night, interior: 2.4 % between frames at 1024×512), and a grid no finer
    than the base sums the lamp's interpolant only roughly (1.4–2.7 % at 256×128 from a grid
    of the base's size); integrated over samples finer than both it stays within 0.5 %."""
    seq = random_sequence("pan", name, 1, frames=3, factor=factor, axis=(1.0, 0.3, 0.2), px_per_frame=0.7)
    assert seq.frames[0].shape == (512 // factor, 1024 // factor, 3)
    e = np.array([energy(f) for f in seq.frames])
    assert e.max() / e.min() - 1 < 5e-3, f"{name} at 1/{factor}: {e}"


@pytest.mark.parametrize("seed,factor", [(2, 4), (9, 4), (31, 4), (2, 2)])
def test_the_switched_lamps_truth_is_the_energy_the_frames_hold(seed, factor):
    seq = random_sequence("switch", "studio", seed, frames=12, factor=factor)
    on = np.asarray(seq.truth["on"])
    lit = np.mean([energy(f) for f, k in zip(seq.frames, on) if k])
    dark = np.mean([energy(f) for f, k in zip(seq.frames, on) if not k])
    want = seq.truth["lamp_irradiance"]
    assert abs((lit - dark) / want - 1) < 2e-3, f"seed {seed} factor {factor}: {lit - dark} vs {want}"
