"""Camera response from bracketed exposures with OpenCV's photo module (Debevec & Malik
1997, Robertson et al. 2003), and the scale that makes the merged radiance absolute.

OpenCV's calibrators return, per 8-bit code, the relative exposure E·Δt that produced it;
the mergers return relative radiance E.  One patch of known luminance in the scene fixes
the scale to W/(m²·sr); for video at a fixed exposure time Δt the camera's response is then
scale·curve/Δt (``to_response``).
"""
from dataclasses import dataclass

import numpy as np

from ..envmap import LUMINANCE_REC709
from ..errors import MapError
from .response import TableResponse, luminance_to_radiance

METHODS = ("debevec", "robertson")


@dataclass
class BracketCalibration:
    method: str
    curve: np.ndarray            # (256, 3) relative E·Δt per code (RGB order)
    scale: float = 1.0           # W/(m²·sr) per relative unit, once set_absolute() ran

    def merge(self, images, times):
        """Relative radiance (H, W, 3) float32 from 8-bit RGB brackets, times in seconds."""
        import cv2

        imgs, t = _check(images, times)
        merger = cv2.createMergeDebevec() if self.method == "debevec" else cv2.createMergeRobertson()
        curve = self.curve.astype(np.float32).reshape(256, 1, 3)
        return merger.process(imgs, t, curve).astype(np.float32)

    def set_absolute(self, merged, region, luminance, units="cd/m2"):
        """Fix ``scale`` from a grey patch: region = (x0, y0, x1, y1) pixels of ``merged``
        (relative) whose true luminance is known.  Returns the scale."""
        x0, y0, x1, y1 = region
        patch = np.asarray(merged, np.float64)[y0:y1, x0:x1]
        if patch.size == 0:
            raise MapError(f"reference region {region} is empty")
        y_rel = float((patch @ LUMINANCE_REC709).mean())
        target = float(luminance_to_radiance(luminance)) if units == "cd/m2" else float(luminance)
        if not y_rel > 0:
            raise MapError(f"reference region {region} is black in the merged image")
        self.scale = target / y_rel
        return self.scale

    def absolute(self, merged):
        return (np.asarray(merged, np.float32) * np.float32(self.scale)).astype(np.float32)

    def to_response(self, exposure_time):
        """Response of single frames shot at ``exposure_time`` s: W/(m²·sr) per code."""
        return TableResponse(self.scale * self.curve / float(exposure_time))

    def to_dict(self):
        return {"method": self.method, "curve": self.curve.tolist(), "scale": self.scale}


def _check(images, times):
    imgs = [np.ascontiguousarray(i) for i in images]
    t = np.asarray(times, np.float32).reshape(-1)
    if len(imgs) < 2 or len(imgs) != len(t):
        raise MapError(f"need ≥ 2 brackets with one exposure time each; got {len(imgs)} images, {len(t)} times")
    shapes = {i.shape for i in imgs}
    if len(shapes) != 1 or any(i.dtype != np.uint8 or i.ndim != 3 or i.shape[2] != 3 for i in imgs):
        raise MapError(f"brackets must be 8-bit 3-channel images of one size; got {sorted(shapes)}")
    if np.any(t <= 0):
        raise MapError("exposure times must be positive")
    return imgs, t


def calibrate_brackets(images, times, method="debevec", samples=200, lam=10.0, seed=0):
    """Recover the camera's response curve from 8-bit RGB brackets of a static scene."""
    import cv2

    if method not in METHODS:
        raise MapError(f"method {method!r}; expected one of {METHODS}")
    imgs, t = _check(images, times)
    if method == "debevec":
        cv2.setRNGSeed(seed)
        cal = cv2.createCalibrateDebevec(samples=samples, lambda_=lam, random=False)
    else:
        cal = cv2.createCalibrateRobertson(max_iter=50, threshold=1e-3)
    curve = cal.process(imgs, t).reshape(256, 3).astype(np.float64)
    return BracketCalibration(method, curve)
