"""Photometric responses: camera values → absolute radiance W/(m²·sr), per channel.

A camera value is normalised to [0, 1] (code / (levels − 1) for integer data).  Every
response offers ``to_radiance(values)`` and ``lut(levels)`` ((levels, 3) float32, what the
video source applies with cv2.LUT), and round-trips through ``to_dict``/``response_from_dict``
(the 'photometric' block of a camera preset).

Luminance → radiance: a grey patch of luminance Y (cd/m²) has radiance Y / 683 W/(m²·sr)
(683 lm/W, the luminous efficacy Blender also uses for its light units).
"""
import numpy as np

from ..errors import MapError

LUMINOUS_EFFICACY = 683.0   # lm/W


def luminance_to_radiance(y_cd_m2):
    return np.asarray(y_cd_m2, dtype=np.float64) / LUMINOUS_EFFICACY


class _Response:
    units = "W/(m²·sr)"

    def lut(self, levels=256):
        v = np.arange(levels, dtype=np.float64) / (levels - 1)
        return self.to_radiance(np.repeat(v[:, None], 3, axis=1)).astype(np.float32)


class LinearResponse(_Response):
    """Linear data (EXR from a linear camera) scaled to absolute: L = scale·value."""

    kind = "linear"

    def __init__(self, scale=1.0):
        self.scale = np.broadcast_to(np.asarray(scale, np.float64), (3,)).copy()

    def to_radiance(self, values):
        return (np.asarray(values, np.float64) * self.scale).astype(np.float32)

    def to_dict(self):
        return {"model": self.kind, "scale": self.scale.tolist()}


class LogResponse(_Response):
    """The paper's logarithmic sensor (HDRC, Section 5.1): value = a + b·ln L per channel,
    so L = exp((value − a)/b)."""

    kind = "log"

    def __init__(self, a, b):
        self.a = np.broadcast_to(np.asarray(a, np.float64), (3,)).copy()
        self.b = np.broadcast_to(np.asarray(b, np.float64), (3,)).copy()
        if np.any(self.b <= 0):
            raise MapError(f"log response slope must be positive, got {self.b.tolist()}")

    def to_radiance(self, values):
        return np.exp((np.asarray(values, np.float64) - self.a) / self.b).astype(np.float32)

    def to_values(self, radiance):
        """Inverse: the camera value of a radiance (for simulation and checks)."""
        return self.a + self.b * np.log(np.asarray(radiance, np.float64))

    def to_dict(self):
        return {"model": self.kind, "a": self.a.tolist(), "b": self.b.tolist()}


class TableResponse(_Response):
    """A measured curve: radiance of each code, (levels, 3) (Debevec/Robertson, scaled)."""

    kind = "table"

    def __init__(self, table):
        t = np.asarray(table, np.float64)
        if t.ndim != 2 or t.shape[1] != 3 or t.shape[0] < 2:
            raise MapError(f"response table must be (levels, 3), got {t.shape}")
        self.table = t

    def to_radiance(self, values):
        v = np.asarray(values, np.float64)
        n = self.table.shape[0]
        x = np.linspace(0.0, 1.0, n)
        out = np.empty(v.shape, np.float64)
        for c in range(3):
            out[..., c] = np.interp(v[..., c], x, self.table[:, c])
        return out.astype(np.float32)

    def lut(self, levels=256):
        if levels == self.table.shape[0]:
            return self.table.astype(np.float32)
        return super().lut(levels)

    def to_dict(self):
        return {"model": self.kind, "table": self.table.tolist()}


def response_from_dict(spec):
    spec = dict(spec or {})
    kind = spec.pop("model", None)
    if kind == "linear":
        return LinearResponse(spec.get("scale", 1.0))
    if kind == "log":
        return LogResponse(spec["a"], spec["b"])
    if kind == "table":
        return TableResponse(spec["table"])
    if kind == "srgb":
        from ..acquisition.video_source import SrgbResponse
        return SrgbResponse()
    raise MapError(f"unknown photometric model {kind!r}; expected linear, log, table or srgb")
