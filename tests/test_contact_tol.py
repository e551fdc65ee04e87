"""contact_tol: packings with soft overlaps and small gaps, as DEM codes leave them (issue 16).

A packing carries its contact tolerance (``Packing.from_arrays(contact_tol=)``, the readers of
``granpack.io``); contacts, measurements, the frame and ``stability.check`` use it by default
and take their own; overlaps deeper than it are refused naming the largest. The contact sets
are compared with a brute-force search over every pair written here from the geometry."""
import numpy as np
import pytest

import granpack
from granpack import certificate, frame, measure, stability


def brute_contacts(c, r, width, tol):
    """Every pair and boundary within +-tol of touching, from the definitions alone."""
    n = r.size
    d = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1])
    s = r[:, None] + r[None, :]
    a, b = np.nonzero(np.triu(d - s <= tol * s, 1))
    pairs = {(int(x), int(y)) for x, y in zip(a, b)}
    pairs |= {(k, -1) for k in range(n) if c[k, 1] - r[k] <= tol * r[k]}
    pairs |= {(k, -2) for k in range(n) if c[k, 0] - r[k] <= tol * r[k]}
    pairs |= {(k, -3) for k in range(n) if width - c[k, 0] - r[k] <= tol * r[k]}
    return pairs


def pairs_of(cs):
    return {(int(a), int(b)) for a, b in zip(cs.i, cs.j)}


@pytest.fixture(scope="module")
def settled():
    p, record = granpack.settle(granpack.pack(250, "S", r_max=0.04, theta=0.4, seed=2))
    assert record.converged
    return p


def soft(p, delta):
    """The packing with every radius scaled by 1 + delta: touching disks overlap (delta > 0) or
    part (delta < 0) by about |delta| of r_i + r_j, as after a soft-contact relaxation."""
    return np.array(p.centers), np.array(p.radii) * (1.0 + delta)


@pytest.mark.parametrize("delta", [1e-3, -1e-3, 5e-3])
def test_contacts_within_the_tolerance_match_brute_force(settled, delta):
    c, r = soft(settled, delta)
    q = granpack.Packing.from_arrays(c, r, width=settled.width, theta=0.4, contact_tol=1e-2)
    assert q.contact_tol == 1e-2
    got = pairs_of(q.contacts())
    assert got == brute_contacts(c, r, q.width, 1e-2)
    assert got >= pairs_of(settled.contacts())  # every contact of the rigid packing is kept
    # an explicit tolerance overrides the packing's, both ways
    assert pairs_of(q.contacts(1e-9)) == brute_contacts(c, r, q.width, 1e-9)
    assert measure.coordination(q)["z"] == pytest.approx(
        2 * sum(1 for _, b in got if b >= 0) / q.n)


def test_overlaps_beyond_the_tolerance_are_refused_naming_the_largest(settled):
    c, r = soft(settled, 1e-3)
    r[7] *= 1.01  # disk 7 overlaps its neighbours by about 1 % of the radii
    seven = r"(disk 7 overlaps|\d+ overlaps disk 7 ).*allowed: 0.002"
    with pytest.raises(ValueError, match=r"from_arrays: " + seven):
        granpack.Packing.from_arrays(c, r, width=settled.width, contact_tol=2e-3)
    q = granpack.Packing.from_arrays(c, r, width=settled.width, theta=0.4, contact_tol=0.05)
    with pytest.raises(ValueError, match=r"frame: packing: " + seven):
        frame.analyze(q, G=1e4, nu=0.3, P=0.01, contact_tol=2e-3)
    with pytest.raises(ValueError, match=r"check: packing: " + seven):
        stability.check(q, contact_tol=2e-3)
    for bad in (-1.0, np.nan, 2.0, "a"):
        with pytest.raises(ValueError, match="contact_tol"):
            stability.check(q, contact_tol=bad)
        with pytest.raises(ValueError, match="contact_tol"):
            frame.analyze(q, G=1e4, nu=0.3, P=0.01, contact_tol=bad)


def test_every_stage_runs_on_a_soft_packing(settled):
    c, r = soft(settled, 1e-3)
    q = granpack.Packing.from_arrays(c, r, width=settled.width, theta=0.4, contact_tol=2e-3)
    with pytest.raises(ValueError, match="allowed: 1e-09"):  # the engine's tolerance refuses it
        granpack.Packing.from_arrays(c, r, width=settled.width, theta=0.4)
    res = frame.analyze(q, G=1e4, nu=0.3, P=0.01)
    # members run centre to centre (to the floor or wall), shorter by the overlap
    k, m = res.j >= 0, np.maximum(res.j, 0)
    want = np.where(k, np.hypot(*(c[m] - c[res.i]).T),
                    np.select([res.j == -1, res.j == -2], [c[res.i, 1], c[res.i, 0]],
                              q.width - c[res.i, 0]))
    np.testing.assert_allclose(res.length, want, rtol=1e-14)
    assert res.n_members == len(q.contacts()) and res.equilibrium_error < frame.EQUILIBRIUM_GOAL
    for rotation in ("locked", "free"):
        s = stability.check(q, rotation=rotation)
        assert s.stable, rotation
        # the certificate holds the forces, checked again here at the packing's tolerance ...
        v = certificate.verify(q, s.i, s.j, s.N, s.T, rotation=rotation)
        assert v.ok and 5e-4 < v.overlap <= 2e-3
        # ... and refused at the engine's, where the disks overlap
        v = certificate.verify(q, s.i, s.j, s.N, s.T, rotation=rotation, contact_tol=1e-9)
        assert not v.ok and "overlap" in v.reason
    with pytest.raises(ValueError, match="settle needs disks that do not overlap"):
        granpack.settle(q)


def test_small_gaps_count_as_contacts_and_settle_uses_the_engines_tolerance(settled):
    c, r = soft(settled, -1e-4)  # every contact opened by ~1e-4 of the radii: nothing touches
    q = granpack.Packing.from_arrays(c, r, width=settled.width, theta=0.4, contact_tol=1e-3)
    assert stability.check(q).stable  # within the tolerance the gaps are contacts
    assert not stability.check(q, contact_tol=1e-9).stable  # rigid disks a hair apart fall
    s, record = granpack.settle(q)  # settles as rigid disks: the engine's tolerance
    assert record.converged and s.contact_tol == 1e-9 and stability.check(s).stable
