"""Invariants on 10^4 - 10^5-disk packings, where whole-replay comparison is meaningless (SPEC 3.8)."""
import numpy as np
import pytest

import granpack
from helpers import check_invariants


@pytest.mark.parametrize("n,gradation,r_max,theta,cohesion", [
    (10_000, "S", 0.004, 0.0, 0.0),
    (10_000, "G", 0.01, 1.0, 0.003),
    (100_000, "G", 0.004, 0.4, 0.0),
    (100_000, granpack.Gradation([0, 0.01, 1], [0, 0, 1]), 0.01, 0.2, 0.0),  # 1:100
])
def test_large_packing_invariants(n, gradation, r_max, theta, cohesion):
    p = granpack.pack(n, gradation, r_max=r_max, theta=theta, cohesion=cohesion, seed=7)
    assert p.n == n
    check_invariants(p)


@pytest.mark.parametrize("theta", [0.0, 0.4])
def test_open_floor_heap_invariants(theta):
    p = granpack.pack(20_000, "S", r_max=0.005, theta=theta, walls=False, seed=3,
                      drop_window=(0.49, 0.51))
    check_invariants(p)
    assert p.stop_counts()["wall"] == 0
    if theta == 0:  # frictionless disks run out far beyond the drop window and the box
        assert (p.centers[:, 0] < 0).any() and (p.centers[:, 0] > 1).any()


def test_same_seed_same_arrays():
    a = granpack.pack(5000, "G", r_max=0.01, theta=0.4, seed=42)
    b = granpack.pack(5000, "G", r_max=0.01, theta=0.4, seed=42)
    c = granpack.pack(5000, "G", r_max=0.01, theta=0.4, seed=43)
    assert a == b and np.array_equal(a.draws, b.draws)
    assert a != c


def test_far_apart_drops_and_wide_boxes_stay_small():
    """An extent of 10^8 disk radii must not allocate a dense grid of that many columns."""
    p = granpack.deposit([0.01, 0.01], [0.0, 1e6], walls=False)
    np.testing.assert_allclose(p.centers, [[0.0, 0.01], [1e6, 0.01]], rtol=0, atol=0)
    rng = np.random.default_rng(4)
    r = rng.uniform(0.005, 0.01, 300)
    # two heaps 10^4 apart (10^6 cells of the small disks' grid: sparse columns); farther apart,
    # double precision itself could not place disks of this size to 1e-9 of their radii
    x = np.where(rng.random(300) < 0.5, 0.0, 1e4) + rng.uniform(-0.05, 0.05, 300)
    heaps = granpack.deposit(r, x, theta=0.4, walls=False)
    ref = granpack.oracle.deposit(r, x, theta=0.4, walls=False)
    np.testing.assert_allclose(heaps.centers, ref.centers, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(heaps.supports, ref.supports)
    check_invariants(heaps)
    wide = granpack.pack(3000, "S", r_max=0.001, width=1e5, theta=0.4, seed=0)
    check_invariants(wide)
    assert len(wide.contacts()) >= wide.n
