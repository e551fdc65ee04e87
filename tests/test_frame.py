"""Frame analysis (SPEC section 5): the C++ core against the dense NumPy oracle, closed-form
cases, equilibrium on large packings, stiff and extreme cases, and bad input."""
import math

import numpy as np
import pytest

import granpack
from granpack import frame, loads, oracle
from frame_helpers import assert_same, hand_packing

G, NU, P = 1e6, 0.3, 0.01


# -- contacts ----------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_contacts_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    p = granpack.pack(int(rng.integers(50, 300)), rng.choice(["S", "M", "G"]),
                      theta=float(rng.choice([0.0, 0.4])), seed=seed, walls=bool(seed % 3))
    c = p.contacts()
    ref = oracle.frame.contacts(p)
    assert list(zip(c.i.tolist(), c.j.tolist())) == [(a, b) for a, b, _ in ref]
    np.testing.assert_allclose(c.normal, [n for _, _, n in ref], rtol=0, atol=1e-14)
    assert set(c.kind) <= {"disk", "floor", "left wall", "right wall"}
    # every recorded support is a contact (SPEC 4: and later disks add more)
    pairs = set(zip(c.i.tolist(), c.j.tolist()))
    for k, (s0, s1) in enumerate(p.supports.tolist()):
        for s in (s0, s1):
            if s >= 0:
                assert (s, k) in pairs
            elif s != granpack.NO_SUPPORT:
                assert (k, s) in pairs


def test_contacts_on_a_large_packing_match_a_kdtree():
    from scipy.spatial import cKDTree

    p = granpack.pack(30_000, "G", r_max=0.005, theta=0.4, seed=2)
    c = p.contacts()
    disk = c.j >= 0
    pairs = cKDTree(p.centers).query_pairs(2 * p.radii.max(), output_type="ndarray")
    gap = np.hypot(*(p.centers[pairs[:, 0]] - p.centers[pairs[:, 1]]).T) - p.radii[pairs].sum(1)
    want = pairs[gap <= 1e-9 * p.radii[pairs].sum(1)]
    want = want[np.lexsort((want[:, 1], want[:, 0]))]
    np.testing.assert_array_equal(np.column_stack([c.i[disk], c.j[disk]]), want)
    assert c.per_disk(p.n).min() >= 1


