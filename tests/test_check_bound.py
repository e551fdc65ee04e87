"""check(exact=False), what settling uses: on a packing proved unstable, the slack LP by the
interior point without crossover (no vertex). Its forces must be one consistent network: every
disk in equilibrium under its weight minus the imbalance returned, within its cones (checked
here with normals recomputed from the centres), so its slack is an upper bound on the exact
optimum (the independent oracle's), and within HiGHS's tolerance of it. The size above which
it applies is lowered so that small packings use it."""
import numpy as np
import pytest

import granpack
from granpack import stability
from granpack.oracle import stability as oracle
from granpack.settle import settle


def assert_consistent(p, res, rotation):
    """Every disk in equilibrium under its self-weight, its contact forces (normals recomputed
    from the centres: on disk i, -N n + T t with n from i towards j) and the slack returned
    (minus ``imbalance``), to 1e-9 of its weight; every force within its cone."""
    from granpack.packing import FLOOR, LEFT_WALL, RIGHT_WALL

    w = p.gs * np.pi * p.radii**2
    wall_normal = {FLOOR: (0.0, -1.0), LEFT_WALL: (-1.0, 0.0), RIGHT_WALL: (1.0, 0.0)}
    total = np.zeros((p.n, 3))
    total[:, 1] = -w
    total -= res.imbalance
    for i, j, N, T in zip(res.i, res.j, res.N, res.T):
        if j >= 0:
            d = p.centers[j] - p.centers[i]
            n = d / np.hypot(*d)
        else:
            n = np.array(wall_normal[int(j)])
        t = np.array([-n[1], n[0]])
        total[i, :2] += -N * n + T * t
        total[i, 2] += T  # the moment over the radius
        if j >= 0:
            total[j, :2] -= -N * n + T * t
            total[j, 2] += T
    dof = 3 if rotation == "free" else 2
    assert np.abs(total[:, :dof]).max(axis=1).max() <= 1e-9 * w.max()
    assert (np.abs(total[:, :dof]).max(axis=1) <= 1e-9 * w).all()
    assert (res.N >= 0).all()
    assert (np.abs(res.T) <= res.N * np.tan(p.theta) + p.cohesion + 1e-12 * w.max()).all()


def test_settle_marks_bounds_in_its_record():
    """Locked: the rounds' checks are bounds at any size (the interior point without crossover)."""
    p = granpack.pack(300, "S", r_max=0.04, theta=0.4, seed=1)
    q, rec = settle(p, rotation="locked")
    assert rec.converged and stability.check(q, rotation="locked").stable
    assert rec.exact.dtype == bool and not rec.exact[0] and rec.exact[-1]  # locked: no dual
    assert rec.summary()["unbalanced_exact"] == rec.exact.tolist()


@pytest.mark.parametrize("bad", [1, None, "yes", 0.0])
def test_exact_must_be_a_bool(bad):
    p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5, theta=0.4)
    with pytest.raises(ValueError, match="exact must be True or False"):
        stability.check(p, exact=bad)


@pytest.mark.parametrize("seed", range(3))
def test_the_interior_point_gives_a_bound_where_the_dual_does_not_apply(seed):
    """rotation locked has no dual route: without crossover, with the slack recomputed (at any
    size: the default); rotation free, 250 disks: the exact route."""
    p = granpack.pack(250, "S", r_max=0.04, theta=0.3 + 0.1 * seed, seed=seed)
    res = stability.check(p, rotation="locked", exact=False)
    stable, unbalanced = oracle.check(p, "locked")
    assert not stable and not res.stable and not res.exact
    assert "slack_interior" in res.timings
    assert unbalanced - 1e-9 <= res.unbalanced <= unbalanced * (1 + 1e-6) + 1e-9
    assert_consistent(p, res, "locked")
    free = stability.check(p, rotation="free", exact=False)  # the dual simplex: a vertex
    assert free.exact and free.unbalanced == pytest.approx(oracle.check(p, "free")[1], abs=1e-9)


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_warm_start_that_does_not_apply_leaves_the_interior_point_alone(rotation, monkeypatch):
    """Settling's later rounds: no feasibility LP, the slack LP without crossover decides; a
    stable verdict still carries verified forces."""
    monkeypatch.setattr(stability, "_RELAX_ABOVE", {"locked": 150, "free": 150})
    monkeypatch.setattr(stability, "_LOCAL_UP_TO", 0)  # (that pass: tests/test_local_check.py)
    p = granpack.pack(200, "S", r_max=0.04, theta=0.4, seed=3)
    q, _ = settle(p, rotation=rotation)
    stable_q = stability.check(q, rotation=rotation)
    assert stable_q.stable and stable_q._basis is None  # nothing to warm-start from
    res = stability.check(p, rotation=rotation, warm=stable_q, exact=False)
    stable, unbalanced = oracle.check(p, rotation)
    assert not stable and not res.stable and not res.exact
    assert "feasibility" not in res.timings and "slack_interior" in res.timings
    assert unbalanced - 1e-9 <= res.unbalanced <= unbalanced * (1 + 1e-6) + 1e-9
    assert_consistent(p, res, rotation)
    again = stability.check(q, rotation=rotation, warm=res, exact=False)
    assert again.stable and again.exact and again.certificate.ok


def test_up_to_5000_disks_exact_false_changes_nothing_with_rotation_free(monkeypatch):
    p = granpack.pack(300, "S", r_max=0.04, theta=0.4, seed=1)
    monkeypatch.setattr(stability, "_RELAX_ABOVE", {"locked": 5000, "free": 5000})
    for rotation in ("locked", "free"):  # (locked only under this threshold)
        a = stability.check(p, rotation=rotation)
        b = stability.check(p, rotation=rotation, exact=False)
        assert b.exact and a.unbalanced == b.unbalanced and (a.unstable == b.unstable).all()


def test_a_deposit_far_from_equilibrium_takes_the_splittings_point_as_its_bound(monkeypatch):
    """pack(200, "G", theta=0.4, seed=5), rotation locked: the feasibility LP proves it unstable
    and the splitting stops far from any equilibrium, so check(exact=False) takes the
    splitting's last point as its bound instead of the slack LP's interior point. It must still
    be one consistent network within its cones, its slack an upper bound on the independent
    oracle's optimum, its unstable disks those it leaves out of balance; with the route off
    (_SPLIT_FAR infinite) the interior point decides, as before."""
    p = granpack.pack(200, "G", theta=0.4, seed=5)
    stable, unbalanced = oracle.check(p, "locked")
    res = stability.check(p, rotation="locked", exact=False)
    assert not stable and not res.stable and not res.exact and res.status == "infeasible"
    assert "slack_splitting" in res.timings and "slack_interior" not in res.timings
    assert res.unbalanced >= unbalanced - 1e-9
    assert_consistent(p, res, "locked")
    w = p.gs * np.pi * p.radii**2
    assert np.array_equal(res.unstable, np.flatnonzero(np.abs(res.imbalance).sum(1) > 1e-9 * w))
    monkeypatch.setattr(stability, "_SPLIT_FAR", float("inf"))
    off = stability.check(p, rotation="locked", exact=False)
    assert "slack_interior" in off.timings and "slack_splitting" not in off.timings
    assert unbalanced - 1e-9 <= off.unbalanced <= unbalanced * (1 + 1e-6) + 1e-9
