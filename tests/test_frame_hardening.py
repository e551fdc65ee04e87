"""Frame analysis under attack (issue 8): stable trusses against the oracle, loads and the
equilibrium check against hand-computed cases, magnitudes at the edges of double precision,
accuracy warnings, the C++ entry points' own input checks, Ctrl-C and the GIL."""
import math
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from dataclasses import replace

import numpy as np
import pytest

import granpack
from granpack import _core, frame, loads, oracle
from granpack.packing import Packing

from frame_helpers import assert_same, hand_packing
from helpers import sigint_default

G, NU, P = 1e6, 0.3, 0.01


# -- stable trusses (and frames) on triangulated lattices, against the oracle ----------------
def lattice(m, rows, dangling=False, drop=()):
    """A hexagonal lattice of equal disks between walls: even rows of m disks touching both
    walls, odd rows of m - 1 cradled between them; `drop` removes top-row disks, `dangling` adds
    one disk perched alone on top (a truss leaves it out)."""
    r = 0.5 / m
    centers = []
    for k in range(rows):
        y = r + k * math.sqrt(3) * r
        xs = [r + 2 * r * q for q in range(m)] if k % 2 == 0 else [2 * r + 2 * r * q for q in range(m - 1)]
        centers += [(x, y) for q, x in enumerate(xs) if not (k == rows - 1 and q in drop)]
    if dangling:  # on the top row's last but one disk, clear of the walls
        x, y = centers[-2]
        centers.append((x, y + 2 * r))
    return hand_packing(centers, [r] * len(centers), width=1.0)


LATTICES = [(3, 2, False, ()), (4, 3, True, ()), (5, 4, False, (1,)), (6, 5, True, (0, 2)),
            (4, 6, False, ()), (7, 3, True, (3,)), (3, 7, False, (0,)), (8, 4, True, ())]


@pytest.mark.parametrize("case", range(len(LATTICES)))
@pytest.mark.parametrize("model", ["truss", "frame"])
def test_stable_lattices_match_the_oracle(case, model):
    m, rows, dangling, drop = LATTICES[case]
    p = lattice(m, rows, dangling, drop)
    rng = np.random.default_rng(case)
    n_contacts = len(p.contacts())
    load = [None, loads.fig12(),
            [loads.SelfWeight(), loads.PointLoad([p.n - 1, 0], fx=[0.3, -0.1], fy=-0.2,
                                                 m=0.0 if model == "truss" else 1e-3)]][case % 3]
    kw = dict(G=float(rng.choice([1e3, 1e6, 1e9])), nu=float(rng.choice([0.0, 0.25, 0.5])),
              P=rng.uniform(0.001, 0.1, n_contacts) if case % 2 else P, loads=load,
              supports=["fixed", "slide"][case % 2], model=model)
    ref = oracle.frame.analyze(p, **kw)  # must solve: these trusses are stable
    assert np.isfinite(ref.u[~np.isnan(ref.u)]).all() and ref.equilibrium_error <= 1e-12
    assert ref.excluded.size == (1 if dangling and model == "truss" else 0)
    for ordering in frame.ORDERINGS:
        res = frame.analyze(p, ordering=ordering, **kw)
        assert_same(res, ref, tol=1e-11)
        np.testing.assert_allclose(res.u, ref.u, rtol=0, atol=1e-11 * np.nanmax(np.abs(ref.u)))
        assert res.backward_error <= 1e-14 and res.residual <= 1e-11
        assert res.equilibrium_error <= 1e-12
    if model == "truss":  # axial members only: no shear, no moments, no rotations
        assert np.all(res.V == 0) and np.all(res.M_i == 0) and res.u.shape == (p.n, 2)
        assert res.lost_load == pytest.approx(float(np.abs(res.loads[res.excluded]).sum()),
                                              rel=1e-15, abs=0)


