"""Camera presets: one JSON file per probe camera in presets/cameras/.

  {"format": "vem-lights camera preset", "version": 1, "name": …, "description": …,
   "geometry":    a camera model (camera_models.to_dict(): model, image_size, K, D, fov_deg…,
                  plus rms_px and views from calibration),
   "orientation": {"up": […], "azimuth_deg": …} or {"matrix": 3×3},
   "photometric": a response (response.to_dict(): linear, log, table or srgb),
   "mask":        optional image file (nonzero = environment), relative to the preset}
"""
import json
import os
from dataclasses import dataclass

from ..acquisition.camera_models import CameraModel, model_from_dict
from ..acquisition.orientation import Orientation
from ..errors import SourceError
from .response import response_from_dict

FORMAT = "vem-lights camera preset"
VERSION = 1


@dataclass
class CameraPreset:
    name: str
    model: CameraModel
    orientation: Orientation
    response: object = None
    mask_path: str = None
    description: str = ""

    def mask(self):
        """The mask image (H, W) uint8, or None."""
        if not self.mask_path:
            return None
        import cv2

        m = cv2.imread(self.mask_path, cv2.IMREAD_GRAYSCALE)
        if m is None:
            raise SourceError(f"{self.mask_path}: mask image cannot be read")
        return m


def cameras_dir():
    from ..paths import presets_dir

    return os.path.join(presets_dir(), "cameras")


def save_preset(path, name, geometry, orientation=None, photometric=None, mask=None, description=""):
    """Write a preset; ``geometry`` is a CameraModel or its dict (with calibration stats)."""
    geo = geometry.to_dict() if isinstance(geometry, CameraModel) else dict(geometry)
    doc = {"format": FORMAT, "version": VERSION, "name": name, "description": description,
           "geometry": geo, "orientation": (orientation or Orientation()).to_dict()}
    if photometric is not None:
        doc["photometric"] = photometric.to_dict() if hasattr(photometric, "to_dict") else dict(photometric)
    if mask:
        doc["mask"] = mask
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    return path


def load_preset(path_or_name):
    """A preset by file path, or by name from presets/cameras/<name>.json."""
    path = path_or_name
    if not os.path.isfile(path):
        path = os.path.join(cameras_dir(), f"{path_or_name}.json")
    if not os.path.isfile(path):
        raise SourceError(f"camera preset {path_or_name!r} not found (looked in {cameras_dir()})")
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise SourceError(f"{path}: not a readable JSON camera preset ({e})") from None
    if doc.get("format") != FORMAT or doc.get("version") != VERSION:
        raise SourceError(f"{path}: not a '{FORMAT}' version {VERSION} file")
    try:
        model = model_from_dict(doc["geometry"])
        orient = Orientation.from_dict(doc.get("orientation"))
        resp = response_from_dict(doc["photometric"]) if "photometric" in doc else None
    except (KeyError, TypeError, ValueError) as e:
        raise SourceError(f"{path}: invalid preset ({type(e).__name__}: {e})") from None
    mask = os.path.join(os.path.dirname(path), doc["mask"]) if doc.get("mask") else None
    return CameraPreset(doc.get("name", os.path.basename(path)), model, orient, resp, mask,
                        doc.get("description", ""))
