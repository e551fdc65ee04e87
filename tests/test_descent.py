"""Settling's descent (granpack._descent): each step keeps every disk out of every other and out
of the floor and walls, never raises the potential energy, leaves a packing that already stands
where it is, and settle ends with a clear stop reason. Geometry is checked here by brute force
from the centres and radii, not with the package's candidate search."""
import numpy as np
import pytest

import granpack
from granpack import _descent, stability
from granpack.oracle import stability as oracle
from granpack.settle import settle
from helpers import random_scene


def brute_gaps(c, r, width, walls):
    """The smallest relative gap over every pair and every boundary."""
    d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
    gap = (d - (r[:, None] + r[None, :])) / (r[:, None] + r[None, :])
    np.fill_diagonal(gap, np.inf)
    worst = min(gap.min(), ((c[:, 1] - r) / r).min())
    if walls:
        worst = min(worst, ((c[:, 0] - r) / r).min(), ((width - c[:, 0] - r) / r).min())
    return worst


def run_steps(p, rotation, k):
    r, c = p.radii, p.centers.copy()
    w = p.gs * np.pi * r**2
    res = stability.check(p, rotation=rotation)
    forces = (res.i, res.j, res.N)
    energies, gains = [float(w @ c[:, 1])], []
    for _ in range(k):
        u, gain, forces = _descent.step(c, r, p.width, p.walls, w, rotation,
                                        float(np.tan(p.theta)), p.cohesion, forces, 60.0)
        assert np.abs(u).max(initial=0.0) <= _descent.RHO * r.max() * (1 + 1e-9)
        c = c + u
        assert brute_gaps(c, r, p.width, p.walls) >= -1e-9
        energies.append(float(w @ c[:, 1]))
        gains.append(gain)
    return c, np.array(energies), np.array(gains)


@pytest.mark.parametrize("seed", range(6))
def test_steps_never_overlap_and_never_raise_the_weight(seed):
    rng = np.random.default_rng(seed)
    r, x, kw = random_scene(rng, 40)
    p = granpack.deposit(r, x, **kw)
    for rotation in ("locked", "free"):
        _, energy, gain = run_steps(p, rotation, 6)
        # each step's gain is the weight's work minus dissipation: the weight does at least it
        assert np.all(np.diff(energy) <= 1e-12 * abs(energy[0]) + 1e-15), (kw, rotation, energy)
        assert np.all(gain >= -1e-12)


def test_a_stable_packing_does_not_move():
    """Two disks on the floor between the walls and one in their cradle: stable (frictionless,
    by the oracle). No step moves any disk: the small cost of moving keeps zero-work motions
    (turning, with rotation free) still."""
    r = 0.1
    c = [(r, r), (3 * r, r), (2 * r, r + np.sqrt(3) * r)]
    p = granpack.Packing(c, [r] * 3, [0, 0, 3], [[-1, -4], [-1, -4], [0, 1]],
                         dict(width=4 * r, theta=0.0, cohesion=0.0, gs=1.0, walls=True, n=3))
    assert oracle.check(p, "free")[0]
    c2, energy, gain = run_steps(p, "free", 2)
    assert np.array_equal(c2, p.centers) and np.all(gain == 0.0)


def test_a_disk_in_the_air_falls_a_full_step_and_lands_exactly():
    r = 0.1
    p = granpack.Packing([(0.5, r + 0.35 * r)], [r], [0], [[-1, -4]],
                         dict(width=1.0, theta=0.3, cohesion=0.0, gs=1.0, walls=True, n=1))
    c, energy, _ = run_steps(p, "locked", 4)
    # (a sideways slide does no work: the LP may make it, within the step)
    assert c[0, 1] == pytest.approx(r, abs=1e-12) and abs(c[0, 0] - 0.5) <= 4 * 0.1 * r + 1e-12
    # 0.35 r of fall in steps of RHO r each: three full steps and a last one of 0.05 r
    assert np.allclose(-np.diff(energy) / (np.pi * r**2), [0.1 * r] * 3 + [0.05 * r], atol=1e-12)


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_cohesive_frictionless_box_settles(rotation):
    p = granpack.pack(150, "S", theta=0.0, cohesion=0.05, seed=3)
    q, rec = settle(p, rotation=rotation)
    assert rec.converged and oracle.check(q, rotation)[0], rec


