"""The fast route of stability.check: Douglas-Rachford splitting (_core.find_feasible) finds forces
in their cones that balance every disk, polished and verified; without a verified proof the LP
decides. Checked on closed feasibility problems, against the independent oracle on settled and
unsettled packings, and with the kernel's answer corrupted on purpose."""
import numpy as np
import pytest
import scipy.sparse as sp

import granpack
from granpack import _core, certificate, stability
from granpack.oracle import stability as oracle
from granpack.settle import settle


def feasible(A, b, lo, hi, **kw):
    A = sp.csc_matrix(A)
    opts = dict(max_iter=5000, tol=1e-10, relax=1.5, patience=500) | kw
    return _core.find_feasible(A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data,
                               A.shape[0], np.asarray(b, float), np.asarray(lo, float),
                               np.asarray(hi, float), **opts)


@pytest.mark.parametrize("block", [1, 4])
@pytest.mark.parametrize("memory", [0, 5])
@pytest.mark.parametrize("seed", range(5))
def test_a_point_of_an_affine_set_and_a_box_is_found(seed, memory, block):
    """block: the rows ordered in groups of 4 for the factorisation (a disk's equations); the
    projection, and so the point, is the same up to rounding."""
    rng = np.random.default_rng(seed)
    rows, cols = 20, 60
    A = sp.random(rows, cols, density=0.2, random_state=seed, format="csc") + sp.eye(rows, cols)
    x0 = rng.uniform(0.1, 1.0, cols)  # strictly inside the box
    b = A @ x0
    lo, hi = np.zeros(cols), np.where(rng.random(cols) < 0.3, 2.0, np.inf)
    x, rep = feasible(A, b, lo, hi, memory=memory, block=block)
    assert rep["status"] == "converged"
    assert np.all(x >= lo) and np.all(x <= hi)
    assert rep["residual"] <= 1e-10
    assert np.abs(A @ x - b).max() <= 1e-10


def test_sets_that_do_not_meet_stall():
    A = sp.csc_matrix(np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]]))
    x, rep = feasible(A, [-1.0, 1.0], np.zeros(3), np.full(3, np.inf), patience=200)  # x >= 0, x1 + x2 = -1
    assert rep["status"] == "stalled" and rep["residual"] > 0.1 and np.all(x >= 0)
    x, rep = feasible(A, [-1.0, 1.0], np.zeros(3), np.full(3, np.inf), max_iter=50, patience=10**6)
    assert rep["status"] == "max_iter" and rep["iterations"] == 50