@pytest.mark.parametrize("m,rows,supports", [(3, 3, "fixed"), (5, 4, "slide"), (6, 6, "fixed")])
def test_deposited_lattice_truss_matches_the_oracle(m, rows, supports):
    """The same lattice poured by the deposition engine (drops at the lattice abscissae)."""
    r = 0.5 / m
    x = []
    for k in range(rows):
        x += [r + 2 * r * q for q in range(m)] if k % 2 == 0 else [2 * r + 2 * r * q for q in range(m - 1)]
    p = granpack.deposit(np.full(len(x), r), np.array(x))
    assert (p.stop[m:] != "floor").all() and (p.stop[m:] != "perched").all()
    kw = dict(G=G, nu=NU, P=P, supports=supports, model="truss", loads=[loads.SelfWeight(), loads.fig12()])
    ref = oracle.frame.analyze(p, **kw)
    res = frame.analyze(p, **kw)
    assert res.excluded.size == 0 and res.n_members == len(p.contacts())
    assert_same(res, ref, tol=1e-11)


# -- loads: the package against the oracle's own, and hand-computed cases ---------------------
@pytest.mark.parametrize("seed", range(6))
def test_loads_match_the_oracle(seed):
    rng = np.random.default_rng(seed)
    p = granpack.pack(int(rng.integers(20, 150)), str(rng.choice(["S", "M"])),
                      theta=float(rng.choice([0.0, 0.5])), seed=seed, walls=bool(seed % 3))
    ids = rng.integers(0, p.n, 5)
    cases = [loads.SelfWeight(), loads.SelfWeight(factor=2.5), loads.Surcharge(1.7),
             loads.SideLoad(0.8), loads.SideLoad(0.3, side="left", upper=0.5), loads.fig12(2.0, 0.7),
             loads.PointLoad(ids, fx=rng.normal(size=5), fy=-1.0, m=rng.normal(size=5)),
             [loads.SelfWeight(), loads.Surcharge(0.2), loads.PointLoad([0, 0], fy=[1.0, 2.0])]]
    for load in cases:
        got, want = loads.nodal(p, load), oracle.frame.nodal(p, load)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14 * np.abs(want).max(), err_msg=repr(load))


def test_self_weight_by_hand():
    r = np.array([0.1, 0.05, 0.2])
    p = hand_packing([[0.1, 0.1], [0.3, 0.05], [0.7, 0.2]], r)
    f = loads.SelfWeight(2.0).nodal(p)
    np.testing.assert_array_equal(f[:, [0, 2]], 0.0)
    np.testing.assert_allclose(f[:, 1], -2.0 * math.pi * r**2, rtol=1e-15, atol=0)


def test_exposed_widths_by_hand():
    # four touching disks of r = 1/8 across a unit box: rays 1/32 apart, 8 rays each
    row = hand_packing([[0.125 + 0.25 * k, 0.125] for k in range(4)], [0.125] * 4)
    ids, width = loads.exposed(row, "top", 0.0, 1.0)
    assert ids.tolist() == [0, 1, 2, 3] and width.tolist() == [0.25] * 4
    f = loads.Surcharge(2.0).nodal(row)
    assert f[:, 1].tolist() == [-0.5] * 4 and np.all(f[:, [0, 2]] == 0)
    # a small disk on the left big one hides the middle quarter of it
    p = hand_packing([[0.25, 0.25], [0.75, 0.25], [0.25, 0.625]], [0.25, 0.25, 0.125])
    ids, width = loads.exposed(p, "top", 0.0, 1.0)
    assert ids.tolist() == [0, 1, 2] and width.tolist() == [0.25, 0.5, 0.25]
    # a column of three: from the side each disk shows its diameter
    col = hand_packing([[0.5, 0.125], [0.5, 0.375], [0.5, 0.625]], [0.125] * 3)
    for side in ("left", "right"):
        ids, width = loads.exposed(col, side, 0.0, 0.75)
        assert ids.tolist() == [0, 1, 2] and width.tolist() == [0.25] * 3
    f = loads.SideLoad(3.0, "right", upper=1 / 3).nodal(col)  # the top third: disk 2 alone
    assert f[:, 0].tolist() == [0.0, 0.0, -3.0]
    f = loads.SideLoad(3.0, "left", upper=2 / 3).nodal(col)  # two disks, pushed to the right
    assert f[:, 0].tolist() == [0.0, 1.5, 1.5]