# -- members -----------------------------------------------------------------------------------
def test_member_properties_follow_hertz_mindlin():
    p = granpack.pack(100, "M", theta=0.4, seed=0)
    m = frame.members(p, G=G, nu=NU, P=P)
    i, j = m["i"], m["j"]
    disk = j >= 0
    # equal disks: the paper's a = [3 (1 - nu) P R / (8 G)]^(1/3)
    eq = disk & (p.radii[i] == p.radii[np.where(disk, j, 0)])
    assert eq.any()
    exact = dict(rtol=4e-16, atol=0)  # formulas, so agreement to a few roundings
    np.testing.assert_allclose(m["a"][eq], np.cbrt(3 * (1 - NU) * P * p.radii[i[eq]] / (8 * G)),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(m["K"], 2 * G * m["a"] / (1 - NU), **exact)
    np.testing.assert_allclose(m["L_t"], 4 * G * m["a"] / (2 - NU), **exact)
    np.testing.assert_allclose(m["E"] * m["A"] / m["length"], m["K"], **exact)
    np.testing.assert_allclose(12 * m["E"] * m["I"] / m["length"] ** 3, m["L_t"], rtol=1e-15, atol=0)
    np.testing.assert_array_equal(m["R_eff"][~disk], p.radii[i[~disk]])
    np.testing.assert_array_equal(m["length"][disk], p.radii[i[disk]] + p.radii[j[disk]])


# -- against the oracle ------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(24))
def test_frame_matches_dense_oracle(seed):
    model = "frame"
    rng = np.random.default_rng(100 + seed)
    p = granpack.pack(int(rng.integers(5, 250)), str(rng.choice(["S", "M", "G"])),
                      theta=float(rng.choice([0.0, 0.4, 1.0])),
                      cohesion=float(rng.choice([0.0, 0.003])), seed=seed)
    case = rng.integers(3)
    load = [None, loads.fig12(), [loads.SelfWeight(), loads.PointLoad([p.n - 1], fx=0.1, fy=-0.2,
                                                                      m=0.0 if model == "truss" else 1e-3)]][case]
    Pc = P if seed % 2 else np.random.default_rng(seed).uniform(0.001, 0.1, len(p.contacts()))
    kw = dict(G=float(rng.choice([1e3, 1e6, 1e9])), nu=float(rng.choice([0.0, 0.25, 0.5])), P=Pc,
              loads=load, supports=str(rng.choice(["fixed", "slide"])), model=model)
    ref = oracle.frame.analyze(p, **kw)  # every one of these frames solves
    assert ref.equilibrium_error <= 1e-9
    for ordering in frame.ORDERINGS:
        res = frame.analyze(p, ordering=ordering, **kw)
        assert_same(res, ref)
        np.testing.assert_allclose(res.u, ref.u, rtol=0, atol=1e-8 * np.nanmax(np.abs(ref.u)))
        assert res.backward_error <= 1e-14 and res.residual <= 1e-8
        assert res.equilibrium_error <= 1e-9


def test_stiffness_matrix_is_symmetric_and_matches_oracle_assembly():
    p = granpack.pack(80, "G", theta=0.4, seed=4)
    ref = oracle.frame.stiffness(p, G=G, nu=NU, P=P)
    from granpack import _core

    m = frame.members(p, G=G, nu=NU, P=P)
    c = m["contacts"]
    f = _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0], c.normal[:, 1],
                    m["length"], m["K"], m["L_t"], np.zeros(len(c), np.uint8), False, "nd", True, 1)
    r, col, v = f.stiffness_coo()
    K = np.zeros((3 * p.n, 3 * p.n))
    np.add.at(K, (np.asarray(r), np.asarray(col)), v)
    assert np.abs(K - K.T).max() <= 1e-15 * np.abs(K).max()
    assert np.all(np.linalg.eigvalsh(K) > 0)
    assert (K != 0).sum() == (ref != 0).sum()
    np.testing.assert_allclose(K, ref, rtol=0, atol=1e-14 * np.abs(ref).max())


# -- closed-form cases -------------------------------------------------------------------------
def test_one_disk_on_the_floor():
    p = granpack.deposit([0.1], [0.5])
    res = frame.analyze(p, G=G, nu=NU, P=P)
    w = math.pi * 0.01
    K = 2 * G * np.cbrt(3 * (1 - NU) * P * 0.1 / (4 * G)) / (1 - NU)
    assert res.n_members == 1 and res.j[0] == granpack.FLOOR
    assert res.N[0] == pytest.approx(-w, rel=1e-12, abs=0)      # compression
    assert abs(res.V[0]) < 1e-15 and abs(res.M_i[0]) < 1e-15
    np.testing.assert_allclose(res.u[0], [0, -w / K, 0], rtol=1e-12, atol=1e-15 * w / K)
    np.testing.assert_allclose(res.reactions, [[0, w, 0]], rtol=1e-12, atol=1e-15 * w)


