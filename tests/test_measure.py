"""Measurements (SPEC section 4) against slow, obvious references and known answers."""
import math

import numpy as np
import pytest
from scipy import stats

import granpack
from granpack import measure
from helpers import hand_packing


def hexagonal(rows, cols, r):
    """A hexagonal block standing on the floor: rows alternate offset by r."""
    c = [((2 * k + 1 + (j % 2)) * r, r + j * math.sqrt(3) * r) for j in range(rows) for k in range(cols)]
    return hand_packing(c, [r] * len(c), width=(2 * cols + 1) * r)


# -- exact areas -------------------------------------------------------------------------------
def test_disk_rectangle_area_simple_cases():
    c, r = np.array([[0.0, 0.0]]), np.array([1.0])
    area = lambda *w: float(measure.disk_rectangle_area(c, r, *w)[0])  # noqa: E731
    assert area(-2, 2, -2, 2) == pytest.approx(math.pi, rel=1e-15)
    assert area(0, 2, -2, 2) == pytest.approx(math.pi / 2, rel=1e-15)
    assert area(0, 2, 0, 2) == pytest.approx(math.pi / 4, rel=1e-15)
    assert area(2, 3, -1, 1) == 0.0
    # a band |y| <= 0.5: 2 * (segment-free strip) = 2 (0.5 sqrt(0.75) + asin(0.5))
    assert area(-2, 2, -0.5, 0.5) == pytest.approx(2 * (0.5 * math.sqrt(0.75) + math.asin(0.5)), rel=1e-14)
    # a corner square [0, 0.5]^2 inside the disk: 0.25; a cap y >= 0.5: acos(0.5) - 0.5 sqrt(0.75)
    assert area(0, 0.5, 0, 0.5) == pytest.approx(0.25, rel=1e-14)
    assert area(-2, 2, 0.5, 2) == pytest.approx(math.acos(0.5) - 0.5 * math.sqrt(0.75), rel=1e-13)


def test_disk_rectangle_area_against_monte_carlo():
    rng = np.random.default_rng(0)
    c = rng.uniform(-1, 1, (40, 2))
    r = rng.uniform(0.1, 0.8, 40)
    for _ in range(5):
        x0, y0 = rng.uniform(-1, 0.3, 2)
        x1, y1 = x0 + rng.uniform(0.2, 1.5), y0 + rng.uniform(0.2, 1.5)
        exact = measure.disk_rectangle_area(c, r, x0, x1, y0, y1)
        m = 400_000
        for k in range(0, 40, 8):  # Monte Carlo per disk, within 5 standard errors
            pts = c[k] + r[k] * np.sqrt(rng.random(m))[:, None] * np.column_stack(
                [np.cos(t := rng.uniform(0, 2 * math.pi, m)), np.sin(t)])
            inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
            frac = inside.mean()
            se = math.sqrt(max(frac * (1 - frac), 1e-12) / m)
            assert abs(exact[k] / (math.pi * r[k] ** 2) - frac) <= 5 * se + 1e-12


def test_void_ratio_of_a_hexagonal_packing():
    r = 0.05
    p = hexagonal(12, 10, r)
    # whole unit cells (2r wide, 2 sqrt(3) r high, two disks each) away from the walls and top
    x0, y0 = 3 * r, r
    window = (x0, x0 + 6 * r, y0, y0 + 3 * 2 * math.sqrt(3) * r)
    v = measure.void_ratio(p, window)
    assert v["e"] == pytest.approx(2 * math.sqrt(3) / math.pi - 1, rel=1e-12)
    assert v["porosity"] == pytest.approx(1 - math.pi / (2 * math.sqrt(3)), rel=1e-12)


def test_default_window_rule():
    p = granpack.pack(500, "S", r_max=0.02, seed=0)
    x0, x1, y0, y1 = measure.default_window(p)
    _, h = measure.surface_profile(p)
    assert (x0, x1, y0) == (0.0, 1.0, 0.0)
    assert y1 == pytest.approx(np.median(h) - 4 * 0.02, rel=1e-15)
    assert measure.void_ratio(p)["window"] == (x0, x1, y0, y1)
    with pytest.raises(ValueError, match="too thin"):
        measure.void_ratio(granpack.pack(3, "S", seed=0))
    with pytest.raises(ValueError, match="window must have"):
        measure.void_ratio(p, (0, 1, 0.5, 0.2))


