"""check(exact=False)'s first pass with rotation free: each disk's own slack LP
(``_core.local_slack``), against an independent per-disk LP built from the oracle's contacts;
a disk it finds unable to balance proves the packing unstable (the oracle agrees), and
settling from that proof ends stable."""
import importlib
import math

import numpy as np
import pytest
from scipy.optimize import linprog

import granpack
from granpack import stability
from granpack.oracle import stability as oracle

settle_mod = importlib.import_module("granpack.settle")


def own_least_slack(p, d, rotation):
    """Disk d alone: min sum |s| over N >= 0, |T| <= N tan(theta) + C on each of its contacts
    (forces free), its equations (Fx, Fy[, M / r]) + weight = s. Forces as the oracle states
    them: on the first disk of a pair -N n + T t, on the second the opposite, moment r T."""
    per = 3 if rotation == "free" else 2
    cl = [c for c in oracle.contacts(p.centers, p.radii, p.width, p.walls, periodic=p.periodic)
          if c[0] == d or c[1] == d]
    m = len(cl)
    mu, coh = math.tan(p.theta), p.cohesion
    A = np.zeros((per, 2 * m + 2 * per))
    for k, (a, b, nx, ny) in enumerate(cl):
        sgn = 1.0 if a == d else -1.0
        A[0, k], A[1, k] = -sgn * nx, -sgn * ny
        A[0, m + k], A[1, m + k] = -sgn * ny, sgn * nx
        if per == 3:
            A[2, m + k] = 1.0
    A[:, 2 * m:2 * m + per] = np.eye(per)
    A[:, 2 * m + per:] = -np.eye(per)
    w = p.gs * math.pi * float(p.radii[d]) ** 2  # forces in units of the disk's weight
    beq = np.zeros(per)
    beq[1] = 1.0
    Aub = np.zeros((2 * m, A.shape[1]))
    for k in range(m):
        Aub[2 * k, m + k], Aub[2 * k, k] = 1.0, -mu
        Aub[2 * k + 1, m + k], Aub[2 * k + 1, k] = -1.0, -mu
    cost = np.r_[np.zeros(2 * m), np.ones(2 * per)]
    res = linprog(cost, A_ub=Aub if m else None, b_ub=np.full(2 * m, coh / w) if m else None,
                  A_eq=A, b_eq=beq, bounds=[(0, None)] * m + [(None, None)] * m +
                  [(0, None)] * (2 * per), method="highs",
                  options={"primal_feasibility_tolerance": 1e-10,
                           "dual_feasibility_tolerance": 1e-10})
    assert res.status == 0
    return res.fun * w, w


@pytest.fixture
def local_first(monkeypatch):
    monkeypatch.setattr(stability, "_RELAX_ABOVE", {"free": 0, "locked": 0})


@pytest.mark.parametrize("gradation,seed,cohesion", [("S", 1, 0.0), ("G", 4, 0.002),
                                                     ("M", 5, 0.0)])
def test_each_disks_own_lp_matches_an_independent_one(local_first, gradation, seed, cohesion):
    p = granpack.pack(160, gradation, r_max=0.05, theta=0.4, seed=seed, cohesion=cohesion)
    res = stability.check(p, rotation="free", exact=False)
    st, unb = oracle.check(p, "free")
    if res.status != "local":  # no disk fails on its own: the LP decided, as without the pass
        assert res.stable == st
        for d in range(p.n):
            opt, w = own_least_slack(p, d, "free")
            assert opt <= 1e-6 * w
        return
    assert not st and not res.stable and not res.exact
    assert res.unbalanced <= unb * (1 + 1e-9) + 1e-12  # a lower bound on the optimum
    bad = set(res.unstable.tolist())
    for d in range(p.n):
        opt, w = own_least_slack(p, d, "free")
        if d in bad:
            assert res.slack[d] == pytest.approx(opt, rel=1e-7, abs=1e-12 * w)
        else:
            assert opt <= 1e-6 * w * (1 + 1e-6)
    assert np.isfinite(res.residual)


def test_the_pass_finds_disks_on_deposits(local_first):
    """The cases above are not all vacuous: deposits with rotation free have such disks."""
    found = 0
    for seed in range(1, 6):
        p = granpack.pack(160, "S", r_max=0.05, theta=0.4, seed=seed)
        found += stability.check(p, rotation="free", exact=False).status == "local"
    assert found >= 2


def test_settling_from_a_local_proof_ends_stable(local_first):
    p = granpack.pack(300, "S", r_max=0.04, theta=0.4, seed=2)
    first = stability.check(p, rotation="free", exact=False)
    assert first.status == "local"
    q, rec = granpack.settle(p, rotation="free")
    assert rec.converged and rec.final.certificate.ok
    assert oracle.check(q, "free")[0]
    assert not rec.exact[0]  # the first row's unbalanced was the local lower bound
