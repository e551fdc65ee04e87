"""granpack.certificate.verify: the forces of every stable verdict prove it, checked from the
geometry alone; a force, a disk or a load changed by 1e-6 is refused; tolerances follow the
loads actually applied."""
import math

import numpy as np
import pytest

import granpack
from granpack import certificate, stability
from granpack.settle import settle


def loop_residual(p, i, j, N, T, rotation):
    """Plain loops, written from SPEC 7.1 alone: each disk's largest equation residual over its
    weight."""
    n = p.n
    out = [[0.0, -p.gs * math.pi * p.radii[k] ** 2, 0.0] for k in range(n)]
    for a, b, nn, tt in zip(i.tolist(), j.tolist(), N.tolist(), T.tolist()):
        xa, ya = p.centers[a]
        if b >= 0:
            xb, yb = p.centers[b]
            d = math.hypot(xb - xa, yb - ya)
            ux, uy = (xb - xa) / d, (yb - ya) / d
        else:
            ux, uy = {-1: (0.0, -1.0), -2: (-1.0, 0.0), -3: (1.0, 0.0)}[b]
        f = (-nn * ux - tt * uy, -nn * uy + tt * ux)  # -N n + T t, t = (-n_y, n_x)
        out[a][0] += f[0]
        out[a][1] += f[1]
        out[a][2] += tt
        if b >= 0:
            out[b][0] -= f[0]
            out[b][1] -= f[1]
            out[b][2] += tt
    w = [p.gs * math.pi * r ** 2 for r in p.radii.tolist()]
    return max(math.sqrt(o[0] ** 2 + o[1] ** 2 + (o[2] ** 2 if rotation == "free" else 0.0)) / wk
               for o, wk in zip(out, w))


@pytest.fixture(scope="module")
def settled():
    out = {}
    for rotation in ("locked", "free"):
        for seed, theta in ((1, 0.4), (2, 0.2)):
            p = granpack.pack(200, "S", theta=theta, seed=seed)
            q, rec = settle(p, rotation=rotation)
            assert rec.converged
            out[rotation, seed] = q, rec.final
    return out


@pytest.mark.parametrize("rotation", ["locked", "free"])
@pytest.mark.parametrize("seed", [1, 2])
def test_every_stable_verdict_carries_a_verified_certificate(settled, rotation, seed):
    q, res = settled[rotation, seed]
    assert res.stable and res.certificate is not None and res.certificate.ok
    v = certificate.verify(q, res.i, res.j, res.N, res.T, rotation=rotation)
    assert v.ok, v
    assert v.equilibrium <= 1e-9 and v.gap <= 1e-9 and v.overlap <= 1e-9
    assert loop_residual(q, res.i, res.j, res.N, res.T, rotation) <= 1e-9
    fresh = stability.check(q, rotation=rotation)
    assert fresh.stable and fresh.certificate.ok


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_force_changed_by_1e6_is_refused(settled, rotation):
    q, res = settled[rotation, 1]
    w = q.gs * np.pi * q.radii ** 2
    k = int(np.argmax(res.N))
    for which in ("N", "T"):
        N, T = res.N.copy(), res.T.copy()
        arr = N if which == "N" else T
        arr[k] += 1e-6 * w[res.i[k]]
        v = certificate.verify(q, res.i, res.j, N, T, rotation=rotation)
        assert not v.ok and "equilibrium" in v.reason, (which, v)
        assert loop_residual(q, res.i, res.j, N, T, rotation) > 1e-9


def test_tension_cone_gap_and_overlap_are_refused(settled):
    q, res = settled["locked", 1]
    k = int(np.argmax(res.N))
    # a tension: a contact with no force given -1e-6 of the disk's weight
    zero = np.flatnonzero(res.N == 0)
    if zero.size:
        N = res.N.copy()
        N[zero[0]] = -1e-6 * q.gs * np.pi * q.radii[res.i[zero[0]]] ** 2
        assert "tension" in certificate.verify(q, res.i, res.j, N, res.T, rotation="locked").reason
    # outside the cone: all of a contact's force tangential
    T = res.T.copy()
    T[k] = res.N[k]
    assert "cone" in certificate.verify(q, res.i, res.j, res.N, T, rotation="locked").reason
    # a loaded pair that does not touch: disk i of it shrunk by 2e-6 of its radius
    a = int(res.i[k])
    for factor, word in ((1 - 2e-6, "touch"), (1 + 2e-6, "overlap")):
        radii = q.radii.copy()
        radii[a] *= factor
        q2 = granpack.Packing(q.centers, radii, q.stop_code, q.supports, q.params)
        v = certificate.verify(q2, res.i, res.j, res.N, res.T, rotation="locked")
        assert not v.ok and word in v.reason, v


def test_a_load_changed_by_1e6_is_refused(settled):
    q, res = settled["free", 1]
    f = np.zeros((q.n, 3))
    f[:, 1] = -q.gs * np.pi * q.radii ** 2
    assert certificate.verify(q, res.i, res.j, res.N, res.T, rotation="free", loads=f).ok
    f[q.n // 2, 0] += 1e-6 * -f[q.n // 2, 1]
    assert not certificate.verify(q, res.i, res.j, res.N, res.T, rotation="free", loads=f).ok


def test_scaled_loads_keep_the_verdict():
    """Self-weight scaled by 1e-12: the same verdict and the same unbalanced (relative), as the
    tolerances follow the loads applied."""
    p = granpack.pack(150, "S", theta=0.2, seed=3)
    for rotation in ("locked", "free"):
        base = stability.check(p, rotation=rotation)
        for factor in (1e-12, 1e9):
            f = np.zeros((p.n, 3))
            f[:, 1] = -factor * p.gs * np.pi * p.radii ** 2
            res = stability.check(p, rotation=rotation, loads=f)
            assert res.stable == base.stable, (rotation, factor)
            assert res.unbalanced == pytest.approx(base.unbalanced, rel=1e-5, abs=1e-12)
            if res.stable:
                assert res.certificate.ok


def test_verify_rejects_bad_arguments(settled):
    q, res = settled["locked", 1]
    with pytest.raises(ValueError, match="rotation"):
        certificate.verify(q, res.i, res.j, res.N, res.T, rotation="rolling")
    with pytest.raises(ValueError, match="one length"):
        certificate.verify(q, res.i, res.j, res.N[:-1], res.T, rotation="locked")
    with pytest.raises(ValueError, match="names no disk"):
        bad = res.j.copy()
        bad[0] = q.n
        certificate.verify(q, res.i, bad, res.N, res.T, rotation="locked")
    with pytest.raises(ValueError, match="loads"):
        certificate.verify(q, res.i, res.j, res.N, res.T, rotation="locked", loads=np.zeros(3))
    N = res.N.copy()
    N[0] = np.nan
    assert not certificate.verify(q, res.i, res.j, N, res.T, rotation="locked").ok
