"""granpack._regional: settling's check over the region around the disks a round re-placed, the
forces outside held from the check before. Its stable verdicts must be proofs (the merged
network verified on the whole packing, and the independent oracle agrees); with the region the
whole packing it is the global check; settling through it ends on a global verdict."""
import importlib

import numpy as np
import pytest

import granpack
from granpack import _regional, certificate, stability
from granpack.oracle import stability as oracle

settle_mod = importlib.import_module("granpack.settle")


@pytest.fixture
def everything(monkeypatch):
    monkeypatch.setattr(_regional, "MAX_SHARE", 1.0)


@pytest.mark.parametrize("rotation", ["locked", "free"])
@pytest.mark.parametrize("seed", [1, 2])
def test_a_region_of_every_disk_is_the_global_check(everything, rotation, seed):
    p = granpack.pack(120, "S", r_max=0.05, theta=0.4, seed=seed)
    prev = stability.check(p, rotation=rotation)
    res = _regional.check(p, prev, np.arange(p.n), p.centers, rotation, 60.0)
    st, unb = oracle.check(p, rotation)
    assert res is not None
    assert res.stable == st
    assert res.unbalanced == pytest.approx(unb, rel=1e-6, abs=1e-9)


def _settled(n, rotation, seed, cohesion=0.0, periodic=False):
    p = granpack.pack(n, "S", r_max=0.04, theta=0.4, seed=seed, cohesion=cohesion,
                      periodic=periodic)
    q, rec = granpack.settle(p, rotation=rotation)
    assert rec.converged
    return q


@pytest.mark.parametrize("rotation,seed,cohesion,periodic", [
    ("locked", 1, 0.0, False), ("free", 2, 0.0, False), ("locked", 3, 0.002, False),
    ("free", 3, 0.002, False), ("locked", 4, 0.0, True), ("free", 4, 0.0, True)])
def test_held_forces_of_a_stable_packing_balance_any_region(rotation, seed, cohesion, periodic):
    """The forces of a stable packing's check, held outside a region, leave the region a
    feasible LP: a region anywhere (across a periodic seam too) is proved stable, and its
    network passes the verifier."""
    q = _settled(250, rotation, seed, cohesion, periodic)
    prev = stability.check(q, rotation=rotation)
    rng = np.random.default_rng(seed)
    centres = list(rng.choice(q.n, 3, replace=False))
    if periodic:  # and the disk nearest the seam
        centres.append(int(np.argmin(q.centers[:, 0])))
    for centre in centres:
        res = _regional.check(q, prev, np.array([centre]), q.centers, rotation, 60.0)
        assert res is not None and res.stable
        assert 0 < res.timings["region_disks"] < q.n
        v = certificate.verify(q, res.i, res.j, res.N, res.T, rotation=rotation)
        assert v.ok, v.reason
        # the forces far from the region are the held ones (up to the polish onto exact
        # equilibrium, when the held ones were off by a little)
        d = q.centers[res.i] - q.centers[centre]
        if periodic:
            d[:, 0] -= q.width * np.round(d[:, 0] / q.width)
        far = np.hypot(*d.T) > 12 * q.radii.max()
        assert far.any()
        np.testing.assert_allclose(res.N[far], prev.N[far], rtol=0, atol=1e-6 * prev.N.max())


def test_a_region_beyond_its_share_is_left_to_the_global_check():
    q = _settled(120, "free", 4)
    prev = stability.check(q, rotation="free")
    assert _regional.check(q, prev, np.arange(q.n), q.centers, "free", 60.0) is None


@pytest.fixture
def regional_calls(monkeypatch):
    """Settling with regional rounds at any size; the list of what each regional check returned."""
    monkeypatch.setattr(settle_mod, "_REGIONAL_ABOVE", 0)
    monkeypatch.setattr(settle_mod, "_REGIONAL_SHARE", 1.0)
    calls = []
    real = _regional.check

    def spy(*a, **k):
        calls.append(real(*a, **k))
        return calls[-1]

    monkeypatch.setattr(_regional, "check", spy)
    return calls


@pytest.mark.parametrize("rotation,n,r_max,seed", [("locked", 300, 0.03, 1),
                                                   ("free", 200, 0.035, 2)])
def test_settling_through_regional_rounds_ends_on_a_proof(regional_calls, rotation, n, r_max,
                                                          seed):
    p = granpack.pack(n, "S", r_max=r_max, theta=0.4, seed=seed)
    q, rec = granpack.settle(p, rotation=rotation)
    assert any(c is not None for c in regional_calls), "no round was checked regionally"
    assert rec.converged and rec.final.stable and rec.final.certificate.ok
    assert oracle.check(q, rotation)[0]
    assert rec.final.status != "regional"


def test_rounds_that_end_on_a_regional_unstable_are_checked_globally(regional_calls):
    """A regional "unstable" is not a proof: when the rounds stop on one (here max_rounds), the
    global check decides before the descent, and the record says so in a row of its own."""
    p = granpack.pack(150, "S", r_max=0.04, theta=0.4, seed=3)
    q, rec = granpack.settle(p, rotation="free", max_rounds=2)
    regional = [c for c in regional_calls if c is not None]
    assert regional and not regional[-1].stable, "the rounds did not end on a regional unstable"
    assert rec.released[3] == 0  # the global check's row: nothing released
    assert rec.converged and rec.final.status != "regional" and rec.final.certificate.ok
    assert oracle.check(q, "free")[0]