def test_column_of_disks():
    n, r = 12, 0.05
    p = granpack.deposit([r] * n, [0.5] * n)  # each exactly on top of the last: perched
    assert list(p.stop[1:]) == ["perched"] * (n - 1)
    res = frame.analyze(p, G=G, nu=NU, P=P)
    w = math.pi * r * r
    a_floor, a_disk = (np.cbrt(3 * (1 - NU) * P * re / (4 * G)) for re in (r, r / 2))
    k_floor, k_disk = 2 * G * a_floor / (1 - NU), 2 * G * a_disk / (1 - NU)
    # member k (above disk k - 1) carries the weight of the n - k disks above it
    order = np.argsort(np.where(res.j < 0, -1, res.j))
    np.testing.assert_allclose(res.N[order], -w * np.arange(n, 0, -1), rtol=1e-10)
    top = n * w / k_floor + sum((n - k) * w / k_disk for k in range(1, n))
    assert res.u[-1, 1] == pytest.approx(-top, rel=1e-10, abs=0)
    assert np.abs(res.V).max() < 1e-12 * w and np.abs(res.u[:, [0, 2]]).max() < 1e-12 * top


def test_two_disks_side_by_side_share_no_force():
    p = granpack.deposit([0.1, 0.1], [0.3, 0.5])
    res = frame.analyze(p, G=G, nu=NU, P=P)
    pair = res.j >= 0
    assert pair.sum() == 1 and abs(res.N[pair][0]) < 1e-12 and abs(res.V[pair][0]) < 1e-12
    np.testing.assert_allclose(res.N[~pair], -math.pi * 0.01, rtol=1e-12)


def test_cantilever_from_a_wall():
    r, F = 0.1, 0.02
    p = hand_packing([[r, 0.5]], [r])  # touches the left wall only
    res = frame.analyze(p, G=G, nu=NU, P=P, loads=loads.PointLoad([0], fy=-F))
    Lt = 4 * G * np.cbrt(3 * (1 - NU) * P * r / (4 * G)) / (2 - NU)
    assert res.j.tolist() == [granpack.LEFT_WALL]
    assert res.u[0, 1] == pytest.approx(-4 * F / Lt, rel=1e-12, abs=0)  # F l^3 / (3 EI), 12 EI/l^3 = L_t
    np.testing.assert_allclose(res.reactions[0], [0, F, F * r], rtol=1e-12, atol=1e-15 * F)
    with pytest.raises(ValueError, match="singular"):
        frame.analyze(p, G=G, nu=NU, P=P, supports="slide", loads=loads.PointLoad([0], fy=-F))


def test_several_load_cases_share_one_factorisation():
    p = granpack.pack(300, "M", theta=0.4, seed=1)
    cases = {"weight": None, "fig12": loads.fig12(), "both": [loads.SelfWeight(), loads.fig12()]}
    out = frame.analyze_cases(p, cases, G=G, nu=NU, P=P)
    np.testing.assert_allclose(out["both"].N, out["weight"].N + out["fig12"].N, rtol=0,
                               atol=1e-12 * np.abs(out["both"].N).max())
    single = frame.analyze(p, G=G, nu=NU, P=P, loads=loads.fig12())
    np.testing.assert_allclose(single.N, out["fig12"].N, rtol=0, atol=1e-14)


def test_fig12_loads_balance():
    p = granpack.pack(100, "M", theta=0.4, seed=0)
    f = loads.fig12(vertical=1.0, horizontal=0.5).nodal(p)
    assert f[:, 1].sum() == pytest.approx(-1.0, rel=1e-12, abs=0)
    assert f[:, 0].sum() == pytest.approx(-0.5, rel=1e-12, abs=0)
    pushed = np.flatnonzero(f[:, 0])
    assert np.all(p.centers[pushed, 1] > p.height * 0.6)
    assert np.all(p.centers[pushed, 0] > 0.5)


# -- truss -------------------------------------------------------------------------------------
def test_truss_on_the_floor_alone_is_a_mechanism():
    """Axial floor members cannot stop a horizontal slide: the pivot check must say so."""
    p = granpack.deposit([0.05] * 3, [0.3, 0.4, 0.35])
    with pytest.raises(ValueError, match="singular"):
        frame.analyze(p, G=G, nu=NU, P=P, model="truss")