# -- coordination, rattlers, fabric ------------------------------------------------------------
def test_coordination_matches_brute_force():
    from granpack import oracle

    for seed in range(4):
        p = granpack.pack(300, "G", theta=0.4 * (seed % 2), seed=seed)
        z = measure.coordination(p)
        count = np.zeros(p.n, int)
        for a, b, _ in oracle.frame.contacts(p):
            if b >= 0:
                count[a] += 1
                count[b] += 1
        np.testing.assert_array_equal(z["per_disk"], count)
        assert z["z"] == pytest.approx(count.mean())
        assert sum(z["distribution"]) == p.n


def test_hexagonal_coordination_and_isotropic_fabric():
    p = hexagonal(14, 12, 0.05)
    z = measure.coordination(p)["per_disk"].reshape(14, 12)
    assert np.all(z[1:-1, 1:-1] == 6)
    f = measure.fabric(p)
    assert f["anisotropy"] < 0.05
    assert f["histogram"].sum() == measure.coordination(p)["per_disk"].sum() // 2


def test_column_fabric_is_vertical():
    p = granpack.deposit([0.05] * 10, [0.5] * 10)
    f = measure.fabric(p)
    assert f["anisotropy"] == pytest.approx(2.0, rel=1e-15)  # Rothenburg-Bathurst a: 2 when all aligned
    assert f["direction"] == pytest.approx(math.pi / 2, rel=1e-15)


def test_rattlers_cascade():
    r = 0.05
    # a floor pair with one disk cradled on it, and a two-disk chain hanging off a wall corner
    p = hand_packing([[0.2, r], [0.3, r], [0.25, r + 2 * r * math.sin(math.pi / 3)],
                      [0.8, 0.5], [0.8, 0.6]], [r] * 5)
    rat = measure.rattlers(p)
    assert rat.tolist() == [False, False, False, True, True]
    z = measure.coordination(p)
    assert z["rattler_fraction"] == 0.4


@pytest.mark.parametrize("seed", range(6))
def test_rattlers_against_peeling_rounds(seed):
    """Rattlers against their definition, peeled in rounds (every disk with fewer than two
    contacts with what remains goes at once), on random packings with and without friction and
    on a hanging chain whose disks become rattlers one at a time."""
    from granpack import oracle

    rng = np.random.default_rng(seed)
    p = granpack.pack(int(rng.integers(20, 300)), ["S", "M", "G"][seed % 3], r_max=0.05,
                      theta=[0.0, 0.4][seed % 2], seed=seed)
    if seed == 0:  # a column on a floor disk propped by a neighbour: each round frees its top link
        r = 0.05
        p = hand_packing([[0.5, r + 2 * r * k] for k in range(8)] + [[0.6, r]], [r] * 9)
    pairs = [(a, b) for a, b, _ in oracle.frame.contacts(p)]
    alive = set(range(p.n))
    rounds = 0
    while True:
        count = {a: 0 for a in alive}
        for a, b in pairs:
            if a in alive and (b < 0 or b in alive):
                count[a] += 1
                if b >= 0:
                    count[b] += 1
        drop = {a for a in alive if count[a] < 2}
        if not drop:
            break
        alive -= drop
        rounds += 1
    expected = [k not in alive for k in range(p.n)]
    assert measure.rattlers(p).tolist() == expected
    if seed == 0:
        assert rounds == 7 and expected == [False] + [True] * 7 + [False]


def test_first_hits_breaks_exact_ties_by_the_highest_index():
    from granpack._rays import first_hits

    # two disks whose rims meet exactly under the one ray, at x = 0.5 (all values binary fractions)
    for order in ([0.375, 0.625], [0.625, 0.375]):
        c = np.array([[order[0], 0.25], [order[1], 0.25]])
        pos, hit, where = first_hits(c, np.array([0.125, 0.125]), "top", 0.0, 1.0, 1.0)
        assert pos.tolist() == [0.5] and hit.tolist() == [1] and where.tolist() == [0.25]
    # a disk listed twice: every ray it meets is a tie, won by the later copy
    c = np.array([[0.5, 0.25], [0.3, 0.1], [0.5, 0.25]])
    _, hit, _ = first_hits(c, np.array([0.125, 0.05, 0.125]), "top", 0.0, 1.0, 0.01)
    assert set(hit[hit >= 0].tolist()) <= {1, 2} and (hit == 2).sum() > 20


def brute_force_pairs(p, rel=1e-9):
    """Touching disk pairs by checking every pair (no index, no package code)."""
    c, r = p.centers, p.radii
    i, j = np.triu_indices(p.n, 1)
    gap = np.hypot(c[j, 0] - c[i, 0], c[j, 1] - c[i, 1]) - r[i] - r[j]
    touch = gap <= rel * (r[i] + r[j])
    return i[touch], j[touch]


