"""Gradation curves (SPEC section 2): sampling, number/mass bases, D-values, and bad curves."""
import numpy as np
import pytest
from scipy import stats

import granpack
from granpack.gradation import G, M, S, Gradation, stats_of_radii


def test_presets():
    rng = np.random.default_rng(0)
    assert np.all(S.sample(50, rng, 0.04)[0] == 0.04)
    r, _ = M.sample(20_000, rng, 0.15)
    sizes, counts = np.unique(r, return_counts=True)
    np.testing.assert_array_equal(sizes, 0.15 * np.array([0.25, 0.5, 1.0]))
    np.testing.assert_allclose(counts / counts.sum(), [0.5, 0.3, 0.2], atol=0.015)
    r, _ = G.sample(1000, rng, 0.08)
    assert r.min() >= 0.008 and r.max() <= 0.08


@pytest.mark.parametrize("basis", ["number", "mass"])
def test_sampled_radii_follow_the_curve(basis):
    """Kolmogorov-Smirnov goodness of fit with a fixed seed, for a continuous curve in both bases."""
    g = Gradation([0.0, 0.2, 0.5, 1.0], [0.0, 0.0, 0.6, 1.0], basis=basis)
    r, _ = g.sample(5000, np.random.default_rng(1), 1.0)
    assert stats.kstest(r, lambda d: g.cdf(d, "number")).pvalue > 0.01
    if basis == "mass":  # the sampled disks reproduce the mass fractions
        m = r**2
        for d in (0.3, 0.4, 0.5, 0.7):
            assert abs(m[r <= d].sum() / m.sum() - g.cdf(d, "mass")) < 0.02
            # the tabulated curve itself is linear in mass between its points
        np.testing.assert_allclose(g.cdf([0.35, 0.5, 0.75], "mass"), [0.3, 0.6, 0.8], rtol=0, atol=1e-15)


def reference_cdf(sizes, fractions, curve_basis, basis):
    """F(d) from the number density the tabulated curve implies, written from SPEC section 2
    without the package's piece algebra: a vertical step is an atom; between points F is
    linear, so its density is constant in the curve's basis (number density rho, or mass density
    rho, i.e. number density rho / d^2); mass is d^2 per disk. Integrals by elementary calculus."""
    d, f = np.asarray(sizes, float), np.asarray(fractions, float)
    atoms, parts = [], []
    for k in range(d.size - 1):
        w = f[k + 1] - f[k]
        if w <= 0:
            continue
        if d[k] == d[k + 1]:  # number of disks in an atom: its weight, or its mass / d^2
            atoms.append((d[k], w if curve_basis == "number" else w / d[k] ** 2))
        else:
            parts.append((d[k], d[k + 1], w / (d[k + 1] - d[k])))
    # integral over [a, c] of s^power * number density
    integral = {("number", "number"): lambda a, c, rho: rho * (c - a),
                ("number", "mass"): lambda a, c, rho: rho * (c**3 - a**3) / 3,
                ("mass", "number"): lambda a, c, rho: rho * (1 / a - 1 / c),
                ("mass", "mass"): lambda a, c, rho: rho * (c - a)}[curve_basis, basis]
    power = 0 if basis == "number" else 2

    def amount(x):  # number (or mass) of disks with size <= x
        tot = sum(c * a**power for a, c in atoms if a <= x)
        return tot + sum(integral(a, min(x, b), rho) for a, b, rho in parts if x > a)

    total = amount(1.0)
    return lambda x: amount(x) / total


def reference_quantile(cdf, p):
    """The smallest d with F(d) >= p, by bisection."""
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (lo, mid) if cdf(mid) >= p else (mid, hi)
    return hi


CURVES = [([0, 0.1, 0.3, 0.3, 1.0], [0, 0, 0.4, 0.7, 1.0]),          # continuous + atom
          ([0.0, 0.2, 0.5, 1.0], [0.0, 0.0, 0.6, 1.0]),                # two slopes
          ([0, 0.25, 0.25, 0.5, 0.5, 1.0, 1.0], [0, 0, 0.5, 0.5, 0.8, 0.8, 1.0])]  # atoms only