def test_point_loads_add_up():
    p = hand_packing([[0.1, 0.1], [0.3, 0.1]], [0.1, 0.1])
    f = loads.PointLoad([1, 0, 1], fx=[1.0, 2.0, 4.0], fy=-1.0, m=0.5).nodal(p)
    assert f.tolist() == [[2.0, -1.0, 0.5], [5.0, -2.0, 1.0]]


# -- the equilibrium check, by hand -----------------------------------------------------------
def two_disks_result():
    """Two disks of weight w side by side on the floor, origin between them: balanced by hand."""
    r, d = 0.125, 0.125
    p = hand_packing([[0.5 - d, r], [0.5 + d, r]], [r, r])
    res = frame.analyze(p, G=G, nu=NU, P=P)
    w = math.pi * r * r
    floor = np.flatnonzero(res.j == granpack.FLOOR)
    assert floor.tolist() == res.support_member.tolist() and res.i[floor].tolist() == [0, 1]
    loads_ = np.array([[0.0, -w, 0.0], [0.0, -w, 0.0]])
    return p, replace(res, loads=loads_, reactions=np.array([[0.0, w, 0.0], [0.0, w, 0.0]])), w, d


def test_equilibrium_error_by_hand():
    p, res, w, d = two_disks_result()
    assert frame.equilibrium_error(p, res) == 0.0
    # a support pushes 10 % too hard: |sum F| / sum |F| = 0.1 w / (4.1 w)
    bad = replace(res, reactions=res.reactions * [[1, 1.1, 1], [1, 1, 1]])
    assert frame.equilibrium_error(p, bad) == pytest.approx(0.1 / 4.1, rel=1e-12, abs=0)
    # an unbalanced moment mu at a support: |mu| / (sum of |x Fy| terms + |mu|) = mu / (4 d w + mu)
    mu = 0.01 * w * d
    bad = replace(res, reactions=res.reactions + [[0, 0, mu], [0, 0, 0]])
    assert frame.equilibrium_error(p, bad) == pytest.approx(mu / (4 * d * w + mu), rel=1e-12, abs=0)
    # a sideways push with no reaction: the force error dominates
    bad = replace(res, loads=res.loads + [[0.5 * w, 0, 0], [0, 0, 0]])
    assert frame.equilibrium_error(p, bad) == pytest.approx(0.5 / 4.5, rel=1e-12, abs=0)


def test_equilibrium_error_survives_huge_loads():
    p, res, w, d = two_disks_result()
    s = 2.0**1000 / w
    big = replace(res, loads=res.loads * s, reactions=res.reactions * s * [[1, 1.1, 1], [1, 1, 1]])
    assert frame.equilibrium_error(p, big) == pytest.approx(0.1 / 4.1, rel=1e-12, abs=0)


# -- magnitudes at the edges of double precision ---------------------------------------------
@pytest.fixture(scope="module")
def small():
    return granpack.pack(60, "M", theta=0.4, seed=0)


def test_huge_loads_stay_finite_and_honest(small):
    res = frame.analyze(small, G=1e6, nu=NU, P=P, loads=loads.fig12(1e308, 1e308))
    for key in ("u", "N", "V", "M_i", "M_j", "reactions"):
        assert np.all(np.isfinite(getattr(res, key))), key
    assert res.residual <= 1e-8 and res.equilibrium_error <= 1e-9 and res.backward_error > 0
    assert res.loads[:, 1].sum() == pytest.approx(-1e308, rel=1e-12, abs=0)


@pytest.mark.parametrize("kw,match", [
    (dict(G=1.0, loads=loads.fig12(1e308, 1e308)), "displacements overflow"),
    (dict(G=1e300, loads=loads.PointLoad([5], fy=-1e-300)), "displacements underflow"),
    (dict(G=1e300, P=1e300), "displacements underflow"),
    (dict(G=1e300, P=1e-300), r"3 \(1 - nu\) P R\* / \(4 G\) underflows .*G = 1e\+300"),
    (dict(G=1e-300, P=1e300), r"3 \(1 - nu\) P R\* / \(4 G\) overflows"),
    (dict(G=1e308, P=1e308), "E overflows"),
    (dict(P=1e-300), "underflows double precision at contact"),
])
def test_magnitudes_outside_double_precision_are_named(small, kw, match):
    args = dict(G=G, nu=NU, P=P)
    args.update(kw)
    with pytest.raises(ValueError, match=match) as err:
        frame.analyze(small, **args)
    assert "no stiffness" not in str(err.value) and "singular" not in str(err.value)


