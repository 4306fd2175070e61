"""The add-on's Blender-free pieces: frame mapping, Sun parameters, rig arrays, checkpoints."""
import numpy as np
import pytest

from vem_lights.core.rig import timing as frame_map, arrays as rig_arrays, sun_params as sp
from vem_lights.core.lights import Lights


def _lights(ids, rng):
    d = rng.normal(size=(len(ids), 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return Lights(np.array(ids), d, rng.uniform(0, 4, (len(ids), 3)), rng.uniform(1e-3, 0.3, len(ids)))


def test_euler_points_lamp_z_at_the_light():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    d[:2] = [[0, 0, 1], [0, 0, -1]]   # the poles
    assert np.allclose(sp.euler_to_direction(sp.direction_to_euler(d)), d, atol=1e-12)
    # The rotation offset turns the direction about world Z by that angle.
    r = sp.euler_to_direction(sp.direction_to_euler(d, 0.5))
    c, s = np.cos(0.5), np.sin(0.5)
    assert np.allclose(r, np.stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1], d[:, 2]], 1), atol=1e-12)


def test_euler_matches_mathutils_convention():
    """Blender's XYZ Euler is R = Rz·Ry·Rx; check our closed form against that product."""
    e = np.array([0.3, 1.1, -2.0])
    rx = np.array([[1, 0, 0], [0, np.cos(e[0]), -np.sin(e[0])], [0, np.sin(e[0]), np.cos(e[0])]])
    ry = np.array([[np.cos(e[1]), 0, np.sin(e[1])], [0, 1, 0], [-np.sin(e[1]), 0, np.cos(e[1])]])
    rz = np.array([[np.cos(e[2]), -np.sin(e[2]), 0], [np.sin(e[2]), np.cos(e[2]), 0], [0, 0, 1]])
    assert np.allclose(sp.euler_to_direction(e), rz @ ry @ rx @ [0, 0, 1])


def test_split_rgb_keeps_irradiance_and_colour_range():
    rgb = np.array([[2.0, 1.0, 0.5], [0, 0, 0], [0.1, 0.3, 0.2], [np.nan, 1, 1]])
    e, c = sp.split_rgb(rgb, 2.0)
    assert np.allclose(e[:3, None] * c[:3], 2.0 * np.nan_to_num(rgb[:3]))
    assert c.min() >= 0 and c.max() <= 1 and np.allclose(c[1], 1) and e[1] == 0
    assert np.isfinite(e).all() and np.isfinite(c).all()


def test_shadow_mask_picks_strongest():
    s = np.array([1.0, 5.0, 3.0, 0.5])
    assert sp.shadow_mask(s, 2).tolist() == [False, True, True, False]
    assert sp.shadow_mask(s, -1).all() and not sp.shadow_mask(s, 0).any()


@pytest.mark.parametrize("scene_fps,vem_fps,delay", [(25, 25, 0), (24, 21, 3.5), (30, 60, 2)])
def test_frame_map_inverse_and_delay(scene_fps, vem_fps, delay):
    for k in range(0, 50, 7):
        f = frame_map.scene_frame_of(k, scene_fps, vem_fps, frame_start=10, time_offset=0.2, delay_frames=delay)
        assert frame_map.vem_position(f, scene_fps, vem_fps, 10, 0.2, delay) == pytest.approx(k)
    # With a delay of D frames the output shown at plate time t is step t·fps + D.
    assert frame_map.vem_position(1 + scene_fps, scene_fps, vem_fps, 1, 0.0, delay) == pytest.approx(vem_fps + delay)


def test_pick_modes_and_clamping():
    assert frame_map.pick(2.4, 10, "nearest") == (2, 2, 0.0)
    assert frame_map.pick(2.6, 10, "nearest") == (3, 3, 0.0)
    assert frame_map.pick(2.9, 10, "hold") == (2, 2, 0.0)
    i0, i1, w = frame_map.pick(2.25, 10, "linear")
    assert (i0, i1) == (2, 3) and w == pytest.approx(0.25)
    i0, _, w = frame_map.pick(-5, 10, "linear")
    assert i0 == 0 and w == 0.0
    assert frame_map.pick(99, 10, "nearest") == (9, 9, 0.0)
    with pytest.raises(ValueError):
        frame_map.pick(0, 0)
    with pytest.raises(ValueError):
        frame_map.pick(0, 3, "cubic")


def test_rig_arrays_with_changing_light_count(tmp_path):
    rng = np.random.default_rng(2)
    frames = [(0, 0.0, _lights([0, 1, 2], rng)), (1, 0.04, _lights([0, 1], rng)),
              (2, 0.08, _lights([0, 1, 2, 3], rng))]
    arr = rig_arrays.from_frames(frames, fps=25.0, delay_frames=1.5)
    assert arr.ids.tolist() == [0, 1, 2, 3]
    assert arr.present.tolist() == [[1, 1, 1, 0], [1, 1, 0, 0], [1, 1, 1, 1]]
    assert np.all(arr.rgb[1, 2] == 0) and np.all(arr.rgb[0, 3] == 0)
    # An absent light holds its direction (no swing); one not yet born takes its first one.
    assert np.allclose(arr.directions[1, 2], frames[0][2].directions[2])
    assert np.allclose(arr.directions[0, 3], frames[2][2].directions[3])
    for f, (_, _, l) in enumerate(frames):
        back = arr.lights(f)
        assert back.ids.tolist() == l.ids.tolist()
        assert np.allclose(back.rgb, l.rgb) and np.allclose(back.directions, l.directions)
    mid = arr.blend(0, 2, 0.5)
    assert np.allclose(np.linalg.norm(mid.directions, axis=1), 1)
    assert np.allclose(mid.rgb[0], 0.5 * (frames[0][2].rgb[0] + frames[2][2].rgb[0]))
    p = tmp_path / "c.npz"
    rig_arrays.save_npz(p, arr)
    back = rig_arrays.load_npz(p)
    assert back.delay_frames == 1.5 and np.array_equal(back.present, arr.present)
    assert np.allclose(back.rgb, arr.rgb) and list(tmp_path.iterdir()) == [p]
