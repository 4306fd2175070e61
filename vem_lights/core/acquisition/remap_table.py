"""Remap tables: source image → the sampler's 'latlong' or 'polar_hemi' map, built once.

A table holds, for every output sub-pixel, the source pixel it reads (cv2.remap maps, fixed
point) and a weight.  Per frame the work is one optional box prefilter of the source, one
cv2.remap, and, when supersampling, one multiply and one cv2.resize(INTER_AREA).

Energy: a map holds radiance (per steradian), so resampling is a weighted average, never a
sum.  An output pixel averages its ss×ss sub-samples weighted by their exact solid angles
(envmap.pixel_solid_angles of the supersampled grid) and by the validity mask (inside the
lens's field of view, not masked as camera or tripod).  A pixel whose sub-samples are all
invalid is 0 and has coverage 0; ``coverage`` says what fraction of each output pixel's
solid angle was seen, so the caller knows which part of the sphere is measured.
"""
import numpy as np

from .. import envmap
from ..errors import MapError
from .orientation import Orientation

MAX_SUPERSAMPLE = 8


def auto_factors(model, layout, width, height):
    """(prefilter, supersample) so that one remapped sample spans about one source pixel.

    The output pixel's angular size over the source pixel's is the density ratio.  The
    source is first box-averaged by ``prefilter`` (a power of two, by exact 2×2 halvings:
    cheap, done before remapping), and the rest is made up by ss×ss supersampling of the
    output, so no source detail (a sun of a few pixels) falls between samples."""
    out_angle = max(envmap.theta_span(layout) / height, 2.0 * np.pi / width)
    ratio = out_angle / model.pixel_angle_rad()
    prefilter = 1 if model.wrap_x else int(2 ** np.floor(np.log2(max(ratio, 1.0))))
    ss = int(np.clip(np.ceil(ratio / prefilter - 1e-6), 1, MAX_SUPERSAMPLE))
    return prefilter, ss


def output_directions(layout, width, height):
    """Unit world direction of every pixel centre of a map, (H, W, 3), as envmap.py defines them."""
    return envmap.pixel_directions(layout, width, height)