def test_summary_against_closed_forms_and_brute_force():
    r = 0.05
    p = hexagonal(12, 10, r)
    x0, y0 = 3 * r, r
    window = (x0, x0 + 6 * r, y0, y0 + 3 * 2 * math.sqrt(3) * r)
    s = measure.summary(p, window)
    assert s["e"] == pytest.approx(2 * math.sqrt(3) / math.pi - 1, rel=1e-12)
    assert s["porosity"] == pytest.approx(1 - math.pi / (2 * math.sqrt(3)), rel=1e-12)
    assert s["height"] == pytest.approx(2 * r + 11 * math.sqrt(3) * r, rel=1e-15)
    i, j = brute_force_pairs(p)
    # hexagonal block of 12 rows x 10: 9 contacts in each row, 19 between consecutive rows
    assert len(i) == 12 * 9 + 11 * 19
    assert s["z"] == pytest.approx(2 * len(i) / p.n, rel=1e-15)
    # fabric from the brute-force normals: F = <n n>, a = 2 (F1 - F2)
    d = p.centers[j] - p.centers[i]
    nrm = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    w = np.linalg.eigvalsh(nrm.T @ nrm / len(nrm))
    assert s["anisotropy"] == pytest.approx(2 * (w[1] - w[0]), rel=1e-9, abs=1e-12)
    assert s["stop_floor"] == 1.0 and s["stop_perched"] == 0.0  # hand_packing: all code 0


def test_stop_fractions_are_the_counts():
    p = granpack.pack(400, "M", theta=0.4, seed=1)
    s = measure.summary(p)
    for k, name in enumerate(granpack.STOP_REASONS):
        assert s[f"stop_{name}"] == np.count_nonzero(p.stop_code == k) / 400
    assert s["n"] == 400 and s["height"] == float((p.centers[:, 1] + p.radii).max())


@pytest.mark.parametrize("window,match", [
    ((0, 1, 0.5, 0.2), "window must have x1 > x0 and y1 > y0"),
    ((1, 0, 0, 1), "window must have x1 > x0"),
    ((0, 1, math.nan, 1), "window must be finite"),
    ((0, math.inf, 0, 1), "window must be finite"),
    ((0, 1, 0), r"window must be \(x0, x1, y0, y1\)"),
    ((-1e308, 1e308, 0, 1e308), "area beyond double precision"),
    ((5, 6, 5, 6), "holds no solid"),
])
def test_summary_refuses_bad_windows(window, match):
    """No NaN fallback: a bad window is an error, not e = NaN."""
    p = granpack.pack(300, "S", r_max=0.02, seed=0)
    with pytest.raises(ValueError, match=match):
        measure.summary(p, window)
    with pytest.raises(ValueError, match="too thin"):
        measure.summary(granpack.pack(3, "S", seed=0))


