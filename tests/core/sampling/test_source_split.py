"""A compact source split into parts of its own power (source_split.split_source) and the energy
budget of source lights (source_tracker budget='energy'): the parts partition the source's
energy and colour exactly, lie within it, and a dominant source gets lights by its share of N,
the default pattern budget keeping 1 or 4. Seeded random discs; a failing seed is printed."""
import numpy as np
import pytest

from vem_lights.core.envmap import LUMINANCE_REC709, pixel_solid_angles
from vem_lights.core.lights import Lights
from vem_lights.core.sampling.estimators import pixel_directions_at
from vem_lights.core.sampling.source_split import split_source
from vem_lights.core.temporal.source_filter import SourceFilter
from vem_lights.core.temporal.temporal_sampler import TemporalSampler
from vem_eval.sequences.map_ops import add_disc, pixel_dirs


def sky(h=64, w=128):
    d = pixel_dirs(w, h)
    return (np.clip(d[..., 2:3], 0, None) * 0.5 + 0.1 + 0 * d).astype(np.float32)


def random_disc(seed):
    rng = np.random.default_rng(seed)
    el, az = rng.uniform(0.2, 1.2), rng.uniform(0, 2 * np.pi)
    d = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return d, float(rng.uniform(1.5, 6.0)), rng.uniform(5.0, 60.0, 3)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [5, 12, 32])
def test_parts_partition_the_source_exactly_and_lie_within_it(seed, k):
    h, w = 64, 128
    d, radius, col = random_disc(seed)
    m = add_disc(np.zeros((h, w, 3), np.float32), d, radius, col)
    lum = m.astype(np.float64) @ LUMINANCE_REC709
    idx = np.flatnonzero(lum.ravel() > 0)
    om = pixel_solid_angles("latlong", w, h)[idx // w]
    pix = pixel_directions_at("latlong", w, h, idx)
    e = lum.ravel()[idx] * om
    rgb = m.reshape(-1, 3)[idx].astype(np.float64) * om[:, None]
    c = e @ pix
    c /= np.linalg.norm(c)
    dirs, part_rgb, cones, start = split_source(pix, e, rgb, om, c, k, np.pi / h)
    assert dirs.shape == (k, 3) and part_rgb.shape == (k, 3) and start.shape == (k, 2), seed
    np.testing.assert_allclose(part_rgb.sum(0), rgb.sum(0), rtol=1e-9, err_msg=f"seed {seed}")
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0, atol=1e-12)
    # Every part within the disc (plus a pixel), and its cone no wider than the whole source's.
    reach = np.radians(radius) + 2 * np.pi / h
    assert np.all(dirs @ d >= np.cos(reach) - 1e-9), seed
    whole = 4 * np.pi * (1 - np.linalg.norm(e @ pix) / e.sum()) + om.sum()
    assert np.all(cones >= 0) and np.all(cones <= whole), seed
    # Warm start from the returned coordinates on the same source: the parts stay put.
    again = split_source(pix, e, rgb, om, c, k, np.pi / h, start)
    assert np.degrees(np.arccos(np.clip((again[0] * dirs).sum(1), -1, 1))).max() < 0.5, seed


def test_energy_budget_gives_a_dominant_source_its_share_and_the_default_keeps_the_pattern():
    m = add_disc(sky(), np.array([0.5, 0.2, 0.8]) / np.linalg.norm([0.5, 0.2, 0.8]), 3.0, [400.0] * 3)
    for budget, most in (("pattern", 4), ("energy", 32)):
        opts = {"source_budget": budget, "lights_per_source": 32 if budget == "energy" else 4}
        tp = TemporalSampler.from_options(128, tracked_options=opts)
        raw = [tp.step(m) for _ in range(3)][-1].meta["raw"]
        g = raw.meta["source_group"]
        count = int((g >= 0).sum())
        share = float((raw.rgb[g >= 0] @ LUMINANCE_REC709).sum() / (raw.rgb @ LUMINANCE_REC709).sum())
        if budget == "pattern":
            assert count == most
        else:   # round(N · share), within the per-source cap and half of N
            assert count == min(most, int(round(128 * share))) and count > 4, (count, share)
        np.testing.assert_allclose((raw.rgb @ LUMINANCE_REC709).sum(), raw.meta["total_luminous_irradiance"])


def test_source_filter_keeps_each_part_its_own_colour():
    """A static source whose parts differ in colour comes out of the FIR with each part's
    colour (sharing by luminance gave every part the source's mean colour)."""
    from vem_lights.core.temporal.filter_design import load_preset
    f = SourceFilter(load_preset("fir_25fps"))
    rgb = np.array([[1.0, 0.5, 0.2], [0.2, 0.5, 1.0], [0.6, 0.6, 0.6]])
    d = np.array([[0, 0, 1.0], [0, 0.01, 1.0], [0.01, 0, 1.0]])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    lights = Lights(np.array([4095, 4094, 4093]), d, rgb, np.full(3, 1e-4))
    for _ in range(12):
        out = f.step(lights, np.zeros(3, np.int64))
    order = np.argsort(-out.ids)
    np.testing.assert_allclose(out.rgb[order], rgb, rtol=1e-9)
