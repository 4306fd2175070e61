"""A PNG of light positions over the (tone-mapped) lat-long map, for checking a rig by eye."""
import numpy as np

from .envmap import LUMINANCE_REC709, direction_to_uv


def tonemap_srgb(rgb, exposure=None):
    """Global Reinhard on luminance, then sRGB encoding; returns uint8 (H, W, 3)."""
    rgb = np.nan_to_num(np.asarray(rgb, dtype=np.float64), nan=0.0, posinf=0.0, neginf=0.0).clip(0)
    lum = rgb @ LUMINANCE_REC709
    key = np.exp(np.mean(np.log(lum + 1e-6)))
    scale = (0.18 / key) if exposure is None else exposure
    l = lum * scale
    ld = l / (1.0 + l)
    out = rgb * np.where(lum > 0, ld / np.where(lum > 0, lum, 1.0), 0.0)[..., None]
    out = np.clip(out, 0.0, 1.0)
    srgb = np.where(out <= 0.0031308, 12.92 * out, 1.055 * np.power(out, 1 / 2.4) - 0.055)
    return (srgb * 255.0 + 0.5).astype(np.uint8)


def draw_lights(image, lights, colour=(40, 255, 40)):
    """Rings on an (H, W, 3) uint8 lat-long image at each light's direction, radius ∝ √power."""
    img = image.copy()
    h, w = img.shape[:2]
    u, f = direction_to_uv(lights.directions, "latlong")
    s = lights.strength
    smax = s.max() if len(s) and s.max() > 0 else 1.0
    yy, xx = np.mgrid[0:h, 0:w]
    for ui, fi, si in zip(u, f, s):
        cx, cy = ui * w, fi * h
        r = 2.0 + 6.0 * np.sqrt(si / smax)
        dx = np.minimum(np.abs(xx - cx), w - np.abs(xx - cx))  # wrap across φ = 0
        d = np.hypot(dx, yy - cy)
        ring = (d >= r - 1.0) & (d <= r + 0.6)
        img[ring] = colour
    return img


def write_png(path, image):
    """Write a uint8 (H, W, 3) image as PNG with OpenImageIO."""
    import OpenImageIO as oiio

    out = oiio.ImageOutput.create(path)
    if out is None:
        raise OSError(f"{path}: cannot create PNG writer ({oiio.geterror()})")
    spec = oiio.ImageSpec(image.shape[1], image.shape[0], 3, oiio.UINT8)
    if not out.open(path, spec):
        raise OSError(f"{path}: cannot open for writing ({out.geterror()})")
    ok = out.write_image(np.ascontiguousarray(image))
    out.close()
    if not ok:
        raise OSError(f"{path}: write failed")