def test_truss_leaves_out_disks_that_cannot_carry_load():
    # a row of three between the walls, two cradled on it, and one perched on top alone
    r = 0.05
    p = granpack.deposit([r] * 6, [0.05, 0.15, 0.25, 0.1, 0.2, 0.1], width=0.3)
    assert list(p.stop[3:]) == ["cradled", "cradled", "perched"]
    res = frame.analyze(p, G=G, nu=NU, P=P, model="truss")
    assert res.excluded.tolist() == [5] and res.u.shape == (6, 2) and np.isnan(res.u[5]).all()
    assert res.lost_load == pytest.approx(math.pi * r * r, rel=1e-12, abs=0)
    ref = oracle.frame.analyze(p, G=G, nu=NU, P=P, model="truss")
    assert_same(res, ref)


# -- large packings: equilibrium and accuracy -------------------------------------------------
@pytest.mark.parametrize("n,gradation,theta", [(10_000, "G", 0.4), (100_000, "S", 0.0)])
def test_equilibrium_on_large_packings(n, gradation, theta):
    r_max = 0.4 / math.sqrt(n)
    p = granpack.pack(n, gradation, r_max=r_max, theta=theta, seed=5)
    out = frame.analyze_cases(p, {"w": None, "fig12": loads.fig12()}, G=G, nu=NU, P=P)
    for res in out.values():
        assert res.equilibrium_error <= 1e-9
        assert res.backward_error <= 1e-14
        assert res.residual <= 1e-8


# -- stiff and extreme cases -------------------------------------------------------------------
def check_accurate(res):
    assert res.backward_error <= 1e-14, res.backward_error
    assert res.residual <= 1e-8, res.residual
    assert res.equilibrium_error <= 1e-9, res.equilibrium_error


@pytest.mark.parametrize("G_", [1e3, 1e6, 1e9, 1e12])
def test_shear_modulus_range(G_):
    p = granpack.pack(2000, "G", r_max=0.01, theta=0.4, seed=6)
    check_accurate(frame.analyze(p, G=G_, nu=NU, P=P, loads=loads.fig12()))


def test_radius_ratio_1_to_1000():
    g = granpack.Gradation([0, 0.001, 0.001, 0.01, 1.0], [0, 0, 0.5, 0.9, 1.0])
    p = granpack.pack(3000, g, r_max=0.05, theta=0.4, seed=7)
    assert p.radii.max() / p.radii.min() > 500
    res = frame.analyze(p, G=G, nu=NU, P=P)
    check_accurate(res)
    small = granpack.pack(120, g, r_max=0.05, theta=0.4, seed=8)
    assert_same(frame.analyze(small, G=G, nu=NU, P=P), oracle.frame.analyze(small, G=G, nu=NU, P=P))


def test_tiny_contact_force():
    p = granpack.pack(500, "M", theta=0.4, seed=9)
    check_accurate(frame.analyze(p, G=G, nu=NU, P=1e-12))


def test_tall_column_of_perched_disks():
    n, r = 300, 0.05
    p = granpack.deposit(np.full(n, r), np.full(n, 1.0), width=2.0)
    assert (p.stop[1:] == "perched").all()
    check_accurate(frame.analyze(p, G=G, nu=NU, P=P, loads=[loads.SelfWeight(),
                                                            loads.PointLoad([n - 1], fx=1e-3)]))