def test_a_modulus_overflow_without_contacts_is_named():
    p = hand_packing([[0.5, 0.5]], [0.1])  # floats: no contact at all
    with pytest.raises(ValueError, match=r"E overflows double precision: inf with G = 1e\+308"):
        frame.members(p, G=1e308, nu=NU, P=P)


def test_huge_loads_left_out_of_a_truss_are_named():
    p = lattice(4, 3, dangling=True)
    top = p.n - 1
    with pytest.raises(ValueError, match="left out of the truss overflows"):
        frame.analyze(p, G=G, nu=NU, P=P, model="truss",
                      loads=loads.PointLoad([top, top], fx=[1.5e308, 0.0], fy=[0.0, 1.5e308]))


def test_huge_radii_products_are_named():
    # radii near the engine's length limit (1e100): the product overflows, not the radius
    p = hand_packing([[5e99, 4e99]], [4e99], width=1e100)
    with pytest.raises(ValueError, match=r"L_t \* length\^2 overflows"):
        frame.analyze(p, G=1e200, nu=NU, P=1.0)


# -- accuracy goals -------------------------------------------------------------------------------
def test_tall_perched_column_under_a_side_load_warns():
    n, r = 1000, 0.05
    p = granpack.deposit(np.full(n, r), np.full(n, 1.0), width=2.0)
    res = frame.analyze(p, G=G, nu=NU, P=P)  # self-weight alone: goals met, no warning
    assert res.residual <= 1e-8 and res.equilibrium_error <= 1e-9
    with pytest.warns(frame.FrameWarning, match=r"relative residual .* \(goal 1e-08\).*backward "
                                                r"stable.*largest at disk 999.*cantilever"):
        res = frame.analyze(p, G=G, nu=NU, P=P,
                            loads=[loads.SelfWeight(), loads.PointLoad([n - 1], fx=1e-3)])
    assert res.residual > 1e-8 and res.backward_error <= 1e-14


def test_the_warning_follows_the_goals(monkeypatch):
    p = granpack.pack(100, "M", theta=0.4, seed=3)
    res = frame.analyze(p, G=G, nu=NU, P=P)
    monkeypatch.setattr(frame, "BACKWARD_GOAL", res.backward_error / 2)
    with pytest.warns(frame.FrameWarning, match=r"backward error .*ill-conditioned.*pivot ratio"):
        frame.analyze(p, G=G, nu=NU, P=P)
    monkeypatch.undo()
    monkeypatch.setattr(frame, "EQUILIBRIUM_GOAL", res.equilibrium_error / 2)
    with pytest.warns(frame.FrameWarning, match="equilibrium error"):
        frame.analyze(p, G=G, nu=NU, P=P)


# -- bad input, in Python and at the C++ entry points ----------------------------------------
@pytest.mark.parametrize("kw,match", [
    (dict(P="abc"), r"P must be a positive number or an array .*'abc'"),
    (dict(P=[[1.0]]), "P must be a number or an array of one force per contact"),
    (dict(refine=2**40), r"refine must be <= 10 .*1099511627776"),
    (dict(refine=11), "refine must be <= 10"),
    (dict(refine=1.5), "refine must be an integer"),
    (dict(loads=loads.PointLoad([1, 2, 3], fy=[1.0, 2.0])), r"fy must be .* one value per disk .*\(3\).*\(2,\)"),
    (dict(loads=loads.PointLoad([1], fx="abc")), "fx must be a number or an array"),
    (dict(loads=loads.PointLoad([1, 2], m=[[1.0, 2.0]])), "m must be a number or one value per disk"),
    (dict(loads=[loads.SelfWeight(1e308), loads.SelfWeight(1e308)]), "overflow"),
])
def test_bad_input_names_the_parameter(small, kw, match):
    args = dict(G=G, nu=NU, P=P)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        frame.analyze(small, **args)