def test_an_open_frictionless_floor_says_no_stable_heap():
    p = granpack.pack(60, "S", theta=0.0, walls=False, seed=3)
    q, rec = settle(p, rotation="free", max_rounds=5)
    assert rec.stop_reason == "no_stable_heap" and not rec.converged
    assert rec.steps.sum() == 0


def test_max_steps_and_time_limit():
    p = granpack.pack(200, "S", theta=0.0, seed=1)
    with pytest.raises(ValueError, match="max_steps"):
        settle(p, max_steps=0)
    q, rec = settle(p, max_rounds=2, max_steps=3)
    assert rec.stop_reason == "max_steps" and not rec.converged
    assert rec.steps.sum() == 3 and rec.summary()["steps_total"] == 3
    import time

    slow = lambda k, row: time.sleep(0.6)  # noqa: E731  (a round that outlasts the limit)
    with pytest.raises(stability.StabilityError, match="time_limit") as err:
        settle(p, max_rounds=5, time_limit=0.5, progress=slow)
    assert err.value.record.rounds == 1 and err.value.packing.n == p.n
    assert not err.value.record.converged


def test_a_frictional_box_the_rounds_leave_unstable_ends_stable():
    """pack(120, "S", r_max=0.06, theta=0.4, seed=17), rotation free: the rounds stall at
    unbalanced 5.1e-3 (measured); the descent, with Tresca thresholds from the contacts' normal
    forces, ends it stable by the independent oracle."""
    from test_settle import assert_settled_geometry

    p = granpack.pack(120, "S", r_max=0.06, theta=0.4, seed=17)
    q, rec = settle(p, rotation="free", max_rounds=40)
    assert rec.converged and rec.steps.sum() > 0, rec
    assert oracle.check(q, "free")[0]
    assert_settled_geometry(q)
    assert rec.final.certificate.ok


def test_a_failed_descent_step_carries_the_packing_and_record(monkeypatch):
    """A HiGHS failure inside the descent ends settle with a StabilityError that carries what
    settling had reached (as last checked) and a record ending in "error"."""
    p = granpack.pack(300, "S", theta=0.0, seed=1)  # the rounds leave it unstable

    def failing(*args, **kw):
        raise stability.StabilityError("settle: HiGHS could not solve a descent step: status 'Unknown'")

    monkeypatch.setattr(_descent, "step", failing)
    with pytest.raises(stability.StabilityError, match="descent step") as e:
        granpack.settle(p, time_limit=600)
    assert e.value.record.stop_reason == "error" and e.value.packing.n == p.n