def test_bad_arguments_are_refused():
    A = sp.csc_matrix(np.eye(2))
    for kw, match in [(dict(relax=2.0), "relax"), (dict(max_iter=0), "max_iter"),
                      (dict(memory=-1), "memory")]:
        with pytest.raises(ValueError, match=match):
            feasible(A, [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], **kw)
    with pytest.raises(ValueError, match="lo must be <= hi"):
        feasible(A, [1.0, 1.0], [0.0, 2.0], [1.0, 1.0])
    for block in (0, 3):
        with pytest.raises(ValueError, match="block must be >= 1 and divide the rows"):
            feasible(A, [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], block=block)
    with pytest.raises(ValueError, match="one entry per row"):
        feasible(A, [1.0], [0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="row index"):
        _core.find_feasible(np.array([0, 1, 2]), np.array([0, 5]), np.ones(2), 2, np.ones(2),
                            np.zeros(2), np.ones(2), 10, 1e-9, 1.5, 10)


@pytest.fixture(scope="module")
def settled():
    out = []
    for seed, (g, theta, C) in enumerate([("S", 0.4, 0.0), ("G", 0.2, 0.0), ("S", 0.6, 0.01)]):
        p = granpack.pack(150, g, r_max=0.05, theta=theta, cohesion=C, seed=seed)
        for rot in ("locked", "free"):
            out.append((settle(p, rotation=rot, time_limit=300)[0], rot))
    return out


def test_settled_packings_are_proved_stable_without_an_lp(settled):
    proved = 0
    for q, rot in settled:
        res = stability.check(q, rotation=rot)
        assert res.stable and oracle.check(q, rot)[0]
        assert res.certificate.ok and res.residual <= 1e-9
        # the certificate again, from scratch: the forces balance every disk in their cones
        v = certificate.verify(q, res.i, res.j, res.N, res.T, rotation=rot)
        assert v.ok, v.reason
        if "feasibility" not in res.timings:  # no LP ran
            assert "splitting" in res.timings
            proved += 1
    assert proved >= len(settled) - 1, proved  # the splitting decides (nearly) all of them


def test_unstable_packings_go_to_the_lp_and_get_its_optimum():
    for seed in range(3):
        p = granpack.pack(120, "G", r_max=0.06, theta=0.3, seed=seed)
        for rot in ("locked", "free"):
            res = stability.check(p, rotation=rot)
            stable, unbalanced = oracle.check(p, rot)
            assert res.stable == stable
            if not stable:
                assert "splitting" in res.timings and "feasibility" in res.timings
                assert abs(res.unbalanced - unbalanced) <= 1e-9


def test_a_wrong_point_from_the_splitting_is_never_trusted(settled, monkeypatch):
    """Corrupt the kernel's answer (status 'converged', every force zero): verification refuses
    it, the polish cannot repair it (it scales each force by its own size), and the LP decides
    (stable, with its own certificate). Halved forces, by contrast, the polish repairs."""
    real = _core.find_feasible

    def corrupt(*args):
        *head, accept, first, block = args
        x, rep = real(*head, lambda x, res: accept(x * scale, res), first, block)
        return x * scale, dict(rep, status="converged")

    monkeypatch.setattr(_core, "find_feasible", corrupt)
    q, rot = settled[0]
    scale = 0.0
    res = stability.check(q, rotation=rot)
    assert res.stable and res.certificate.ok
    assert "splitting_unverified" in res.timings and "feasibility" in res.timings
    scale = 0.5
    res = stability.check(q, rotation=rot)
    assert res.stable and res.certificate.ok and "feasibility" not in res.timings


def test_method_lp_skips_the_splitting(settled):
    q, rot = settled[1]
    res = stability.check(q, rotation=rot, method="lp")
    assert res.stable and "splitting" not in res.timings
    with pytest.raises(ValueError, match="method must be one of"):
        stability.check(q, method="admm")


def test_offers_come_at_25_100_400_and_can_end_the_run():
    A = sp.csc_matrix(np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 1.0]]))
    seen = []

    def never(x, residual):
        seen.append((x.copy(), residual))
        return False

    infeasible = dict(max_iter=500, patience=10**6)
    x, rep = feasible(A, [-1.0, 1.0], np.zeros(3), np.full(3, np.inf), accept=never, first_offer=25,
                      **infeasible)
    assert len(seen) == 3 and rep["status"] == "max_iter"  # at 25, 100, 400
    assert all(np.all(p >= 0) and r > 0.1 for p, r in seen)
    x, rep = feasible(A, [-1.0, 1.0], np.zeros(3), np.full(3, np.inf), accept=lambda x, r: True,
                      first_offer=7, **infeasible)
    assert rep["status"] == "accepted" and rep["iterations"] == 7

    def boom(x, residual):
        raise ZeroDivisionError("from the offer")

    with pytest.raises(ZeroDivisionError, match="from the offer"):
        feasible(A, [-1.0, 1.0], np.zeros(3), np.full(3, np.inf), accept=boom, **infeasible)


def test_a_slow_first_newton_step_defers_the_polish(settled, monkeypatch):
    """Above _SPLIT_SMALL disks an early polish whose first Newton step is slow (made slow here)
    is dropped; the splitting goes on and polishes within _SPLIT_NEAR, and still proves it."""
    import time

    real = _core.project_forces
    calls = []

    def slow(*args):
        calls.append(args[12])
        if args[12] == 1:
            time.sleep(0.5)
        return real(*args)

    monkeypatch.setattr(_core, "project_forces", slow)
    monkeypatch.setattr(stability, "_SPLIT_SMALL", 0)
    deferred = proved = 0
    for q, rot in settled:
        calls.clear()
        res = stability.check(q, rotation=rot)
        assert res.stable and res.certificate.ok
        if calls:  # (some converge before the first offer: nothing to polish)
            assert res.timings.get("splitting_polish_slow") == 1, (res.timings, calls)
            assert calls[0] == 1
            deferred += 1
            proved += "feasibility" not in res.timings
    assert deferred >= 2 and proved >= 1  # (others stall short of _SPLIT_NEAR: the LP decides)


def test_a_hopeless_first_offer_ends_the_splitting(settled, monkeypatch):
    """A first offer off by more than _SPLIT_HOPELESS of a disk's load ends the splitting after
    25 iterations (lowered here so that a stable packing trips it); the LP then decides, with
    its own certificate."""
    calls = []
    real = _core.find_feasible

    def counted(*args):
        *head, accept, first, block = args

        def offer(x, res):
            calls.append(res)
            return accept(x, res)
        return real(*head, offer, first, block)

    monkeypatch.setattr(_core, "find_feasible", counted)
    monkeypatch.setattr(stability, "_SPLIT_HOPELESS", 0.0)
    q, rot = settled[0]
    res = stability.check(q, rotation=rot)
    assert len(calls) == 1 and calls[0] > 0.0
    assert res.stable and res.certificate.ok and "feasibility" in res.timings
