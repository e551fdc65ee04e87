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