class RemapTable:
    """Resampling of one camera's images into a sampler map.

    Parameters
    ----------
    model : camera_models.CameraModel
        The source image's geometry (its size fixes the frame size this table accepts).
    layout : 'latlong' | 'polar_hemi'
        The output map, exactly as envmap.py defines it.
    width, height : int
        Output size in pixels (the paper's polar map is 360×90).
    orientation : Orientation, optional
        Native frame → Blender world; default identity (upright).
    mask : (H_src, W_src) array, optional
        Source-space mask, nonzero where the environment is seen (zero over camera, tripod,
        operator).  Looked up at full resolution.
    supersample, prefilter : int, optional
        Override auto_factors().
    """

    def __init__(self, model, layout="polar_hemi", width=360, height=90, orientation=None,
                 mask=None, supersample=None, prefilter=None, fixed_point=True):
        import cv2

        envmap.layout_code(layout)
        self.model, self.layout = model, layout
        self.width, self.height = int(width), int(height)
        self.orientation = orientation or Orientation()
        p_auto, ss_auto = auto_factors(model, layout, self.width, self.height)
        self.prefilter = int(prefilter or p_auto)
        self.supersample = int(supersample or ss_auto)
        if self.prefilter not in (1, 2, 4, 8, 16, 32) or not 1 <= self.supersample <= 16:
            raise MapError(f"prefilter {self.prefilter} (a power of two up to 32) / supersample "
                           f"{self.supersample} (1..16) out of range")
        ss, p = self.supersample, self.prefilter
        sw, sh = self.width * ss, self.height * ss

        # World directions of the output sub-pixels, rotated into the source's native frame.
        world = output_directions(layout, sw, sh).reshape(-1, 3)
        x, y, valid = model.project(self.orientation.to_native(world))
        if mask is not None:
            valid &= self._mask_lookup(mask, x, y)
        self.map_x = x.reshape(sh, sw).astype(np.float32)   # full-resolution source pixels
        self.map_y = y.reshape(sh, sw).astype(np.float32)
        self.valid = valid.reshape(sh, sw)

        # Only the bounding box of what is read is prefiltered (a fisheye's image circle is
        # narrower than a 16:9 sensor), cropped to a multiple of the prefilter.
        self._crop = None
        px, py = self.map_x.astype(np.float64), self.map_y.astype(np.float64)
        if p > 1 or not model.wrap_x:
            self._crop = self._crop_box(p)
            x0, y0 = self._crop[0], self._crop[1]
            px, py = (px - x0 + 0.5) / p - 0.5, (py - y0 + 0.5) / p - 0.5
        # Invalid samples have weight 0, so where they read does not matter.  Valid ones at
        # the image's edge read replicated edge pixels (never black from outside the image);
        # a lat-long source wraps across its left/right seam.
        self._border = cv2.BORDER_WRAP if model.wrap_x else cv2.BORDER_REPLICATE
        px = np.where(self.valid, px, 0.0).astype(np.float32)
        py = np.where(self.valid, py, 0.0).astype(np.float32)
        if fixed_point:
            # 1/32-pixel fixed point: about twice as fast, at most 1/64 px off.
            self._m1, self._m2 = cv2.convertMaps(px, py, cv2.CV_16SC2)
        else:
            self._m1, self._m2 = px, py

        omega_sub = envmap.pixel_solid_angles(layout, sw, sh)            # (sh,) sr
        w = self.valid * omega_sub[:, None]
        block = w.reshape(self.height, ss, self.width, ss).sum(axis=(1, 3))
        omega_out = envmap.pixel_solid_angles(layout, self.width, self.height)[:, None]
        self.coverage = (block / omega_out).astype(np.float32)           # seen fraction, [0, 1]
        self._w3 = None
        self._inv3 = None
        if ss > 1:
            # resize(INTER_AREA) takes the block mean, so weights are normalised by it.
            mean_w = block / (ss * ss)
            self._w3 = np.repeat(w.astype(np.float32)[:, :, None], 3, axis=2)
            inv = np.divide(1.0, mean_w, out=np.zeros_like(mean_w), where=mean_w > 0)
            self._inv3 = np.repeat(inv.astype(np.float32)[:, :, None], 3, axis=2)
        elif not self.valid.all():
            self._w3 = np.repeat(self.valid.astype(np.float32)[:, :, None], 3, axis=2)

    def _crop_box(self, p):
        """(x0, y0, x1, y1) source pixels read by the table, widened to multiples of p."""
        w, h = self.model.width, self.model.height
        if self.model.wrap_x or not self.valid.any():
            x0, y0, x1, y1 = 0, 0, w, h
        else:
            vx, vy = self.map_x[self.valid], self.map_y[self.valid]
            x0 = max(0, int(np.floor(vx.min())) - 1)
            y0 = max(0, int(np.floor(vy.min())) - 1)
            x1 = min(w, int(np.ceil(vx.max())) + 2)
            y1 = min(h, int(np.ceil(vy.max())) + 2)
        # Grow to whole p×p blocks, shifting inwards at the image edges.
        cw, ch = -(-(x1 - x0) // p) * p, -(-(y1 - y0) // p) * p
        x0, y0 = max(0, min(x0, w - cw)), max(0, min(y0, h - ch))
        cw, ch = min(cw, w - x0) // p * p, min(ch, h - y0) // p * p
        return x0, y0, x0 + cw, y0 + ch

    def _prefiltered(self, src):
        """The cropped source, box-averaged by the prefilter with exact 2×2 halvings
        (cv2.resize INTER_LINEAR at exactly half size averages each 2×2 block)."""
        import cv2

        x0, y0, x1, y1 = self._crop
        img = src[y0:y1, x0:x1]
        f = self.prefilter
        while f > 1:
            img = cv2.resize(img, (img.shape[1] // 2, img.shape[0] // 2), interpolation=cv2.INTER_LINEAR)
            f //= 2
        return img

    def _mask_lookup(self, mask, x, y):
        m = np.asarray(mask)
        if m.ndim == 3:
            m = m[..., 0]
        if m.shape != (self.model.height, self.model.width):
            raise MapError(f"mask is {m.shape[1]}×{m.shape[0]} but the source is "
                           f"{self.model.width}×{self.model.height}")
        xi = np.clip(np.rint(x), 0, self.model.width - 1).astype(np.intp)
        yi = np.clip(np.rint(y), 0, self.model.height - 1).astype(np.intp)
        return m[yi, xi] > 0

    @property
    def source_size(self):
        return self.model.width, self.model.height

    def seen_solid_angle(self):
        """Solid angle (sr) of the output map that the source covers."""
        omega = envmap.pixel_solid_angles(self.layout, self.width, self.height)
        return float((self.coverage * omega[:, None]).sum())

    def apply(self, rgb, frame_name="frame"):
        """Resample one (H_src, W_src, 3) float32 linear frame; returns (height, width, 3) float32
        radiance in the same units (W/(m²·sr) once calibrated)."""
        import cv2

        src = np.asarray(rgb)
        if src.ndim != 3 or src.shape[2] != 3 or src.shape[:2] != (self.model.height, self.model.width):
            raise MapError(f"{frame_name}: shape {src.shape} does not match the remap table's source "
                           f"{self.model.width}×{self.model.height}×3")
        if src.dtype != np.float32:
            src = src.astype(np.float32)
        if self._crop is not None:
            src = self._prefiltered(src)
        out = cv2.remap(src, self._m1, self._m2, cv2.INTER_LINEAR, borderMode=self._border)
        if self.supersample > 1:
            cv2.multiply(out, self._w3, dst=out)
            out = cv2.resize(out, (self.width, self.height), interpolation=cv2.INTER_AREA)
            cv2.multiply(out, self._inv3, dst=out)
        elif self._w3 is not None:
            cv2.multiply(out, self._w3, dst=out)
        return out

    def describe(self):
        return (f"{self.model.kind} {self.model.width}×{self.model.height} → {self.layout} "
                f"{self.width}×{self.height} (prefilter {self.prefilter}, supersample {self.supersample}, "
                f"coverage {self.seen_solid_angle():.3f} sr)")