def test_scene_with_a_bad_window_fails_before_writing(tmp_path, capsys):
    from granpack import cli

    scene = tmp_path / "w.toml"
    out = tmp_path / "o"
    for window in ("[0.0, 1.0, 0.5, 0.2]", "[0.0, nan, 0.0, 1.0]"):
        scene.write_text(f"[pack]\nn = 50\n[measure]\nwindow = {window}\n")
        assert cli.main(["run", str(scene), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert "measure.window" in err and "w.toml" in err
        assert not out.exists()


@pytest.mark.parametrize("radii,match", [
    ([0.1, math.nan, 0.2], r"radii\[1\] must be positive and finite, got nan"),
    ([0.1, -0.2, 0.2], r"radii\[1\] must be positive and finite, got -0.2"),
    ([0.0, 0.1], r"radii\[0\] must be positive"),
    ([0.1, math.inf], r"radii\[1\] must be positive and finite, got inf"),
    ([], "radii is empty"),
])
def test_stats_of_radii_refuses_bad_radii(radii, match):
    from granpack.gradation import stats_of_radii

    for basis in ("mass", "number"):
        with pytest.raises(ValueError, match=match):
            stats_of_radii(radii, basis)


def test_stats_of_radii_by_hand():
    from granpack.gradation import stats_of_radii

    # ten disks of radius 1..10: by number D10 is the first diameter (10 % of the disks) ...
    s = stats_of_radii(np.arange(1.0, 11.0), "number")
    assert (s["D10"], s["D30"], s["D50"], s["D60"]) == (2.0, 6.0, 10.0, 12.0)
    # ... by mass (r^2, total 385): cumulative 1, 5, 14, 30, 55, 91, 140, 204, 285, 385
    s = stats_of_radii(np.arange(1.0, 11.0), "mass")
    assert (s["D10"], s["D30"], s["D50"], s["D60"]) == (10.0, 14.0, 16.0, 18.0)
    huge = stats_of_radii(np.array([1.0, 2.0, 3.0]) * 1e200, "mass")  # r^2 would overflow
    assert huge["D50"] == 6e200


# -- surface and repose ------------------------------------------------------------------------
def test_surface_profile_of_one_disk():
    p = granpack.deposit([0.1], [0.5])
    x, h = measure.surface_profile(p, spacing=0.001)
    assert h.max() == pytest.approx(0.1 + math.sqrt(0.01 - 0.0005**2), rel=1e-12)  # rays at +-h/2
    assert abs(x[np.argmax(h)] - 0.5) < 0.001
    assert h[np.abs(x - 0.5) > 0.1].max() == 0.0


def test_frictionless_heap_stands_at_sixty_degrees():
    # one-size frictionless disks from a narrow window stack as a hexagonal pyramid
    p = granpack.pack(1500, "S", r_max=0.01, theta=0.0, walls=False, drop_window=(0.495, 0.505), seed=0)
    a = measure.angle_of_repose(p)
    assert a["left"] == pytest.approx(60, abs=4) and a["right"] == pytest.approx(60, abs=4)


def test_a_flank_that_cannot_be_fitted_says_so():
    """Issue 17: NaN flanks came back without a word. A flank with fewer than 3 points in the
    band is NaN with a note, the mean is the other flank's; with no flank at all the mean is
    NaN with a note too."""
    p = granpack.pack(8, "S", r_max=0.03, theta=0.4, walls=False, drop_window=(0.45, 0.55), seed=5)
    a = measure.angle_of_repose(p)
    assert math.isnan(a["right"]) and math.isnan(a["right_stderr"]) and "right_note" in a
    assert "2 surface points" in a["right_note"] and "left_note" not in a
    assert a["mean"] == a["left"] and math.isfinite(a["left"])
    for q in (granpack.deposit([0.1], [0.5]), granpack.deposit([0.1] * 5, [0.1, 0.3, 0.5, 0.7, 0.9])):
        b = measure.angle_of_repose(q)
        assert math.isnan(b["mean"]) and "neither flank" in b["mean_note"]
        assert "left_note" in b and "right_note" in b


# -- random numbers ----------------------------------------------------------------------------
def test_random_check_against_scipy():
    u = np.random.default_rng(3).random(20_000)
    rc = measure.random_check(u, bins=10)
    ref = stats.chisquare(rc["counts"])
    assert rc["chi2"] == pytest.approx(ref.statistic)
    assert rc["p_value"] == pytest.approx(ref.pvalue, abs=0.02)
    skewed = measure.random_check(u**2, bins=10)
    assert skewed["p_value"] < 1e-6
    with pytest.raises(ValueError, match="draws is empty"):
        measure.random_check([])
    for bad in (math.nan, 1.0, -0.1):
        with pytest.raises(ValueError, match=r"draws\[2\] = .* is not a uniform draw in \[0, 1\)"):
            measure.random_check([0.1, 0.2, bad])


@pytest.mark.parametrize("seed", range(12))
def test_first_hits_against_every_disk_per_ray(seed):
    """The rays' first hits (surface profile, surcharge, side loads) against a loop over every
    disk for every ray: the same disk (the highest index on an exact tie) and the same height."""
    from granpack._rays import first_hits

    rng = np.random.default_rng(seed)
    g = ["S", "M", "G"][seed % 3]
    p = granpack.pack(int(rng.integers(1, 400)), g, r_max=0.05, theta=float(rng.choice([0, 0.4, 1.0])),
                      seed=seed, walls=bool(seed % 4))
    for side in ("top", "left", "right"):
        lo, hi = ((float((p.centers[:, 0] - p.radii).min()), float((p.centers[:, 0] + p.radii).max()))
                  if side == "top" else (0.0, p.height))
        pos, hit, where = first_hits(p.centers, p.radii, side, lo, hi, float(rng.choice([0.002, 0.01, 0.04])))
        across, along = (p.centers[:, 0], p.centers[:, 1]) if side == "top" else (p.centers[:, 1], p.centers[:, 0])
        sign = -1.0 if side == "left" else 1.0
        for k, t in enumerate(pos):
            off = t - across
            m = np.abs(off) <= p.radii
            if not m.any():
                assert hit[k] == -1 and np.isnan(where[k])
                continue
            reach = np.where(m, sign * along + np.sqrt(np.maximum(p.radii**2 - off**2, 0.0)), -np.inf)
            best = reach.max()
            assert hit[k] == np.flatnonzero(reach == best).max() and where[k] == sign * best