def _steps_with(p, rotation, k, warm):
    r, c = p.radii, p.centers.copy()
    w = p.gs * np.pi * r**2
    res = stability.check(p, rotation=rotation)
    forces, us = (res.i, res.j, res.N), []
    for _ in range(k):
        u, gain, forces = _descent.step(c, r, p.width, p.walls, w, rotation,
                                        float(np.tan(p.theta)), p.cohesion, forces, 60.0,
                                        warm=warm)
        c = c + u
        assert brute_gaps(c, r, p.width, p.walls) >= -1e-9 and gain >= -1e-12
        us.append(u)
    return c, w


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_warm_started_steps_keep_every_property(rotation, monkeypatch):
    """Steps started from the previous step's basis (carried by contact) are LP optima too:
    no overlap, no rise of the weight, the same work done as a cold step from the same state;
    a carried basis that HiGHS refuses falls back to a cold solve."""
    p = granpack.pack(200, "G", theta=0.0, seed=4)
    warm = {}
    c, w = _steps_with(p, rotation, 5, warm)
    assert warm["col"] is not None
    starts = []
    real = stability._highs_solve

    def spy(*args, **kw):
        starts.append(kw.get("start") is not None)
        return real(*args, **kw)

    monkeypatch.setattr(stability, "_highs_solve", spy)
    q = granpack.Packing(c, p.radii, p.stop_code, p.supports, p.params)
    res = stability.check(q, rotation=rotation, method="lp")
    cold = _descent.step(c, p.radii, p.width, p.walls, w, rotation, 0.0, 0.0,
                         (res.i, res.j, res.N), 60.0)
    starts.clear()
    hot = _descent.step(c, p.radii, p.width, p.walls, w, rotation, 0.0, 0.0,
                        (res.i, res.j, res.N), 60.0, warm=dict(warm))
    assert starts[0]  # the carried basis was offered
    assert hot[1] == pytest.approx(cold[1], rel=1e-7, abs=1e-12)  # the same optimal gain

    def refusing(*args, **kw):
        if kw.get("start") is not None:
            raise stability.StabilityError("HiGHS refused the warm-start basis")
        return real(*args, **kw)

    monkeypatch.setattr(stability, "_highs_solve", refusing)
    again = _descent.step(c, p.radii, p.width, p.walls, w, rotation, 0.0, 0.0,
                          (res.i, res.j, res.N), 60.0, warm=dict(warm))
    assert again[1] == pytest.approx(cold[1], rel=1e-7, abs=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_a_regional_step_moves_only_its_region_and_keeps_every_property(seed):
    """A step with ``free`` (a region) moves no other disk, keeps every disk (free or held) out
    of every other and of the boundaries, never raises the weight; with every disk free it is
    the global step."""
    rng = np.random.default_rng(100 + seed)
    r, x, kw = random_scene(rng, 40)
    p = granpack.deposit(r, x, **kw)
    w = p.gs * np.pi * p.radii**2
    for rotation in ("locked", "free"):
        res = stability.check(p, rotation=rotation)
        forces = (res.i, res.j, res.N)
        args = (p.radii, p.width, p.walls, w, rotation, float(np.tan(p.theta)), p.cohesion)
        every = _descent.step(p.centers, *args, forces, 60.0, free=np.arange(p.n))
        whole = _descent.step(p.centers, *args, forces, 60.0)
        assert np.array_equal(every[0], whole[0]) and every[1] == whole[1]
        free = np.sort(rng.choice(p.n, size=p.n // 3, replace=False))
        held = np.setdiff1d(np.arange(p.n), free)
        c, e0 = p.centers.copy(), float(w @ p.centers[:, 1])
        for _ in range(4):
            u, gain, forces = _descent.step(c, *args, forces, 60.0, free=free)
            assert np.all(u[held] == 0.0) and gain >= -1e-12
            assert np.abs(u).max(initial=0.0) <= _descent.RHO * p.radii.max() * (1 + 1e-9)
            c = c + u
            assert brute_gaps(c, p.radii, p.width, p.walls) >= -1e-9
            e1 = float(w @ c[:, 1])
            assert e1 <= e0 + 1e-12 * abs(e0) + 1e-15
            e0 = e1


@pytest.mark.parametrize("scene", [dict(n=120, gradation="S", r_max=0.06, theta=0.4, seed=17),
                                   dict(n=200, gradation="S", theta=0.4, seed=1, periodic=True)])
def test_above_local_above_the_descent_moves_regions_and_ends_stable(scene, monkeypatch):
    """The scene of the test above, and a periodic one, with the regional descent forced on
    (LOCAL_ABOVE lowered): the steps move a region smaller than the packing, and settling ends
    stable by the independent oracle, with a verified certificate."""
    from test_settle import assert_settled_geometry

    monkeypatch.setattr(_descent, "LOCAL_ABOVE", 50)
    sizes = []
    real = _descent.step

    def spy(*args, **kw):
        sizes.append(args[0].shape[0] if kw.get("free") is None else kw["free"].size)
        return real(*args, **kw)

    monkeypatch.setattr(_descent, "step", spy)
    from test_periodic import check_periodic_invariants

    p = granpack.pack(**scene)
    q, rec = settle(p, rotation="free", max_rounds=40)
    assert rec.converged and rec.steps.sum() > 0, rec
    assert sizes and min(sizes) < p.n
    assert oracle.check(q, "free")[0]
    (check_periodic_invariants if q.periodic else assert_settled_geometry)(q)
    assert rec.final.certificate.ok
