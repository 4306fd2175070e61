"""The preview's specular layer (core/preview/brdf.py) against brute-force integrals: the albedo
table against a dense hemisphere quadrature, the real dielectric Fresnel at known values, and
the disc split (spec_disc) against Monte Carlo over a Sun's disc on seeded families of normals,
views, roughness and disc sizes."""
import numpy as np
import pytest

from vem_lights.core.preview import brdf


def _ggx_cos(n, v, l, alpha, f0):
    """f·cos θ_l of the dielectric layer, GGX + height-correlated Smith + real Fresnel."""
    a2 = alpha * alpha
    cl, cv = l @ n, v @ n
    h = v + l
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    g = 1.0 / (1.0 + brdf.smith_lambda(cl, a2) + brdf.smith_lambda(cv, a2))
    f = brdf.fresnel_dielectric(h @ v, brdf.ior_from_f0(f0))
    return np.where((cl > 0) & (cv > 0), f * brdf.ggx_d(h @ n, a2) * g / (4 * cv), 0.0)


def test_fresnel_dielectric_known_values():
    assert brdf.fresnel_dielectric(1.0, 1.5) == pytest.approx(0.04, abs=1e-12)
    assert brdf.fresnel_dielectric(0.0, 1.5) == pytest.approx(1.0, abs=1e-12)
    # 60° incidence on glass (η 1.5): Rs 0.1774, Rp 0.0017 → 0.0896.
    assert brdf.fresnel_dielectric(0.5, 1.5) == pytest.approx(0.0895, abs=5e-4)
    assert brdf.ior_from_f0(0.04) == pytest.approx(1.5)


@pytest.mark.parametrize("mu,rough", [(1.0, 0.3), (0.5, 0.3), (0.1, 0.3), (0.7, 0.6), (0.3, 0.9)])
def test_albedo_table_against_a_dense_quadrature(mu, rough):
    alpha = rough * rough
    v = np.array([np.sqrt(1 - mu * mu), 0.0, mu])
    nt, nph = 1500, 600
    th = (np.arange(nt) + 0.5) / nt * np.pi / 2
    ph = (np.arange(nph) + 0.5) / nph * 2 * np.pi
    t, p = np.meshgrid(th, ph, indexing="ij")
    l = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    dw = (np.sin(t) * (np.pi / 2 / nt) * (2 * np.pi / nph)).ravel()
    n = np.array([0.0, 0.0, 1.0])
    e, a = brdf.albedo_lookup(brdf.albedo_table(), mu, alpha, 0.04)
    want_a = (_ggx_cos(n, v, l, alpha, 0.04) * dw).sum()
    want_e = (_ggx_cos(n, v, l, alpha, 1.0 - 1e-9) * dw).sum()      # F → 1
    assert float(a) == pytest.approx(want_a, rel=0.03, abs=2e-3)
    assert float(e) == pytest.approx(want_e, rel=0.02)


def _cone(d, half, m, rng):
    ct = 1 - rng.uniform(size=m) * (1 - np.cos(half))
    st = np.sqrt(1 - ct * ct)
    ph = rng.uniform(0, 2 * np.pi, m)
    t = np.cross(d, [0.3, 0.5, 0.8])
    t /= np.linalg.norm(t)
    b = np.cross(d, t)
    return ct[:, None] * d + st[:, None] * (np.cos(ph)[:, None] * t + np.sin(ph)[:, None] * b)


@pytest.mark.parametrize("seed", [1, 2])
def test_spec_disc_against_monte_carlo_over_the_disc(seed):
    """Σ|S − MC| / Σ MC over ≤ 150 random (normal, view) pairs near a Sun's highlight, MC 3000
    directions over the disc at radiance 1/(π sin²a), α ∈ [0.05, 0.5]: ≤ 3 % for discs of ≤ 2°
    radius (a point's lobe); wider, the seven-part split is measured at 2–8 % (10°, α ≥ 0.2)
    up to 17–37 % (25°–45° near the highlight), so it must stay ≤ 40 % and at most 0.6 of the
    error of the lobe taken at the disc's centre (the point Sun), computed in the same run."""
    rng = np.random.default_rng(seed)
    for trial in range(12):
        alpha = rng.uniform(0.05, 0.5)
        half = np.radians(rng.choice([0.5, 2.0, 10.0, 25.0, 45.0]))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        n = d + rng.normal(scale=0.6, size=(150, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        r = n + rng.normal(scale=0.5, size=(150, 3))
        v = 2 * (r * n).sum(1, keepdims=True) * n - d
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        ok = (v * n).sum(1) > 0.05
        n, v = n[ok], v[ok]
        gloss = np.tile([alpha, 0.04, 0.0], (len(n), 1))
        ks = np.full((len(n), 3), 0.04)
        got = brdf.spec_disc(n, v, d, np.sin(half) ** 2, ks, gloss)[:, 0]
        point = brdf.spec_disc(n, v, d, 0.0, ks, gloss)[:, 0]
        ls = _cone(d, half, 3000, rng)
        k = 2 * (1 - np.cos(half)) / np.sin(half) ** 2
        want = np.array([_ggx_cos(n[i], v[i], ls, alpha, 0.04).mean() * k for i in range(len(n))])
        err = np.abs(got - want).sum() / want.sum()
        err_point = np.abs(point - want).sum() / want.sum()
        print(f"alpha {alpha:.2f} half {np.degrees(half):4.1f}: split {err:.3f} point {err_point:.3f}")
        what = (seed, trial, alpha, np.degrees(half), err, err_point)
        if half <= np.radians(2.0):
            assert err <= 0.03, what
        else:
            assert err <= 0.40 and err <= 0.6 * err_point, what