def test_cantilever_chain_of_perched_disks():
    """300 disks, each perched on the last at ~8.6 degrees: a leaning cantilever chain whose
    linear displacements reach 10^4 times its height. The solve is backward stable (backward
    error ~5e-17), but ||K|| ||u|| / ||f|| ~ 1e9 here, so merely rounding u to double leaves a
    relative residual ~5e-7 and an equilibrium error ~2e-7 (measured; refinement with
    long-double residuals cannot go below that floor). Those two goals are not met for this case;
    the backward error is the measure of the solver."""
    n, r = 300, 0.05
    x = 1.0 + 0.3 * r * np.arange(n)
    p = granpack.deposit(np.full(n, r), x, width=30.0, theta=1.0)
    assert (p.stop[1:] == "perched").all() and (p.supports[1:, 0] == np.arange(n - 1)).all()
    with pytest.warns(frame.FrameWarning, match=r"relative residual .*backward stable.*cantilever"):
        res = frame.analyze(p, G=G, nu=NU, P=P)
    assert res.backward_error <= 1e-14
    amplification = res.residual / res.backward_error  # (||K|| ||u|| + ||f||) / ||f||
    assert amplification > 1e8 and res.equilibrium_error <= 1e-6
    short = granpack.deposit(np.full(100, r), x[:100], width=30.0, theta=1.0)  # 100 disks
    with pytest.warns(frame.FrameWarning, match=r"equilibrium error .*cantilever"):
        res = frame.analyze(short, G=G, nu=NU, P=P)
    assert res.backward_error <= 1e-14 and res.residual <= 1e-8 and res.equilibrium_error > 1e-9
    small = granpack.deposit(np.full(40, r), x[:40], width=30.0, theta=1.0)
    assert_same(frame.analyze(small, G=G, nu=NU, P=P), oracle.frame.analyze(small, G=G, nu=NU, P=P))


def test_near_tangent_contacts():
    r = 0.1
    # three disks: floor pair with a hair of a gap (within the contact tolerance), one on top
    p = hand_packing([[0.2, r], [0.4 + 1e-11, r], [0.3 + 5e-12, r + 2 * r * math.sin(math.pi / 3)]],
                     [r, r, r])
    assert len(p.contacts()) == 2 + 3
    res = frame.analyze(p, G=G, nu=NU, P=P)
    check_accurate(res)
    assert_same(res, oracle.frame.analyze(p, G=G, nu=NU, P=P))


def test_scaling_and_refinement_are_measured():
    p = granpack.pack(3000, "G", r_max=0.01, theta=0.4, seed=10)
    for scaling in (True, False):
        for refine in (0, 1, 2):
            res = frame.analyze(p, G=G, nu=NU, P=P, scaling=scaling, refine=refine)
            check_accurate(res)
            if refine == 0:
                assert res.backward_error == res.backward_error_unrefined


# -- errors ------------------------------------------------------------------------------------
def test_unsupported_disks_are_named():
    r = 0.05
    p = hand_packing([[0.5, r], [0.8, 0.5]], [r, r])  # disk 1 floats
    with pytest.raises(ValueError, match=r"not connected to any support.*: 1 "):
        frame.analyze(p, G=G, nu=NU, P=P)


@pytest.mark.parametrize("kwargs,match", [
    (dict(G=0.0), "G must be > 0"),
    (dict(G=-1.0), "G must be > 0"),
    (dict(nu=0.6), r"nu must be <= 0\.5"),
    (dict(nu=-1.0), "nu must be > -1"),
    (dict(P=0.0), r"P must be positive.*P\[0\] = 0\.0"),
    (dict(P=math.nan), "P must be positive"),
    (dict(P=[1.0, 2.0]), "one force per contact"),
    (dict(model="beam"), "model must be 'frame' or 'truss'"),
    (dict(supports="glued"), "supports must be 'fixed' or 'slide'"),
    (dict(ordering="cholmod"), "ordering must be one of"),
    (dict(loads=loads.PointLoad([5000], fy=-1.0)), "unknown disk id 5000"),
    (dict(loads=loads.PointLoad([1], fy=math.nan)), "fy must be finite"),
    (dict(loads=np.full((3, 3), 1.0)), r"\(N, 3\) array"),
    (dict(loads="heavy"), "loads must be"),
    (dict(refine=-1), "refine must be >= 0"),
])
def test_bad_frame_input(kwargs, match):
    p = granpack.pack(50, "S", seed=0)
    kw = dict(G=G, nu=NU, P=P)
    kw.update(kwargs)
    with pytest.raises(ValueError, match=match):
        frame.analyze(p, **kw)