def test_too_many_load_cases_at_once_are_refused(small, monkeypatch):
    monkeypatch.setattr(frame, "MAX_CASE_ENTRIES", 3 * small.n * 4)
    frame.analyze_cases(small, {k: None for k in range(4)}, G=G, nu=NU, P=P)
    with pytest.raises(ValueError, match=r"cases: 5 load cases on 60 disks need .* in batches"):
        frame.analyze_cases(small, {k: None for k in range(5)}, G=G, nu=NU, P=P)


def core_frame(p, **change):
    """A _core.Frame built straight from a packing's members, with fields overridden."""
    m = frame.members(p, G=G, nu=NU, P=P)
    c = m["contacts"]
    args = dict(n_nodes=p.n, x=p.centers[:, 0].copy(), y=p.centers[:, 1].copy(), i=c.i.copy(),
                j=c.j.copy(), nx=c.normal[:, 0].copy(), ny=c.normal[:, 1].copy(),
                length=m["length"].copy(), K=m["K"].copy(), L_t=m["L_t"].copy(),
                axial_only=np.zeros(len(c), np.uint8), truss=False, ordering="auto",
                scaling=False, refine=1)
    for key, value in change.items():
        if callable(value):
            value(args)
        else:
            args[key] = value
    return _core.Frame(**args)


def _set(key, k, v):
    def f(args):
        args[key][k] = v
    return f


@pytest.mark.parametrize("change,match", [
    (dict(x=_set("x", 3, math.nan)), "node 3 has a non-finite position"),
    (dict(y=_set("y", 0, math.inf)), "node 0 has a non-finite position"),
    (dict(i=_set("i", 2, 10**6)), "member 2 joins nodes 1000000"),
    (dict(i=_set("i", 2, -5)), "member 2 joins nodes -5"),
    (dict(j=_set("j", 4, 10**6)), "member 4 joins nodes"),
    (dict(nx=_set("nx", 1, 3.0)), "member 1 has a direction of length"),
    (dict(ny=_set("ny", 1, math.nan)), "member 1 has a direction of length nan"),
    (dict(length=_set("length", 0, -1.0)), "member 0 has length -1"),
    (dict(K=_set("K", 5, math.nan)), "member 5 has axial stiffness nan"),
    (dict(K=_set("K", 5, 0.0)), "member 5 has axial stiffness 0"),
    (dict(L_t=_set("L_t", 5, -1.0)), "member 5 has transverse stiffness -1"),
    (dict(L_t=_set("L_t", 5, 1e300), length=_set("length", 5, 1e10)), "overflows double precision"),
    (dict(refine=2**40), r"refine must be in \[0, 10\]"),
    (dict(refine=-1), r"refine must be in \[0, 10\]"),
    (dict(n_nodes=-1), "n_nodes must be >= 0"),
    (dict(n_nodes=0), "no nodes"),
    (dict(x=np.zeros(3)), "x and y must hold one value per node"),
    (dict(K=np.ones(2)), "member arrays have inconsistent lengths"),
    (dict(ordering="cholmod"), "ordering must be"),
])
def test_core_frame_checks_its_own_input(small, change, match):
    with pytest.raises(ValueError, match=match):
        core_frame(small, **change)


def test_core_self_member_and_solve_inputs(small):
    def self_loop(args):
        args["j"][0] = args["i"][0]
    with pytest.raises(ValueError, match="member 0 joins nodes"):
        core_frame(small, j=self_loop)
    f = core_frame(small)
    with pytest.raises(ValueError, match="load vector has 5 rows"):
        f.solve(np.zeros((5, 1)))
    bad = np.zeros((f.dofs, 2))
    bad[7, 1] = math.nan
    with pytest.raises(ValueError, match="entry 7 of case 1 is nan"):
        f.solve(bad)
    with pytest.raises(ValueError, match="displacement vector has 3 entries"):
        f.forces(np.zeros(3))
    with pytest.raises(ValueError, match="solve_cg"):
        f.solve_cg(np.zeros(4), 1e-10, 10, False)
    with pytest.raises(ValueError, match="solve_cg"):
        f.solve_cg(np.zeros(f.dofs), -1.0, 10, False)


