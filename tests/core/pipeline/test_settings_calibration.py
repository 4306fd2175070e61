"""The panel's camera preset and sun extraction reach the pipeline the add-on samples from."""
import numpy as np

from vem_lights.core.pipeline.build import make_pipeline, make_source, make_temporal
from vem_lights.core.pipeline.settings import Settings
from vem_lights.core import envmap, paths
from vem_lights.core.acquisition.open_source import read_image
from vem_eval import synthetic
from vem_lights.core.calibration.camera_preset import load_preset


def _write_exr(path, rgb):
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(rgb.shape[1], rgb.shape[0], 3, oiio.FLOAT))
    out.write_image(np.ascontiguousarray(rgb))
    out.close()


def test_mirror_ball_image_through_the_camera_preset(tmp_path):
    world = read_image(paths.bundled_hdri("sunset"))
    world[~np.isfinite(world) | (world < 0)] = 0
    preset = load_preset("mirror_ball_1024")
    rays, ok = synthetic.rays_mirror_ball(1024, 1024, 511.5, 511.5, 500.0)
    probe = synthetic.render_probe(world, rays, ok, orientation=preset.orientation)
    path = str(tmp_path / "ball.exr")
    _write_exr(path, probe)

    s = Settings(source_kind="IMAGE", source_path=path, calibration="mirror_ball_1024")
    frame = make_source(s).frame(0).rgb
    assert frame.shape == (256, 512, 3)
    # The sun lands where it is in the world map (brightest pixel, within two map pixels).
    dirs = envmap.pixel_directions("latlong", 512, 256)
    lum = frame @ envmap.LUMINANCE_REC709
    wl = envmap.box_downsample(world, 2) @ envmap.LUMINANCE_REC709
    got = dirs[np.unravel_index(np.argmax(lum), lum.shape)]
    want = dirs[np.unravel_index(np.argmax(wl), wl.shape)]
    assert np.degrees(np.arccos(np.clip(got @ want, -1, 1))) < 1.5
    # And the whole pipeline samples lights from it.
    p = make_pipeline(Settings(source_kind="IMAGE", source_path=path, calibration="mirror_ball_1024",
                               light_count=16))
    (_, _, lights), = list(p.frames(0))[:1]
    assert len(lights) == 16 and lights.strength.sum() > 0


def test_sun_extraction_switches_the_tracked_sources():
    on = make_temporal(Settings())          # the default: source lights on
    assert on.tracker.sources is True
    off = make_temporal(Settings(fir_preset="fir_25fps", sun_extraction=False))
    assert off.tracker.sources is False