@pytest.mark.parametrize("curve", range(len(CURVES)))
@pytest.mark.parametrize("curve_basis", ["number", "mass"])
@pytest.mark.parametrize("basis", ["number", "mass"])
def test_cdf_and_quantile_against_integration(curve, curve_basis, basis):
    """Both bases of both kinds of curve, against an independent reference: a quantile off by
    1 % (or constant) fails by orders of magnitude."""
    sizes, fractions = CURVES[curve]
    g = Gradation(sizes, fractions, basis=curve_basis)
    ref = reference_cdf(sizes, fractions, curve_basis, basis)
    d = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(g.cdf(d, basis), [ref(x) for x in d], rtol=0, atol=1e-12)
    p = np.array([0.001, 0.05, 0.1, 0.25, 0.3, 0.4, 0.5, 0.6, 0.75, 0.9, 0.999])
    want = [reference_quantile(ref, q) for q in p]
    np.testing.assert_allclose(g.quantile(p, basis), want, rtol=1e-9, atol=0)


def test_cdf_and_quantile_are_inverse():
    g = Gradation([0, 0.1, 0.3, 0.3, 1.0], [0, 0, 0.4, 0.7, 1.0])
    for basis in ("number", "mass"):
        p = np.linspace(0.01, 0.99, 50)
        d = g.quantile(p, basis)
        assert np.all(g.cdf(d, basis) >= p - 1e-12)
        assert np.all(np.diff(d) >= 0)


def test_d_values_of_a_uniform_curve():
    # Uniform by number on d in [0.1, 1]: D_p = 2 r_max (0.1 + 0.9 p) by number; the mass
    # fraction below d is (d^3 - 0.1^3) / (1 - 0.1^3), so D_p = 2 r_max cbrt(0.001 + 0.999 p).
    for basis, d_of in (("number", lambda q: 0.1 + 0.9 * q),
                        ("mass", lambda q: np.cbrt(0.001 + 0.999 * q))):
        s = G.stats(basis=basis)
        want = {p: 2 * 0.08 * d_of(p / 100) for p in (10, 30, 50, 60)}
        for p, w in want.items():
            assert s[f"D{p}"] == pytest.approx(w, rel=1e-14)
        assert s["Cu"] == pytest.approx(want[60] / want[10], rel=1e-14)
        assert s["Cc"] == pytest.approx(want[30] ** 2 / (want[10] * want[60]), rel=1e-14)
    # and the sampled packing's D-values come close to the curve's, in both bases
    r, _ = G.sample(20_000, np.random.default_rng(2), 0.08)
    for basis in ("number", "mass"):
        want, got = G.stats(basis=basis), stats_of_radii(r, basis)
        for key in ("D10", "D30", "D50", "D60"):
            assert got[key] == pytest.approx(want[key], rel=0.02)


def test_mixture_by_number_ratio():
    g = Gradation.mixture([0.04, 0.08, 0.16], [40, 40, 20])
    assert g.r_max == 0.08
    p = granpack.pack(10_000, g, seed=0)
    sizes, counts = np.unique(p.radii, return_counts=True)
    np.testing.assert_array_equal(sizes, 0.08 * np.array([0.25, 0.5, 1.0]))
    np.testing.assert_allclose(counts / counts.sum(), [0.4, 0.4, 0.2], atol=0.02)
    mono = Gradation.mixture([0.04, 0.08, 0.16], [0, 100, 0])
    assert np.all(granpack.pack(20, mono, seed=0).radii == 0.04)


@pytest.mark.parametrize("sizes,fractions,match", [
    ([], [], "empty"),
    ([0, 1], [0, 1, 1], "differ in length"),
    ([0, 0.5, 1], [0, 0.7, 0.6], "monotone"),
    ([0, 0.7, 0.5], [0, 0.5, 1], "non-decreasing"),
    ([0, 0.5, 1], [0, 0.5, 0.9], "end at F = 1"),
    ([0, 0.5, 1], [0, np.nan, 1], "NaN"),
    ([0, 0.5, 1], [0.1, 0.5, 1], "start at F = 0"),
    ([0, 1], [0, 1], "positive smallest size"),
    ([0, 1.5], [0, 1], r"\[0, 1\]"),
])
def test_bad_curves(sizes, fractions, match):
    with pytest.raises(ValueError, match=match):
        Gradation(sizes, fractions)


def test_bad_mixture_and_names():
    with pytest.raises(ValueError, match="ratio"):
        Gradation.mixture([0.04, 0.08], [0, 0])
    with pytest.raises(ValueError, match="diameters"):
        Gradation.mixture([0.04, -0.08], [1, 1])
    with pytest.raises(ValueError, match="gradation must be"):
        granpack.pack(10, "Q", r_max=0.01)
    with pytest.raises(ValueError, match="basis"):
        Gradation([0, 1, 1], [0, 0, 1], basis="volume")
