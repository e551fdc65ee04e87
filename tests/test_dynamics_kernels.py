"""The C++ building blocks of the contact-dynamics route to settling (issue 15, route c), each
on a case whose answer is known from SPEC 7.1 or plane geometry: rigid-body steps to rest,
rolling off one contact, exact closing of gaps, placement on supports, and the correction of
approximate forces onto exact equilibrium (checked by certificate.verify)."""
import math

import numpy as np
import pytest

import granpack
from granpack import _core, certificate, stability

E = np.zeros(0, np.int64)
Z = np.zeros(0)


def dynamics(centres, radii, width, theta, rotation_free, steps, *, sweeps=200):
    n = len(radii)
    return _core.run_dynamics(np.asarray(centres, float), np.zeros((n, 3)),
                              np.asarray(radii, float), E, E, Z, Z, width, theta, 0.0, 1.0, True,
                              rotation_free, 0.0, sweeps, 1e-12, 0.25, steps, 1e-6)


def test_a_falling_disk_comes_to_rest_on_the_floor_carrying_its_weight():
    r = 0.05
    c, v, ci, cj, pn, pt, rep = dynamics([(0.3, 0.4)], [r], 1.0, 0.4, True, 2000)
    assert rep["at_rest"]
    assert c[0, 0] == pytest.approx(0.3, abs=1e-12)  # nothing pushes it sideways
    assert abs(c[0, 1] - r) <= 1e-6 * r
    dt = 0.2 * math.sqrt(r)
    floor = cj == granpack.FLOOR
    assert pn[floor].sum() / dt == pytest.approx(math.pi * r * r, rel=1e-6)


@pytest.mark.parametrize("a", [0.05, 0.2])
def test_a_disk_on_one_contact_rolls_when_free_and_holds_when_locked(a):
    """SPEC 7.1: locked, it holds iff tan a <= tan theta; free, it rolls off unless a = 0."""
    R, r = 0.5, 0.1
    top = (R + (R + r) * math.sin(a), R + (R + r) * math.cos(a))
    start = np.array([(R, R), top])
    locked = dynamics(start, [R, r], 2 * R, 0.4, False, 300)[0]
    free = dynamics(start, [R, r], 2 * R, 0.4, True, 300)[0]
    assert np.hypot(*(locked[1] - start[1])) <= 1e-3 * r
    assert np.hypot(*(free[1] - start[1])) >= 0.1 * r


def test_close_gaps_closes_the_listed_contacts_exactly_and_moves_little():
    R = 0.1
    # two floor disks and one in the cradle above, each gap 1e-6 open
    c = np.array([(0.2, R + 1e-6), (0.4 + 1e-6, R + 1e-6), (0.3, R + R * math.sqrt(3) * 1.00001)])
    radii = np.full(3, R)
    ci = np.array([0, 1, 0, 1, 2], np.int64)
    cj = np.array([granpack.FLOOR, granpack.FLOOR, 2, 2, 1], np.int64)
    ci, cj = ci[:4], cj[:4]  # floor under both, the top disk on both
    out, worst, its, push = _core.close_gaps(c, radii, 1.0, ci, cj, 10, 1e-14)
    assert worst <= 1e-14 and its >= 1
    gaps = [out[0, 1] - R, out[1, 1] - R, np.hypot(*(out[2] - out[0])) - 2 * R,
            np.hypot(*(out[2] - out[1])) - 2 * R]
    assert max(abs(g) for g in gaps) <= 1e-14
    assert np.abs(out - c).max() <= 1e-4 * R
    assert np.all(push < 0)  # every gap was open: each contact pulled its disks together
    with pytest.raises(ValueError, match="names no pair"):
        _core.close_gaps(c, radii, 1.0, np.array([0], np.int64), np.array([5], np.int64), 5, 1e-14)


def test_place_on_supports_puts_a_disk_exactly_on_its_two_supports():
    R = 0.1
    # the top disk overlaps both floor disks slightly, the floor disks sink into the floor
    c = np.array([(0.2, R - 1e-5), (0.4, R - 1e-5), (0.3, R + R * math.sqrt(3) - 1e-5)])
    radii = np.full(3, R)
    ci = np.array([0, 1, 2, 2], np.int64)
    cj = np.array([granpack.FLOOR, granpack.FLOOR, 0, 1], np.int64)
    N = np.array([2.0, 2.0, 1.0, 1.0])
    out, rep = _core.place_on_supports(c, radii, 1.0, True, ci, cj, N, 0.05)
    assert rep["failed"] == 0 and rep["fallback"] == 0
    assert abs(out[0, 1] - R) <= 1e-15 and abs(out[1, 1] - R) <= 1e-15
    for k in (0, 1):
        assert abs(np.hypot(*(out[2] - out[k])) - 2 * R) <= 1e-15
    assert rep["max_move"] <= 1e-3


