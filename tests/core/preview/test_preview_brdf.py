"""The preview's specular layer (core/preview/brdf.py) against brute-force integrals: the albedo
table against a dense hemisphere quadrature, the real dielectric Fresnel at known values, and
the disc split (spec_disc) against a dense quadrature over a Sun's disc on seeded families of
normals, views, roughness and disc sizes; the disc's parts (disc_parts) against their closed
forms."""
import numpy as np
import pytest

from vem_lights.core.preview import brdf, disc_parts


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


def _disc_quadrature(n, v, d, half, alpha, nu):
    """∫ f cos L dω over the disc (radiance 1/(π sin²a)) by the midpoint rule on nu × 2nu cells
    of equal solid angle (rings in 1 − cos θ, sectors in azimuth), per (normal, view) pair."""
    t, b = disc_parts.tangent_frame(d)
    ct = 1.0 - (np.arange(nu) + 0.5) / nu * (1.0 - np.cos(half))
    st = np.sqrt(1.0 - ct * ct)
    ph = (np.arange(2 * nu) + 0.5) / (2 * nu) * 2 * np.pi
    ls = (ct[:, None, None] * d + st[:, None, None] * (np.cos(ph)[None, :, None] * t
                                                          + np.sin(ph)[None, :, None] * b)).reshape(-1, 3)
    k = 2 * (1 - np.cos(half)) / np.sin(half) ** 2          # Ω / (π sin²a)
    return np.array([_ggx_cos(n[i], v[i], ls, alpha, 0.04).mean() * k for i in range(len(n))])


def _pairs(d, rng, m=100):
    """(normals, views) of m random pairs near the highlight of direction d (view above 0.05)."""
    n = d + rng.normal(scale=0.6, size=(m, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    r = n + rng.normal(scale=0.5, size=(m, 3))
    v = 2 * (r * n).sum(1, keepdims=True) * n - d
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    ok = (v * n).sum(1) > 0.05
    return n[ok], v[ok]


# Bound of the specular lobe over a disc the split resolves (brdf.disc_rings below MAX_RINGS,
# or its criterion, WIDEN·tan²(centre radius) ≤ RESOLVE·α², met there): the bound on the glossy
# preview against Cycles, 10 %. Where MAX_RINGS leaves parts wider than the lobe (a sharp lobe
# on a very wide disc) the split must still do better than the lobe taken at the disc's centre.
RESOLVED_BOUND = 0.10


@pytest.mark.parametrize("seed", [1, 2])
def test_spec_disc_against_a_dense_quadrature_over_the_disc(seed):
    """Σ|S − I| / Σ I over ≤ 100 random (normal, view) pairs near a Sun's highlight, I the disc
    integral by a 96 × 192 midpoint rule whose own error (against 48 × 96, same run) must be
    ≤ 1 %, for α ∈ [0.05, 0.5] and discs of 0.5°–45° radius: RESOLVED_BOUND where the split
    resolves the lobe, else below the error of the point evaluation (no split)."""
    rng = np.random.default_rng(seed)
    for trial in range(12):
        alpha = rng.uniform(0.05, 0.5)
        half = np.radians(rng.choice([0.5, 2.0, 10.0, 25.0, 45.0]))
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        n, v = _pairs(d, rng)
        gloss = np.tile([alpha, 0.04, 0.0], (len(n), 1))
        ks = np.full((len(n), 3), 0.04)
        s2 = np.sin(half) ** 2
        got = brdf.spec_disc(n, v, d, s2, ks, gloss)[:, 0]
        point = brdf.spec_disc(n, v, d, 0.0, ks, gloss)[:, 0]
        want = _disc_quadrature(n, v, d, half, alpha, 96)
        coarse = _disc_quadrature(n, v, d, half, alpha, 48)
        floor = np.abs(coarse - want).sum() / want.sum()
        err = np.abs(got - want).sum() / want.sum()
        err_point = np.abs(point - want).sum() / want.sum()
        rings = brdf.disc_rings(s2, alpha)
        resolved = rings < brdf.MAX_RINGS or \
            brdf.WIDEN * np.tan(disc_parts.centre_radius(half, rings)) ** 2 <= brdf.RESOLVE * alpha * alpha
        what = (seed, trial, round(alpha, 3), np.degrees(half), rings, resolved, err, err_point, floor)
        print(f"alpha {alpha:.2f} half {np.degrees(half):4.1f} rings {rings} resolved {resolved}: "
              f"split {err:.3f} point {err_point:.3f} quadrature floor {floor:.4f}")
        assert floor <= 0.01, what
        if resolved:
            assert err <= RESOLVED_BOUND, what
        else:
            assert err < err_point, what
