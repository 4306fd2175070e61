"""Well-spread unit vectors for evaluating lighting (spherical Fibonacci lattice)."""
import numpy as np


def fibonacci_sphere(m=256):
    """M unit vectors (M, 3), near-uniform on the sphere: z = 1 − (2i + 1)/M, φ = i·golden angle.

    Reference: González, "Measurement of areas on a sphere using Fibonacci and latitude–longitude
    lattices", Math. Geosci. 2010. Deterministic, so every benchmark uses the same normals."""
    if int(m) != m or m < 1:
        raise ValueError(f"number of normals must be a positive integer, got {m!r}")
    i = np.arange(int(m), dtype=np.float64)
    z = 1.0 - (2.0 * i + 1.0) / m
    phi = i * np.pi * (3.0 - np.sqrt(5.0))
    s = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)