@pytest.mark.parametrize("rotation", ["locked", "free"])
@pytest.mark.parametrize("seed", [4, 5, 6])
def test_project_forces_corrects_noisy_forces_onto_a_verified_network(rotation, seed):
    p = granpack.pack(120, "S", theta=0.4, seed=seed)
    q, rec = granpack.settle(p, rotation=rotation)
    assert rec.converged
    res = rec.final
    rng = np.random.default_rng(0)
    w = q.gs * np.pi * q.radii ** 2
    N = res.N * (1 + 1e-3 * rng.standard_normal(res.N.size))
    T = res.T * (1 + 1e-3 * rng.standard_normal(res.T.size))
    assert not certificate.verify(q, res.i, res.j, N, T, rotation=rotation).ok
    f = np.zeros((q.n, 3))
    f[:, 1] = -w
    N2, T2, worst, its = _core.project_forces(
        q.radii, w, f, rotation == "free", math.tan(q.theta), 0.0, res.i, res.j,
        np.ascontiguousarray(res.normal[:, 0]), np.ascontiguousarray(res.normal[:, 1]), N, T, 20,
        1e-13)
    assert worst <= 1e-12
    v = certificate.verify(q, res.i, res.j, N2, T2, rotation=rotation)
    assert v.ok, v


@pytest.mark.parametrize("rotation", ["locked", "free"])
@pytest.mark.parametrize("seed", [4, 6])
def test_project_forces_far_corrects_forces_far_off(rotation, seed):
    """far=True (the splitting's polish) from forces off by 30 %: a verified network, in fewer
    steps than the near polish takes or as few. It is a heuristic: with seed 5, rotation free,
    it stalls at 1e-8 of a disk's weight in 30 steps (the near polish there: 26 steps from 20 %
    noise, none from 30 %), and stability.check's LP decides."""
    p = granpack.pack(120, "S", theta=0.4, seed=seed)
    q, rec = granpack.settle(p, rotation=rotation)
    res = rec.final
    w = q.gs * np.pi * q.radii ** 2
    f = np.zeros((q.n, 3))
    f[:, 1] = -w
    steps = {}
    for far in (False, True):
        rng = np.random.default_rng(0)
        N = res.N * (1 + 0.3 * rng.standard_normal(res.N.size))
        T = res.T * (1 + 0.3 * rng.standard_normal(res.T.size))
        N2, T2, worst, steps[far] = _core.project_forces(
            q.radii, w, f, rotation == "free", math.tan(q.theta), 0.0, res.i, res.j,
            np.ascontiguousarray(res.normal[:, 0]), np.ascontiguousarray(res.normal[:, 1]), N, T,
            30, 1e-13, far)
    assert worst <= 1e-12
    v = certificate.verify(q, res.i, res.j, N2, T2, rotation=rotation)
    assert v.ok, v
    assert steps[True] <= steps[False]


@pytest.mark.parametrize("far", [False, True])
def test_project_forces_stops_when_it_stalls(far):
    """On an unstable deposit no forces balance every disk: the polish stops once its best
    residual has not fallen by 1 % in 5 steps, not after all 30 it may take."""
    p = granpack.pack(120, "S", theta=0.4, seed=4)
    res = stability.check(p, rotation="locked")
    assert not res.stable
    w = p.gs * np.pi * p.radii ** 2
    f = np.zeros((p.n, 3))
    f[:, 1] = -w
    _, _, worst, its = _core.project_forces(
        p.radii, w, f, False, math.tan(p.theta), 0.0, res.i, res.j,
        np.ascontiguousarray(res.normal[:, 0]), np.ascontiguousarray(res.normal[:, 1]), res.N,
        res.T, 30, 1e-13, far)
    assert worst > 1e-3 and its < 30


@pytest.mark.parametrize("theta", [1.5, 1.5707])
def test_extreme_friction_stable_verdicts_are_verified(theta):
    """Issue 20: at theta near pi/2 a stable verdict's forces left disks out of balance by 7e-5
    of their weight; now every stable verdict passes the independent check."""
    p = granpack.pack(200, "S", theta=theta, seed=1)
    res = stability.check(p, rotation="locked")
    assert res.stable
    v = certificate.verify(p, res.i, res.j, res.N, res.T, rotation="locked")
    assert v.ok and v.equilibrium <= 1e-9, v