def test_core_prune_truss_and_hertz_mindlin_check_input(small):
    c = small.contacts()
    args = [small.n, small.centers[:, 0], small.centers[:, 1], c.i, c.j.copy(), c.normal[:, 0],
            c.normal[:, 1]]
    args[4][3] = 10**9
    with pytest.raises(ValueError, match="member 3 joins nodes"):
        _core.prune_truss(*args)
    with pytest.raises(ValueError, match="x and y must hold one value per node"):
        _core.prune_truss(small.n + 5, *args[1:])
    for bad, match in [((0.0, 0.3, 1.0, 1.0), "G must be positive"), ((1.0, 0.7, 1.0, 1.0), "nu must be"),
                       ((1.0, 0.3, math.nan, 1.0), "P must be positive"),
                       ((1.0, 0.3, 1.0, -1.0), "r_eff must be positive"),
                       ((1e300, 0.3, 1e-300, 1.0), r"3 \(1 - nu\) P r_eff / \(4 G\)"),
                       ((1.0, 0.3, 1e300, 1e300), r"P \* r_eff")]:
        with pytest.raises(ValueError, match=match):
            _core.hertz_mindlin(*bad)
    a, K, L_t = _core.hertz_mindlin(G, NU, P, 0.1)
    assert a == pytest.approx(np.cbrt(3 * (1 - NU) * P * 0.1 / (4 * G)), rel=1e-15, abs=0)
    assert K == pytest.approx(2 * G * a / (1 - NU), rel=1e-15, abs=0)


@pytest.mark.parametrize("what,match", [("nan", r"disk 4 has a non-finite centre \(nan, nan\)"),
                                        ("inf", "disk 4 has a non-finite centre"),
                                        ("negative", "disk 4 has radius -"),
                                        ("zero", "disk 4 has radius 0.0"),
                                        ("nan radius", "disk 4 has radius nan")])
def test_a_corrupt_packing_is_refused_not_a_crash(what, match):
    """Built by hand (or loaded from a corrupt file): the frame checks before the C++ sees it."""
    p = granpack.pack(30, "S", seed=1)
    c, r = p.centers.copy(), p.radii.copy()
    if what in ("nan", "inf"):
        c[4] = math.nan if what == "nan" else math.inf
    else:
        r[4] = {"negative": -r[4], "zero": 0.0, "nan radius": math.nan}[what]
    try:
        bad = Packing(c, r, p.stop_code, p.supports, p.params)
    except ValueError:
        return  # refused on construction: fine too
    with pytest.raises(ValueError, match=match):
        frame.analyze(bad, G=G, nu=NU, P=P)
    with pytest.raises(ValueError, match=match):
        frame.members(bad, G=G, nu=NU, P=P)


# -- Ctrl-C and the GIL ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def big():
    return granpack.pack(10_000, "G", r_max=0.004, theta=0.4, seed=1)


def test_long_solves_release_the_gil(big):
    f = core_frame(big, refine=10)
    F = np.zeros((f.dofs, 24))
    F[1::3] = -1e-3
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=tick)
    t.start()
    time.sleep(0.01)
    t0 = time.perf_counter()
    f.solve(F)
    t1 = time.perf_counter()
    stop.set()
    t.join()
    during = np.array([x for x in ticks if t0 <= x <= t1])
    gaps = np.diff(np.r_[t0, during, t1])
    assert t1 - t0 > 0.3, "the solve is too short to tell"
    assert gaps.max() < 0.5 * (t1 - t0), gaps.max()


def test_ctrl_c_stops_a_long_solve():
    code = textwrap.dedent("""
        import sys, granpack
        from granpack import frame
        p = granpack.pack(10_000, "G", r_max=0.004, theta=0.4, seed=1)
        print("ready", flush=True)
        frame.analyze_cases(p, {k: None for k in range(300)}, G=1e6, nu=0.3, P=0.01, refine=10)
        print("finished", flush=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **sigint_default())
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(3.0)  # well into the solve of 300 cases x 11 steps (~15 s uninterrupted)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    waited = time.perf_counter() - t0
    assert "finished" not in out and "KeyboardInterrupt" in err, err[-2000:]
    # interrupted inside the C++ (the solve, or on a loaded machine the factorisation that
    # precedes it: both poll for Ctrl-C), not in Python between the calls
    assert re.search(r"frame\.solve\(F\)|_core\.Frame\(", err), err[-2000:]
    assert proc.returncode != 0 and waited < 5.0, waited
