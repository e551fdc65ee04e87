"""The C++ engine against the pure-Python oracle (SPEC 3.8): whole replays of small packings,
and disk-by-disk placements on large ones."""
import numpy as np
import pytest

import granpack
from helpers import check_invariants, random_scene

N_REPLAYS = 320


@pytest.mark.parametrize("seed", range(N_REPLAYS))
def test_replay_matches_oracle(seed):
    r, x, kw = random_scene(np.random.default_rng(seed))
    p = granpack.deposit(r, x, **kw)
    q = granpack.oracle.deposit(r, x, **kw)
    np.testing.assert_allclose(p.centers, q.centers, rtol=0, atol=1e-9 * kw["width"])
    np.testing.assert_array_equal(p.stop, q.stop)
    np.testing.assert_array_equal(p.supports, q.supports)
    check_invariants(p)


@pytest.mark.parametrize("ratio,theta,cohesion", [(1, 0.0, 0.0), (4, 0.4, 0.0), (20, 0.2, 0.003),
                                                  (20, 1.0, 0.05)])
def test_disk_by_disk_on_large_packing(ratio, theta, cohesion):
    n, width = 4000, 1.0
    rng = np.random.default_rng(ratio)
    r = 0.01 * (np.ones(n) if ratio == 1 else rng.uniform(1 / ratio, 1, n))
    x = r + rng.random(n) * (width - 2 * r)
    kw = dict(width=width, theta=theta, cohesion=cohesion)
    p = granpack.deposit(r, x, **kw)
    # The oracle places disk k onto the engine's first k disks; both must agree to rounding.
    for k in sorted(set(rng.integers(n // 2, n, 40).tolist()) | {n - 1}):
        q = granpack.oracle.deposit(r[k:k + 1], x[k:k + 1], onto=p.first(k), **kw)
        np.testing.assert_allclose(q.centers[k], p.centers[k], rtol=0, atol=1e-12 * width)
        assert q.stop[k] == p.stop[k]
        np.testing.assert_array_equal(q.supports[k], p.supports[k])


def test_layers_continue_exactly():
    """Depositing in two calls (onto) is the same as one call, bit for bit."""
    rng = np.random.default_rng(5)
    r = rng.uniform(0.005, 0.02, 600)
    x = r + rng.random(600) * (1 - 2 * r)
    whole = granpack.deposit(r, x, theta=0.3)
    lower = granpack.deposit(r[:250], x[:250], theta=0.3)
    both = granpack.deposit(r[250:], x[250:], theta=0.3, onto=lower)
    assert both == whole
    oracle_both = granpack.oracle.deposit(r[250:300], x[250:300], theta=0.3, onto=lower)
    np.testing.assert_allclose(oracle_both.centers, whole.centers[:300], atol=1e-12)


def test_layered_sand_over_gravel():
    gravel = granpack.pack(300, "G", r_max=0.03, seed=1, theta=0.4)
    sand = granpack.pack(2000, "S", r_max=0.005, seed=2).radii
    x = sand + np.random.default_rng(3).random(sand.size) * (1 - 2 * sand)
    p = granpack.deposit(sand, x, onto=gravel, theta=0.4)  # params: of the last layer
    assert p.n == 2300 and p.first(300) == gravel
    check_invariants(p)
    assert np.median(p.centers[300:, 1]) > np.median(gravel.centers[:, 1])
