"""Every shipped camera preset loads, builds a remap table and has a usable response."""
import glob
import json
import os

import numpy as np
import pytest

from vem_lights.core.acquisition.remap_table import RemapTable
from vem_lights.core.calibration.camera_preset import cameras_dir, load_preset
from vem_lights.core.errors import SourceError

PRESETS = sorted(glob.glob(os.path.join(cameras_dir(), "*.json")))


def test_presets_are_shipped():
    assert len(PRESETS) >= 2


@pytest.mark.parametrize("path", PRESETS, ids=os.path.basename)
def test_preset_loads_and_remaps(path):
    pre = load_preset(os.path.splitext(os.path.basename(path))[0])
    t = RemapTable(pre.model, "polar_hemi", 90, 23, orientation=pre.orientation, mask=pre.mask())
    assert t.seen_solid_angle() > 0.5 * 2 * np.pi
    lut = pre.response.lut(256)
    assert lut.shape == (256, 3) and np.all(np.diff(lut[:, 1]) > 0)


def test_broken_presets_are_clear_errors(tmp_path):
    with pytest.raises(SourceError, match="camera preset 'nope' not found"):
        load_preset("nope")
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"format": "vem-lights camera preset", "version": 1,
                             "geometry": {"model": "equidistant"}}))
    with pytest.raises(SourceError, match=r"bad.json: invalid preset \(KeyError"):
        load_preset(str(p))
    p.write_text("{")
    with pytest.raises(SourceError, match="not a readable JSON"):
        load_preset(str(p))
