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
    np.testing.assert_allclose(sizes, [0.0375, 0.075, 0.15])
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
        np.testing.assert_allclose(g.cdf([0.35, 0.5, 0.75], "mass"), [0.3, 0.6, 0.8], atol=1e-12)


def test_cdf_and_quantile_are_inverse():
    g = Gradation([0, 0.1, 0.3, 0.3, 1.0], [0, 0, 0.4, 0.7, 1.0])
    for basis in ("number", "mass"):
        p = np.linspace(0.01, 0.99, 50)
        d = g.quantile(p, basis)
        assert np.all(g.cdf(d, basis) >= p - 1e-12)
        assert np.all(np.diff(d) >= 0)


def test_d_values_of_a_uniform_curve():
    # Uniform by number on d in [0.1, 1]: D_p = 2 r_max (0.1 + 0.9 p) by number.
    s = G.stats(basis="number")
    for p in (10, 30, 50, 60):
        assert s[f"D{p}"] == pytest.approx(2 * 0.08 * (0.1 + 0.009 * p))
    assert s["Cu"] == pytest.approx(s["D60"] / s["D10"])
    assert s["Cc"] == pytest.approx(s["D30"] ** 2 / (s["D10"] * s["D60"]))
    # and the sampled packing's D-values come close to the curve's, in both bases
    r, _ = G.sample(20_000, np.random.default_rng(2), 0.08)
    for basis in ("number", "mass"):
        want, got = G.stats(basis=basis), stats_of_radii(r, basis)
        for key in ("D10", "D30", "D50", "D60"):
            assert got[key] == pytest.approx(want[key], rel=0.02)


def test_mixture_by_number_ratio():
    g = Gradation.mixture([0.04, 0.08, 0.16], [40, 40, 20])
    assert g.r_max == pytest.approx(0.08)
    p = granpack.pack(10_000, g, seed=0)
    sizes, counts = np.unique(p.radii, return_counts=True)
    np.testing.assert_allclose(sizes, [0.02, 0.04, 0.08])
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
